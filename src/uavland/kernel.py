"""The compiled step kernel: kinematics, contact, absorber and servo forces, and integration.

One call of :func:`step_kernel` per time step does everything but the articulated-body
algorithm, which Pinocchio does (``pin.aba``): it advances the state with the previous
acceleration (semi-implicit Euler on the Lie group: v += dt a, then q = q (+) dt v, the free
flyer through SE(3)'s exponential as ``pin.integrate`` does), computes the world placement and
velocity of every joint and point of interest, the footpad contact forces, the absorber forces
and the servo torques, and maps all of them to generalized forces with a backward pass over the
kinematic tree (the transpose of the point Jacobians, never formed).

Everything it needs is packed into three flat arrays (integers, reals, scratch/outputs) whose
layout :class:`KernelLayout` records, so that the call crosses the Python/numba boundary once,
cheaply. The kernel is tested against the Pinocchio computations it replaces (placements,
velocities, Jacobians, ``pin.integrate``).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import NDArray

from uavland.absorber import absorber_energy_scalar, absorber_force_scalar
from uavland.contact import stribeck_scalar

# Joint types understood by the kernel.
J_UNIVERSE, J_FREEFLYER, J_REVOLUTE, J_PRISMATIC = 0, 1, 2, 3
# Terrain primitives (summed, as uavland.terrain.Compound does).
T_FLAT, T_STEP, T_SLOPE, T_HEIGHTFIELD = 0, 1, 2, 3
PRIM_WIDTH = 8

# Header slots of the integer array.
(
    H_NJ,
    H_NPT,
    H_NC,
    H_NA,
    H_NS,
    H_NPRIM,
    H_HFNX,
    H_HFNY,
    H_LAW,
    H_NQ,
    H_NV,
    I_PARENT,
    I_JTYPE,
    I_IDXQ,
    I_IDXV,
    I_PTJOINT,
    I_CPT,
    I_AUP,
    I_ALO,
    I_SQ,
    I_SV,
    R_AXIS,
    R_ROT,
    R_TRANS,
    R_PTLOC,
    R_RADIUS,
    R_AREST,
    R_AMAX,
    R_STARGET,
    R_SKP,
    R_SKD,
    R_STMAX,
    R_PRIM,
    R_HFX,
    R_HFY,
    R_HFZ,
    R_PARAMS,
    R_GINV,
    W_ROT,
    W_POS,
    W_OMEGA,
    W_VEL,
    W_F,
    W_M,
    W_PTPOS,
    W_PTVEL,
    W_PTF,
    W_PTFD,
    W_COUT,
    W_AOUT,
    W_ENERGY,
    W_STAU,
    W_VPREV,
    W_SCRATCH,
    I_JFLAGS,
    H_ADVANCE,
    R_TBASIS,
    R_GNN,
    R_WTT,
    R_INERTIA,
    R_ARMATURE,
    R_GRAVITY,
    W_IA,
    W_PA,
    W_SV,
    W_SC,
    W_SA,
    W_S,
    W_U,
    W_DINV,
    W_UU,
    W_DROOT,
    R_SFF,
    HEADER_SIZE,
) = range(74)

# Parameter slots (offset from R_PARAMS).
P_CK, P_CD, P_CHC, P_MUS, P_MUM, P_VM, P_VEPS, P_AK, P_AD, P_AF0, P_AKS, P_ADS, P_VMAX, P_DT = (
    range(14)
)
N_PARAMS = 14

# Per-contact outputs (offset within a contact's row of W_COUT).
(
    C_DEPTH,
    C_RATE,
    C_FN,
    C_FTX,
    C_FTY,
    C_FTZ,
    C_SLIP,
    C_ACTIVE,
    C_NX,
    C_NY,
    C_NZ,
    C_GT,
    C_FNAPP,
) = range(13)
C_WIDTH = 13
# C_FN is the normal law at the state (K delta^1.5 + D delta_dot, clamped), the observable the
# paper plots; C_FNAPP is the force the step applies (its damping term integrated implicitly).
# Per-absorber outputs.
A_STROKE, A_RATE, A_FORCE = range(3)
A_WIDTH = 3
# Energy slots: cumulative dissipation, contact elastic, absorber elastic, cumulative servo
# work, cumulative external generalized work of the contact+absorber non-dissipative... (see
# simulation), and a status code.
E_DISS, E_CONTACT, E_ABSORBER, E_SERVO_WORK, E_STATUS, E_BADINDEX, E_MAXDEPTH = range(7)
E_WIDTH = 7

STATUS_OK, STATUS_NONFINITE, STATUS_RUNAWAY = 0, 1, 2
HUNT_CROSSLEY_LAW = 1  # uavland.contact.HUNT_CROSSLEY
#: Gain of the low-pass filter on the friction-free slip change per step (see _contacts).
PREDICTOR_GAIN = 0.5


@nb.njit(cache=True, inline="always")
def _cross(
    a0: float, a1: float, a2: float, b0: float, b1: float, b2: float
) -> tuple[float, float, float]:
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@nb.njit(cache=True)
def _terrain(
    x: float, y: float, ints: NDArray[np.int64], reals: NDArray[np.float64]
) -> tuple[float, float, float]:
    """Height and gradient (h, dh/dx, dh/dy) of the packed terrain at (x, y)."""
    nprim = ints[H_NPRIM]
    base = ints[R_PRIM]
    h = 0.0
    gx = 0.0
    gy = 0.0
    for k in range(nprim):
        o = base + k * PRIM_WIDTH
        kind = int(reals[o])
        if kind == T_FLAT:
            h += reals[o + 1]
        elif kind == T_STEP:
            ux, uy, edge, height, b = (
                reals[o + 1],
                reals[o + 2],
                reals[o + 3],
                reals[o + 4],
                reals[o + 5],
            )
            s = x * ux + y * uy - edge
            h += b + (height if s >= 0.0 else 0.0)
        elif kind == T_SLOPE:
            ux, uy, ox, oy, tn, b = (
                reals[o + 1],
                reals[o + 2],
                reals[o + 3],
                reals[o + 4],
                reals[o + 5],
                reals[o + 6],
            )
            h += b + tn * ((x - ox) * ux + (y - oy) * uy)
            gx += tn * ux
            gy += tn * uy
        else:
            hh, hx, hy = _heightfield(x, y, ints, reals)
            h += hh
            gx += hx
            gy += hy
    return h, gx, gy


@nb.njit(cache=True)
def _locate(axis: NDArray[np.float64], value: float) -> tuple[int, float, float]:
    """Cell index, fraction and clamped flag-derivative factor of value on a grid axis."""
    n = axis.size
    if value <= axis[0]:
        return 0, 0.0, 0.0
    if value >= axis[n - 1]:
        return n - 2, 1.0, 0.0
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if axis[mid] <= value:
            lo = mid
        else:
            hi = mid
    width = axis[lo + 1] - axis[lo]
    return lo, (value - axis[lo]) / width, 1.0 / width


@nb.njit(cache=True)
def _heightfield(
    x: float, y: float, ints: NDArray[np.int64], reals: NDArray[np.float64]
) -> tuple[float, float, float]:
    nx = ints[H_HFNX]
    ny = ints[H_HFNY]
    ax = reals[ints[R_HFX] : ints[R_HFX] + nx]
    ay = reals[ints[R_HFY] : ints[R_HFY] + ny]
    zo = ints[R_HFZ]
    i, tx, dx = _locate(ax, x)
    j, ty, dy = _locate(ay, y)
    z00 = reals[zo + i * ny + j]
    z10 = reals[zo + (i + 1) * ny + j]
    z01 = reals[zo + i * ny + j + 1]
    z11 = reals[zo + (i + 1) * ny + j + 1]
    h = (1 - tx) * (1 - ty) * z00 + tx * (1 - ty) * z10 + (1 - tx) * ty * z01 + tx * ty * z11
    hx = ((1 - ty) * (z10 - z00) + ty * (z11 - z01)) * dx
    hy = ((1 - tx) * (z01 - z00) + tx * (z11 - z10)) * dy
    return h, hx, hy


@nb.njit(cache=True)
def _quat_to_rot(qx: float, qy: float, qz: float, qw: float, out: NDArray[np.float64]) -> None:
    out[0] = 1 - 2 * (qy * qy + qz * qz)
    out[1] = 2 * (qx * qy - qz * qw)
    out[2] = 2 * (qx * qz + qy * qw)
    out[3] = 2 * (qx * qy + qz * qw)
    out[4] = 1 - 2 * (qx * qx + qz * qz)
    out[5] = 2 * (qy * qz - qx * qw)
    out[6] = 2 * (qx * qz - qy * qw)
    out[7] = 2 * (qy * qz + qx * qw)
    out[8] = 1 - 2 * (qx * qx + qy * qy)


@nb.njit(cache=True)
def integrate_freeflyer(q: NDArray[np.float64], v: NDArray[np.float64], dt: float) -> None:
    """q[0:7] <- q[0:7] (+) dt v[0:6] on SE(3), as pin.integrate (v in the local frame)."""
    wx, wy, wz = v[3] * dt, v[4] * dt, v[5] * dt
    ux, uy, uz = v[0] * dt, v[1] * dt, v[2] * dt
    th2 = wx * wx + wy * wy + wz * wz
    th = math.sqrt(th2)
    if th < 1e-6:
        # Taylor expansions of the SE(3) left Jacobian coefficients (error < 1e-18).
        c1 = 0.5 - th2 / 24.0
        c2 = 1.0 / 6.0 - th2 / 120.0
        half_sin = 0.5 - th2 / 48.0
        cos_half = 1.0 - th2 / 8.0
    else:
        c1 = (1.0 - math.cos(th)) / th2
        c2 = (th - math.sin(th)) / (th2 * th)
        half_sin = math.sin(0.5 * th) / th
        cos_half = math.cos(0.5 * th)
    # V u = u + c1 w x u + c2 w x (w x u)
    cx, cy, cz = _cross(wx, wy, wz, ux, uy, uz)
    ccx, ccy, ccz = _cross(wx, wy, wz, cx, cy, cz)
    tx = ux + c1 * cx + c2 * ccx
    ty = uy + c1 * cy + c2 * ccy
    tz = uz + c1 * cz + c2 * ccz
    qx, qy, qz, qw = q[3], q[4], q[5], q[6]
    # rotate t by the quaternion: t + 2 w (u x t) + 2 u x (u x t), u = (qx, qy, qz)
    ax, ay, az = _cross(qx, qy, qz, tx, ty, tz)
    bx, by, bz = _cross(qx, qy, qz, ax, ay, az)
    q[0] += tx + 2.0 * (qw * ax + bx)
    q[1] += ty + 2.0 * (qw * ay + by)
    q[2] += tz + 2.0 * (qw * az + bz)
    # quaternion product q * exp(w / 2)
    ex, ey, ez, ew = half_sin * wx, half_sin * wy, half_sin * wz, cos_half
    nx = qw * ex + qx * ew + qy * ez - qz * ey
    ny = qw * ey - qx * ez + qy * ew + qz * ex
    nz = qw * ez + qx * ey - qy * ex + qz * ew
    nw = qw * ew - qx * ex - qy * ey - qz * ez
    norm = math.sqrt(nx * nx + ny * ny + nz * nz + nw * nw)
    q[3], q[4], q[5], q[6] = nx / norm, ny / norm, nz / norm, nw / norm


@nb.njit(cache=True)
def kinematics(
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
) -> None:
    """World placement and velocity of every joint and point of interest (into ``work``)."""
    nj = ints[H_NJ]
    rot = work[ints[W_ROT] : ints[W_ROT] + 9 * nj]
    pos = work[ints[W_POS] : ints[W_POS] + 3 * nj]
    om = work[ints[W_OMEGA] : ints[W_OMEGA] + 3 * nj]
    vel = work[ints[W_VEL] : ints[W_VEL] + 3 * nj]
    parent = ints[ints[I_PARENT] : ints[I_PARENT] + nj]
    jtype = ints[ints[I_JTYPE] : ints[I_JTYPE] + nj]
    idxq = ints[ints[I_IDXQ] : ints[I_IDXQ] + nj]
    idxv = ints[ints[I_IDXV] : ints[I_IDXV] + nj]
    axis = reals[ints[R_AXIS] : ints[R_AXIS] + 3 * nj]
    prot = reals[ints[R_ROT] : ints[R_ROT] + 9 * nj]
    ptr = reals[ints[R_TRANS] : ints[R_TRANS] + 3 * nj]
    jflags = ints[ints[I_JFLAGS] : ints[I_JFLAGS] + nj]
    for k in range(9):
        rot[k] = 1.0 if k % 4 == 0 else 0.0
    for k in range(3):
        pos[k] = 0.0
        om[k] = 0.0
        vel[k] = 0.0
    tmp = np.empty(9)
    rr = np.empty(9)
    for j in range(1, nj):
        t = jtype[j]
        p = parent[j]
        r9 = 9 * j
        r3 = 3 * j
        if t == J_FREEFLYER:
            iq = idxq[j]
            iv = idxv[j]
            _quat_to_rot(q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6], tmp)
            for k in range(9):
                rot[r9 + k] = tmp[k]
            for k in range(3):
                pos[r3 + k] = q[iq + k]
            for a in range(3):
                om[r3 + a] = (
                    tmp[3 * a] * v[iv + 3] + tmp[3 * a + 1] * v[iv + 4] + tmp[3 * a + 2] * v[iv + 5]
                )
                vel[r3 + a] = (
                    tmp[3 * a] * v[iv] + tmp[3 * a + 1] * v[iv + 1] + tmp[3 * a + 2] * v[iv + 2]
                )
            continue
        flags = jflags[j]
        if flags >= 4:  # identity placement rotation: tmp = R_parent
            for k in range(9):
                tmp[k] = rot[9 * p + k]
        else:  # parent rotation times placement rotation
            for a in range(3):
                for b in range(3):
                    s = 0.0
                    for c in range(3):
                        s += rot[9 * p + 3 * a + c] * prot[r9 + 3 * c + b]
                    tmp[3 * a + b] = s
        # origin
        for a in range(3):
            s = pos[3 * p + a]
            for c in range(3):
                s += rot[9 * p + 3 * a + c] * ptr[r3 + c]
            pos[r3 + a] = s
        ax, ay, az = axis[r3], axis[r3 + 1], axis[r3 + 2]
        # world axis = (R_parent R_placement) axis (the joint motion keeps the axis)
        wx = tmp[0] * ax + tmp[1] * ay + tmp[2] * az
        wy = tmp[3] * ax + tmp[4] * ay + tmp[5] * az
        wz = tmp[6] * ax + tmp[7] * ay + tmp[8] * az
        qd = v[idxv[j]]
        qq = q[idxq[j]]
        dpx = pos[r3] - pos[3 * p]
        dpy = pos[r3 + 1] - pos[3 * p + 1]
        dpz = pos[r3 + 2] - pos[3 * p + 2]
        cx, cy, cz = _cross(om[3 * p], om[3 * p + 1], om[3 * p + 2], dpx, dpy, dpz)
        vel[r3] = vel[3 * p] + cx
        vel[r3 + 1] = vel[3 * p + 1] + cy
        vel[r3 + 2] = vel[3 * p + 2] + cz
        code = flags % 4
        if t == J_REVOLUTE and code < 3:
            # rotation about a coordinate axis: mix the two other columns of tmp
            cq = math.cos(qq)
            s_ = math.sin(qq)
            i0 = (code + 1) % 3
            i1 = (code + 2) % 3
            for a in range(3):
                c0 = tmp[3 * a + i0]
                c1 = tmp[3 * a + i1]
                rot[r9 + 3 * a + code] = tmp[3 * a + code]
                rot[r9 + 3 * a + i0] = cq * c0 + s_ * c1
                rot[r9 + 3 * a + i1] = cq * c1 - s_ * c0
            om[r3] = om[3 * p] + wx * qd
            om[r3 + 1] = om[3 * p + 1] + wy * qd
            om[r3 + 2] = om[3 * p + 2] + wz * qd
            continue
        if t == J_REVOLUTE:
            # R = tmp * Rodrigues(axis, qq)
            cq = math.cos(qq)
            s_ = math.sin(qq)
            C = 1.0 - cq
            rr[0] = cq + ax * ax * C
            rr[1] = ax * ay * C - az * s_
            rr[2] = ax * az * C + ay * s_
            rr[3] = ay * ax * C + az * s_
            rr[4] = cq + ay * ay * C
            rr[5] = ay * az * C - ax * s_
            rr[6] = az * ax * C - ay * s_
            rr[7] = az * ay * C + ax * s_
            rr[8] = cq + az * az * C
            for a in range(3):
                for b in range(3):
                    s2 = 0.0
                    for k in range(3):
                        s2 += tmp[3 * a + k] * rr[3 * k + b]
                    rot[r9 + 3 * a + b] = s2
            om[r3] = om[3 * p] + wx * qd
            om[r3 + 1] = om[3 * p + 1] + wy * qd
            om[r3 + 2] = om[3 * p + 2] + wz * qd
        else:  # prismatic
            for k in range(9):
                rot[r9 + k] = tmp[k]
            pos[r3] += wx * qq
            pos[r3 + 1] += wy * qq
            pos[r3 + 2] += wz * qq
            om[r3] = om[3 * p]
            om[r3 + 1] = om[3 * p + 1]
            om[r3 + 2] = om[3 * p + 2]
            # the origin slid by u qq, which the parent's rotation carries along too
            ex, ey, ez = _cross(om[3 * p], om[3 * p + 1], om[3 * p + 2], wx * qq, wy * qq, wz * qq)
            vel[r3] += wx * qd + ex
            vel[r3 + 1] += wy * qd + ey
            vel[r3 + 2] += wz * qd + ez
    # points of interest
    npt = ints[H_NPT]
    ptj = ints[ints[I_PTJOINT] : ints[I_PTJOINT] + npt]
    ploc = reals[ints[R_PTLOC] : ints[R_PTLOC] + 3 * npt]
    ppos = work[ints[W_PTPOS] : ints[W_PTPOS] + 3 * npt]
    pvel = work[ints[W_PTVEL] : ints[W_PTVEL] + 3 * npt]
    for i in range(npt):
        j = ptj[i]
        for a in range(3):
            s = pos[3 * j + a]
            for c in range(3):
                s += rot[9 * j + 3 * a + c] * ploc[3 * i + c]
            ppos[3 * i + a] = s
        rx = ppos[3 * i] - pos[3 * j]
        ry = ppos[3 * i + 1] - pos[3 * j + 1]
        rz = ppos[3 * i + 2] - pos[3 * j + 2]
        cx, cy, cz = _cross(om[3 * j], om[3 * j + 1], om[3 * j + 2], rx, ry, rz)
        pvel[3 * i] = vel[3 * j] + cx
        pvel[3 * i + 1] = vel[3 * j + 1] + cy
        pvel[3 * i + 2] = vel[3 * j + 2] + cz


@nb.njit(cache=True)
def point_jacobians(
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    points: NDArray[np.int64],
    out: NDArray[np.float64],
) -> None:
    """World-frame linear Jacobians (len(points), 3, nv) of points, after :func:`kinematics`."""
    nj = ints[H_NJ]
    parent = ints[ints[I_PARENT] : ints[I_PARENT] + nj]
    jtype = ints[ints[I_JTYPE] : ints[I_JTYPE] + nj]
    idxv = ints[ints[I_IDXV] : ints[I_IDXV] + nj]
    axis = reals[ints[R_AXIS] : ints[R_AXIS] + 3 * nj]
    prot = reals[ints[R_ROT] : ints[R_ROT] + 9 * nj]
    rot = work[ints[W_ROT] : ints[W_ROT] + 9 * nj]
    pos = work[ints[W_POS] : ints[W_POS] + 3 * nj]
    ptj = ints[ints[I_PTJOINT] : ints[I_PTJOINT] + ints[H_NPT]]
    ppos = work[ints[W_PTPOS] : ints[W_PTPOS] + 3 * ints[H_NPT]]
    out[:] = 0.0
    for n in range(points.size):
        i = points[n]
        px, py, pz = ppos[3 * i], ppos[3 * i + 1], ppos[3 * i + 2]
        j = ptj[i]
        while j > 0:
            t = jtype[j]
            iv = idxv[j]
            if t == J_FREEFLYER:
                rx, ry, rz = px - pos[3 * j], py - pos[3 * j + 1], pz - pos[3 * j + 2]
                for c in range(3):
                    ex, ey, ez = rot[9 * j + c], rot[9 * j + 3 + c], rot[9 * j + 6 + c]
                    out[n, 0, iv + c] = ex
                    out[n, 1, iv + c] = ey
                    out[n, 2, iv + c] = ez
                    cx, cy, cz = _cross(ex, ey, ez, rx, ry, rz)
                    out[n, 0, iv + 3 + c] = cx
                    out[n, 1, iv + 3 + c] = cy
                    out[n, 2, iv + 3 + c] = cz
            else:
                p = parent[j]
                wa = np.zeros(3)
                for a in range(3):
                    for b in range(3):
                        m = 0.0
                        for c in range(3):
                            m += rot[9 * p + 3 * a + c] * prot[9 * j + 3 * c + b]
                        wa[a] += m * axis[3 * j + b]
                if t == J_REVOLUTE:
                    cx, cy, cz = _cross(
                        wa[0],
                        wa[1],
                        wa[2],
                        px - pos[3 * j],
                        py - pos[3 * j + 1],
                        pz - pos[3 * j + 2],
                    )
                    out[n, 0, iv] = cx
                    out[n, 1, iv] = cy
                    out[n, 2, iv] = cz
                else:
                    out[n, 0, iv] = wa[0]
                    out[n, 1, iv] = wa[1]
                    out[n, 2, iv] = wa[2]
            j = parent[j]


@nb.njit(cache=True)
def contact_inverse_mass(
    jac: NDArray[np.float64], minv_upper: NDArray[np.float64], out: NDArray[np.float64]
) -> None:
    """Delassus matrix out = J M^-1 J^T of all contacts, (3 nc, 3 nc).

    ``jac`` is (nc, 3, nv); only the upper triangle of ``minv_upper`` is read (as
    ``pin.computeMinverse`` fills it) and only the non-zero columns of each Jacobian are used.
    """
    nc = jac.shape[0]
    nv = jac.shape[2]
    rows = 3 * nc
    flat = np.empty((rows, nv))
    for c in range(nc):
        for r in range(3):
            flat[3 * c + r] = jac[c, r]
    cols = np.zeros(nv, dtype=np.bool_)
    for i in range(rows):
        for k in range(nv):
            if flat[i, k] != 0.0:
                cols[k] = True
    used = np.flatnonzero(cols)
    nu = used.size
    tmp = np.empty((rows, nu))
    for i in range(rows):
        for a in range(nu):
            k = used[a]
            acc = 0.0
            for b in range(nu):
                m = used[b]
                w = minv_upper[k, m] if k <= m else minv_upper[m, k]
                acc += flat[i, m] * w
            tmp[i, a] = acc
    for i in range(rows):
        for j in range(i, rows):
            acc = 0.0
            for a in range(nu):
                acc += tmp[i, a] * flat[j, used[a]]
            out[i, j] = acc
            out[j, i] = acc


@nb.njit(cache=True)
def _solve_in_place(a: NDArray[np.float64], b: NDArray[np.float64], n: int) -> None:
    """Solve a[:n, :n] x = b[:n] by Gaussian elimination with partial pivoting; x -> b."""
    for col in range(n):
        piv = col
        big = abs(a[col, col])
        for r in range(col + 1, n):
            if abs(a[r, col]) > big:
                big = abs(a[r, col])
                piv = r
        if piv != col:
            for k in range(n):
                a[col, k], a[piv, k] = a[piv, k], a[col, k]
            b[col], b[piv] = b[piv], b[col]
        d = a[col, col]
        for r in range(col + 1, n):
            f = a[r, col] / d
            if f != 0.0:
                for k in range(col, n):
                    a[r, k] -= f * a[col, k]
                b[r] -= f * b[col]
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for k in range(r + 1, n):
            acc -= a[r, k] * b[k]
        b[r] = acc / a[r, r]


@nb.njit(cache=True)
def _generalized_forces(
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    tau: NDArray[np.float64],
) -> None:
    """Add J^T f of the point forces in work (backward pass over the tree)."""
    nj = ints[H_NJ]
    npt = ints[H_NPT]
    parent = ints[ints[I_PARENT] : ints[I_PARENT] + nj]
    jtype = ints[ints[I_JTYPE] : ints[I_JTYPE] + nj]
    idxv = ints[ints[I_IDXV] : ints[I_IDXV] + nj]
    axis = reals[ints[R_AXIS] : ints[R_AXIS] + 3 * nj]
    rot = work[ints[W_ROT] : ints[W_ROT] + 9 * nj]
    pos = work[ints[W_POS] : ints[W_POS] + 3 * nj]
    fj = work[ints[W_F] : ints[W_F] + 3 * nj]
    mj = work[ints[W_M] : ints[W_M] + 3 * nj]
    ptj = ints[ints[I_PTJOINT] : ints[I_PTJOINT] + npt]
    ppos = work[ints[W_PTPOS] : ints[W_PTPOS] + 3 * npt]
    pf = work[ints[W_PTF] : ints[W_PTF] + 3 * npt]
    fj[:] = 0.0
    mj[:] = 0.0
    for i in range(npt):
        f0, f1, f2 = pf[3 * i], pf[3 * i + 1], pf[3 * i + 2]
        if f0 == 0.0 and f1 == 0.0 and f2 == 0.0:
            continue
        j = ptj[i]
        cx, cy, cz = _cross(
            ppos[3 * i] - pos[3 * j],
            ppos[3 * i + 1] - pos[3 * j + 1],
            ppos[3 * i + 2] - pos[3 * j + 2],
            f0,
            f1,
            f2,
        )
        fj[3 * j] += f0
        fj[3 * j + 1] += f1
        fj[3 * j + 2] += f2
        mj[3 * j] += cx
        mj[3 * j + 1] += cy
        mj[3 * j + 2] += cz
    for j in range(nj - 1, 0, -1):
        t = jtype[j]
        iv = idxv[j]
        r3 = 3 * j
        if t == J_FREEFLYER:
            for c in range(3):
                tau[iv + c] += (
                    rot[9 * j + c] * fj[r3]
                    + rot[9 * j + 3 + c] * fj[r3 + 1]
                    + rot[9 * j + 6 + c] * fj[r3 + 2]
                )
                tau[iv + 3 + c] += (
                    rot[9 * j + c] * mj[r3]
                    + rot[9 * j + 3 + c] * mj[r3 + 1]
                    + rot[9 * j + 6 + c] * mj[r3 + 2]
                )
        else:
            # world axis: the joint frame's rotation times the local axis (the motion keeps it)
            ax, ay, az = axis[r3], axis[r3 + 1], axis[r3 + 2]
            wx = rot[9 * j] * ax + rot[9 * j + 1] * ay + rot[9 * j + 2] * az
            wy = rot[9 * j + 3] * ax + rot[9 * j + 4] * ay + rot[9 * j + 5] * az
            wz = rot[9 * j + 6] * ax + rot[9 * j + 7] * ay + rot[9 * j + 8] * az
            if t == J_REVOLUTE:
                tau[iv] += wx * mj[r3] + wy * mj[r3 + 1] + wz * mj[r3 + 2]
            else:
                tau[iv] += wx * fj[r3] + wy * fj[r3 + 1] + wz * fj[r3 + 2]
        p = parent[j]
        if p > 0:
            cx, cy, cz = _cross(
                pos[r3] - pos[3 * p],
                pos[r3 + 1] - pos[3 * p + 1],
                pos[r3 + 2] - pos[3 * p + 2],
                fj[r3],
                fj[r3 + 1],
                fj[r3 + 2],
            )
            fj[3 * p] += fj[r3]
            fj[3 * p + 1] += fj[r3 + 1]
            fj[3 * p + 2] += fj[r3 + 2]
            mj[3 * p] += mj[r3] + cx
            mj[3 * p + 1] += mj[r3 + 1] + cy
            mj[3 * p + 2] += mj[r3 + 2] + cz


@nb.njit(cache=True)
def _friction_secant(
    speed: float,
    fn: float,
    gt: float,
    dt: float,
    mus: float,
    mum: float,
    vm: float,
    veps: float,
) -> float:
    """Secant friction coefficient c = mu(v) F_n / v at the end-of-step slip v [N s/m].

    v solves the backward-Euler balance of one footpad, v + dt g_t mu(v) F_n = |v*|, given the
    friction-free predicted slip |v*| = ``speed``. In the viscous band (v < v_eps) this is
    v = |v*| / (1 + dt g_t c0) with c0 = F_n (mu_s / v_eps - k1); beyond it a bisection finds
    v on [v_eps, |v*|]. Without an effective mass (g_t = 0) it is the explicit secant at |v*|.
    """
    k1 = 1.5 * (mus - mum) / vm
    c0 = fn * (mus / veps - k1)
    if gt <= 0.0:
        if speed > 1e-12:
            return stribeck_scalar(speed, mus, mum, vm, veps) * fn / speed
        return c0
    if speed / (1.0 + dt * gt * c0) <= veps:
        return c0
    lo = veps
    hi = speed
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if mid + dt * gt * fn * stribeck_scalar(mid, mus, mum, vm, veps) > speed:
            hi = mid
        else:
            lo = mid
    v = 0.5 * (lo + hi)
    return stribeck_scalar(v, mus, mum, vm, veps) * fn / v


@nb.njit(cache=True)
def _tangent_basis(
    nx: float, ny: float, nz: float, hx: float, hy: float, hz: float
) -> tuple[float, float, float, float, float, float]:
    """Orthonormal tangent vectors t1, t2 of the plane normal to n, t1 near the hint h."""
    d = hx * nx + hy * ny + hz * nz
    t1x, t1y, t1z = hx - d * nx, hy - d * ny, hz - d * nz
    norm = math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
    if norm < 1e-6:  # hint along the normal: any other axis
        if abs(nx) < 0.9:
            t1x, t1y, t1z = _cross(nx, ny, nz, 1.0, 0.0, 0.0)
        else:
            t1x, t1y, t1z = _cross(nx, ny, nz, 0.0, 1.0, 0.0)
        norm = math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
    t1x, t1y, t1z = t1x / norm, t1y / norm, t1z / norm
    t2x, t2y, t2z = _cross(nx, ny, nz, t1x, t1y, t1z)
    return t1x, t1y, t1z, t2x, t2y, t2z


@nb.njit(cache=True)
def tangent_delassus(
    ints: NDArray[np.int64], reals: NDArray[np.float64], work: NDArray[np.float64]
) -> None:
    """Project the Delassus matrix on each footpad's normal and tangent plane.

    Called by the simulation after each refresh of W = J M^-1 J^T (after :func:`kinematics`):
    stores each footpad's tangent basis (from the terrain normal below it), the inverse
    effective masses along the normals, and the tangential Delassus matrix W_tt (2 nc, 2 nc)
    that the friction solve of :func:`_contacts` uses until the next refresh.
    """
    nc = ints[H_NC]
    npt = ints[H_NPT]
    n3 = 3 * nc
    cpt = ints[ints[I_CPT] : ints[I_CPT] + nc]
    ppos = work[ints[W_PTPOS] : ints[W_PTPOS] + 3 * npt]
    wdel = reals[ints[R_GINV] : ints[R_GINV] + 9 * nc * nc]
    tb = reals[ints[R_TBASIS] : ints[R_TBASIS] + 6 * nc]
    gnn = reals[ints[R_GNN] : ints[R_GNN] + nc]
    wtt = reals[ints[R_WTT] : ints[R_WTT] + 4 * nc * nc]
    nrm = np.empty(3 * nc)
    for c in range(nc):
        i = cpt[c]
        _, gx, gy = _terrain(ppos[3 * i], ppos[3 * i + 1], ints, reals)
        inv = 1.0 / math.sqrt(1.0 + gx * gx + gy * gy)
        nx, ny, nz = -gx * inv, -gy * inv, inv
        nrm[3 * c], nrm[3 * c + 1], nrm[3 * c + 2] = nx, ny, nz
        t = _tangent_basis(nx, ny, nz, 1.0, 0.0, 0.0)
        for k in range(6):
            tb[6 * c + k] = t[k]
        acc = 0.0
        for a in range(3):
            for b in range(3):
                acc += nrm[3 * c + a] * wdel[(3 * c + a) * n3 + 3 * c + b] * nrm[3 * c + b]
        gnn[c] = acc
    for c in range(nc):
        for d in range(nc):
            for a in range(2):
                for b in range(2):
                    acc = 0.0
                    for r in range(3):
                        tr = tb[6 * c + 3 * a + r]
                        for s_ in range(3):
                            acc += tr * wdel[(3 * c + r) * n3 + 3 * d + s_] * tb[6 * d + 3 * b + s_]
                    wtt[(2 * c + a) * 2 * nc + 2 * d + b] = acc


@nb.njit(cache=True)
def _contacts(
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    dt: float,
    advance: bool,
) -> float:
    """Normal and friction forces of all footpads, added to the point forces.

    Returns the contacts' elastic energy [J].

    The normal damping is backward Euler along each footpad's normal with its own inverse
    effective mass g_n. Friction is backward Euler of the secant damper F = -c v_t (c from
    :func:`_friction_secant`, the exact backward Euler of one footpad), solved for all footpads
    in contact together with the tangential Delassus matrix W_tt of the last refresh:
    (C^-1 + dt W_tt) F = -v*, where v* is the slip the footpads would reach at the end of the
    step without friction, predicted from the change of their slip over the last step minus
    the part of it that friction caused (dt W_tt F_prev), low-pass filtered. Each force is then
    capped at mu_s F_n. The tangent basis of the refresh is re-orthogonalised against the
    current normal.
    """
    nc = ints[H_NC]
    npt = ints[H_NPT]
    par = ints[R_PARAMS]
    cpt = ints[ints[I_CPT] : ints[I_CPT] + nc]
    rad = reals[ints[R_RADIUS] : ints[R_RADIUS] + nc]
    cout = work[ints[W_COUT] : ints[W_COUT] + C_WIDTH * nc]
    tb = reals[ints[R_TBASIS] : ints[R_TBASIS] + 6 * nc]
    gnn_all = reals[ints[R_GNN] : ints[R_GNN] + nc]
    wtt = reals[ints[R_WTT] : ints[R_WTT] + 4 * nc * nc]
    o_prev = ints[W_VPREV]
    vprev = work[o_prev : o_prev + 2 * nc]  # previous slip in the stored basis
    ubar = work[o_prev + 2 * nc : o_prev + 4 * nc]  # filtered friction-free slip change
    fprev = work[o_prev + 4 * nc : o_prev + 6 * nc]  # previous friction, stored basis
    ppos = work[ints[W_PTPOS] : ints[W_PTPOS] + 3 * npt]
    pvel = work[ints[W_PTVEL] : ints[W_PTVEL] + 3 * npt]
    pf = work[ints[W_PTF] : ints[W_PTF] + 3 * npt]
    pfd = work[ints[W_PTFD] : ints[W_PTFD] + 3 * npt]
    ck, cd, chc = reals[par + P_CK], reals[par + P_CD], reals[par + P_CHC]
    mus, mum, vm, veps = (
        reals[par + P_MUS],
        reals[par + P_MUM],
        reals[par + P_VM],
        reals[par + P_VEPS],
    )
    law = ints[H_LAW]
    n2 = 2 * nc
    sc = ints[W_SCRATCH]
    basis = work[sc : sc + 6 * nc].reshape((nc, 6))
    o2 = sc + 6 * nc
    vstar = work[o2 : o2 + n2]
    o2 += n2
    coef = work[o2 : o2 + nc]
    o2 += nc
    fnorm = work[o2 : o2 + nc]
    o2 += nc
    activef = work[o2 : o2 + nc]
    o2 += nc
    e_contact = 0.0
    max_depth = -1e300
    n_active = 0
    for c in range(nc):
        i = cpt[c]
        o = C_WIDTH * c
        px, py, pz = ppos[3 * i], ppos[3 * i + 1], ppos[3 * i + 2]
        vx, vy, vz = pvel[3 * i], pvel[3 * i + 1], pvel[3 * i + 2]
        h, gx, gy = _terrain(px, py, ints, reals)
        inv = 1.0 / math.sqrt(1.0 + gx * gx + gy * gy)
        nx, ny, nz = -gx * inv, -gy * inv, inv
        depth = rad[c] - (pz - h) * nz
        if depth > max_depth:
            max_depth = depth
        cout[o + C_DEPTH] = depth
        cout[o + C_NX] = nx
        cout[o + C_NY] = ny
        cout[o + C_NZ] = nz
        cout[o + C_FTX] = 0.0
        cout[o + C_FTY] = 0.0
        cout[o + C_FTZ] = 0.0
        # slip in the stored basis, re-orthogonalised against the current normal
        t = _tangent_basis(nx, ny, nz, tb[6 * c], tb[6 * c + 1], tb[6 * c + 2])
        for k in range(6):
            basis[c, k] = t[k]
        s1 = vx * t[0] + vy * t[1] + vz * t[2]
        s2 = vx * t[3] + vy * t[4] + vz * t[5]
        if advance:
            # friction-free slip change over the last step: its change minus dt W_tt F_prev
            for a in range(2):
                acc = 0.0
                row = (2 * c + a) * n2
                for k in range(n2):
                    acc += wtt[row + k] * fprev[k]
                change = (s1 if a == 0 else s2) - vprev[2 * c + a]
                ubar[2 * c + a] += PREDICTOR_GAIN * (change - dt * acc - ubar[2 * c + a])
        vprev[2 * c] = s1
        vprev[2 * c + 1] = s2
        if depth <= 0.0:
            cout[o + C_RATE] = 0.0
            cout[o + C_FN] = 0.0
            cout[o + C_FNAPP] = 0.0
            cout[o + C_SLIP] = 0.0
            cout[o + C_ACTIVE] = 0.0
            cout[o + C_GT] = 0.0
            continue
        vn = vx * nx + vy * ny + vz * nz
        rate = -vn
        gnn = gnn_all[c]
        gt = 0.5 * (wtt[(2 * c) * n2 + 2 * c] + wtt[(2 * c + 1) * n2 + 2 * c + 1])
        cout[o + C_GT] = gt
        elastic = ck * depth * math.sqrt(depth)
        # Normal damping, backward Euler along the normal with the footpad's effective mass:
        # c_n rate / (1 + dt c_n g_n), c_n = D (Kelvin-Voigt) or K delta^1.5 c (Hunt-Crossley).
        cn = chc * elastic if law == HUNT_CROSSLEY_LAW else cd
        fn = elastic + cn * rate / (1.0 + dt * cn * gnn)
        if fn < 0.0:
            fn = 0.0
        law_fn = elastic + cn * rate
        cout[o + C_FNAPP] = fn
        e_contact += 0.4 * ck * depth * depth * math.sqrt(depth)
        # Dissipative part: the damping term, or minus the elastic term where the clamp at
        # zero cuts it (fast separation), so the energy budget stays exact.
        fdamp = fn - elastic
        cout[o + C_RATE] = rate
        cout[o + C_FN] = law_fn if law_fn > 0.0 else 0.0
        cout[o + C_ACTIVE] = 1.0
        cout[o + C_SLIP] = math.sqrt(s1 * s1 + s2 * s2)
        pf[3 * i] += fn * nx
        pf[3 * i + 1] += fn * ny
        pf[3 * i + 2] += fn * nz
        pfd[3 * i] += fdamp * nx
        pfd[3 * i + 1] += fdamp * ny
        pfd[3 * i + 2] += fdamp * nz
        if fn <= 0.0:
            continue
        p1 = s1 + ubar[2 * c]
        p2 = s2 + ubar[2 * c + 1]
        vstar[2 * n_active] = p1
        vstar[2 * n_active + 1] = p2
        coef[n_active] = _friction_secant(
            math.sqrt(p1 * p1 + p2 * p2), fn, gt, dt, mus, mum, vm, veps
        )
        fnorm[n_active] = fn
        activef[n_active] = c
        n_active += 1
    for k in range(n2):
        fprev[k] = 0.0
    energy = work[ints[W_ENERGY] : ints[W_ENERGY] + E_WIDTH]
    energy[E_MAXDEPTH] = max_depth
    if n_active == 0:
        return e_contact
    # (C^-1 + dt W_tt) F = -v*, over the footpads in contact (symmetric positive definite)
    m = 2 * n_active
    amat = work[o2 : o2 + m * m].reshape((m, m))
    o2 += 4 * nc * nc
    rhs = work[o2 : o2 + m]
    for ia in range(n_active):
        c = int(activef[ia])
        for ja in range(n_active):
            d = int(activef[ja])
            for a in range(2):
                row = (2 * c + a) * n2 + 2 * d
                amat[2 * ia + a, 2 * ja] = dt * wtt[row]
                amat[2 * ia + a, 2 * ja + 1] = dt * wtt[row + 1]
        inv_c = 1.0 / coef[ia]
        amat[2 * ia, 2 * ia] += inv_c
        amat[2 * ia + 1, 2 * ia + 1] += inv_c
        rhs[2 * ia] = -vstar[2 * ia]
        rhs[2 * ia + 1] = -vstar[2 * ia + 1]
    _solve_in_place(amat, rhs, m)
    for ia in range(n_active):
        c = int(activef[ia])
        f1 = rhs[2 * ia]
        f2 = rhs[2 * ia + 1]
        mag = math.sqrt(f1 * f1 + f2 * f2)
        cap = mus * fnorm[ia]
        if mag > cap:
            f1 *= cap / mag
            f2 *= cap / mag
        fprev[2 * c] = f1
        fprev[2 * c + 1] = f2
        fx = f1 * basis[c, 0] + f2 * basis[c, 3]
        fy = f1 * basis[c, 1] + f2 * basis[c, 4]
        fz = f1 * basis[c, 2] + f2 * basis[c, 5]
        o = C_WIDTH * c
        cout[o + C_FTX] = fx
        cout[o + C_FTY] = fy
        cout[o + C_FTZ] = fz
        i = cpt[c]
        pf[3 * i] += fx
        pf[3 * i + 1] += fy
        pf[3 * i + 2] += fz
        pfd[3 * i] += fx
        pfd[3 * i + 1] += fy
        pfd[3 * i + 2] += fz
    return e_contact


@nb.njit(cache=True)
def step_packed(
    state: NDArray[np.float64],
    a: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
) -> int:
    """:func:`step_kernel` with q, v, tau packed in one array and dt, advance in the tables.

    ``state`` is q (nq), v (nv) and tau (nv) back to back; dt is the parameter slot P_DT and
    the advance flag is ``ints[H_ADVANCE]``. Five arguments cross into numba instead of nine,
    which is most of the call's cost.
    """
    nq = ints[H_NQ]
    nv = ints[H_NV]
    return step_kernel(
        state[:nq],
        state[nq : nq + nv],
        a,
        state[nq + nv : nq + 2 * nv],
        ints,
        reals,
        work,
        reals[ints[R_PARAMS] + P_DT],
        ints[H_ADVANCE] != 0,
    )


@nb.njit(cache=True)
def step_kernel(
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    a: NDArray[np.float64],
    tau: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    dt: float,
    advance: bool,
) -> int:
    """Advance by dt with acceleration ``a`` (if ``advance``), then compute ``tau``.

    Returns a status code: 0 ok, 1 non-finite state, 2 runaway velocity.
    """
    nq = ints[H_NQ]
    nv = ints[H_NV]
    nj = ints[H_NJ]
    npt = ints[H_NPT]
    na = ints[H_NA]
    ns = ints[H_NS]
    par = ints[R_PARAMS]
    energy = work[ints[W_ENERGY] : ints[W_ENERGY] + E_WIDTH]
    stau = work[ints[W_STAU] : ints[W_STAU] + ns]
    sq = ints[ints[I_SQ] : ints[I_SQ] + ns]
    sv = ints[ints[I_SV] : ints[I_SV] + ns]
    skd = reals[ints[R_SKD] : ints[R_SKD] + ns]
    pfd = work[ints[W_PTFD] : ints[W_PTFD] + 3 * npt]
    pvel = work[ints[W_PTVEL] : ints[W_PTVEL] + 3 * npt]
    jtype = ints[ints[I_JTYPE] : ints[I_JTYPE] + nj]
    idxq = ints[ints[I_IDXQ] : ints[I_IDXQ] + nj]
    idxv = ints[ints[I_IDXV] : ints[I_IDXV] + nj]
    if advance:
        for i in range(nv):
            v[i] += dt * a[i]
        # servo work with the implicit damping part (-Kd dt a) included: tau_n . v_{n+1} dt
        w = 0.0
        for k in range(ns):
            w += (stau[k] - skd[k] * dt * a[sv[k]]) * v[sv[k]]
        energy[E_SERVO_WORK] += dt * w
        for j in range(1, nj):
            if jtype[j] == J_FREEFLYER:
                integrate_freeflyer(q[idxq[j] : idxq[j] + 7], v[idxv[j] : idxv[j] + 6], dt)
            else:
                q[idxq[j]] += dt * v[idxv[j]]
    # guards
    vmax = reals[par + P_VMAX]
    for i in range(nq):
        if not math.isfinite(q[i]):
            energy[E_BADINDEX] = i
            return STATUS_NONFINITE
    for i in range(nv):
        if not math.isfinite(v[i]):
            energy[E_BADINDEX] = nq + i
            return STATUS_NONFINITE
        if abs(v[i]) > vmax:
            energy[E_BADINDEX] = nq + i
            return STATUS_RUNAWAY
    kinematics(q, v, ints, reals, work)
    if advance:
        d = 0.0
        for i in range(3 * npt):
            d -= pfd[i] * pvel[i]
        energy[E_DISS] += dt * d
    pf = work[ints[W_PTF] : ints[W_PTF] + 3 * npt]
    ppos = work[ints[W_PTPOS] : ints[W_PTPOS] + 3 * npt]
    pf[:] = 0.0
    pfd[:] = 0.0
    # ---- contacts
    e_contact = _contacts(ints, reals, work, dt, advance)
    energy[E_CONTACT] = e_contact
    # ---- absorbers
    aup = ints[ints[I_AUP] : ints[I_AUP] + na]
    alo = ints[ints[I_ALO] : ints[I_ALO] + na]
    arest = reals[ints[R_AREST] : ints[R_AREST] + na]
    amax = reals[ints[R_AMAX] : ints[R_AMAX] + na]
    aout = work[ints[W_AOUT] : ints[W_AOUT] + A_WIDTH * na]
    ak, ad, af0, aks, ads = (
        reals[par + P_AK],
        reals[par + P_AD],
        reals[par + P_AF0],
        reals[par + P_AKS],
        reals[par + P_ADS],
    )
    e_abs = 0.0
    for k in range(na):
        u = aup[k]
        lo = alo[k]
        dx = ppos[3 * lo] - ppos[3 * u]
        dy = ppos[3 * lo + 1] - ppos[3 * u + 1]
        dz = ppos[3 * lo + 2] - ppos[3 * u + 2]
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        ux, uy, uz = dx / length, dy / length, dz / length
        rate = -(
            ux * (pvel[3 * lo] - pvel[3 * u])
            + uy * (pvel[3 * lo + 1] - pvel[3 * u + 1])
            + uz * (pvel[3 * lo + 2] - pvel[3 * u + 2])
        )
        stroke = arest[k] - length
        force = absorber_force_scalar(stroke, rate, amax[k], ak, ad, af0, aks, ads)
        fd = ad * rate
        if aks * stroke < af0 + ak * stroke:
            fd += ads * rate
        if stroke > amax[k]:
            fd += ads * rate
        e_abs += absorber_energy_scalar(stroke, amax[k], ak, af0, aks)
        aout[A_WIDTH * k + A_STROKE] = stroke
        aout[A_WIDTH * k + A_RATE] = rate
        aout[A_WIDTH * k + A_FORCE] = force
        pf[3 * lo] += force * ux
        pf[3 * lo + 1] += force * uy
        pf[3 * lo + 2] += force * uz
        pf[3 * u] -= force * ux
        pf[3 * u + 1] -= force * uy
        pf[3 * u + 2] -= force * uz
        pfd[3 * lo] += fd * ux
        pfd[3 * lo + 1] += fd * uy
        pfd[3 * lo + 2] += fd * uz
        pfd[3 * u] -= fd * ux
        pfd[3 * u + 1] -= fd * uy
        pfd[3 * u + 2] -= fd * uz
    energy[E_ABSORBER] = e_abs
    # ---- generalized forces
    for i in range(nv):
        tau[i] = 0.0
    _generalized_forces(ints, reals, work, tau)
    # ---- servos (explicit PD part plus a feedforward torque, clamped; the damping's implicit
    # part is in the armature)
    starget = reals[ints[R_STARGET] : ints[R_STARGET] + ns]
    skp = reals[ints[R_SKP] : ints[R_SKP] + ns]
    stmax = reals[ints[R_STMAX] : ints[R_STMAX] + ns]
    sff = reals[ints[R_SFF] : ints[R_SFF] + ns]
    for k in range(ns):
        t = skp[k] * (starget[k] - q[sq[k]]) - skd[k] * v[sv[k]] + sff[k]
        if t > stmax[k]:
            t = stmax[k]
        elif t < -stmax[k]:
            t = -stmax[k]
        stau[k] = t
        tau[sv[k]] += t
    return STATUS_OK
