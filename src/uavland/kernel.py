"""The compiled step kernel: kinematics, forces and the update of the state.

One step of :class:`~uavland.simulation.Simulation` from the state (q, v) at t_k:

1. :func:`stage_forces`: the world placement and velocity of every joint and point of interest
   (:func:`kinematics`), the absorber forces and the servo torques at the state, mapped to
   generalized forces by a backward pass over the tree (the transpose of the point Jacobians,
   never formed): tau_nc.
2. The articulated-body algorithm (:mod:`uavland.aba`) gives the contact-free acceleration
   a_nc = ABA(q, v, tau_nc) and the bodies' spatial accelerations, from which
   :func:`foot_accelerations` takes each footpad's contact-free acceleration.
3. :func:`stage_contacts`: the footpads' contact dynamics over the step, resolved on
   sub-steps (:mod:`uavland.contact_step`), give each footpad's impulse; their mean forces
   are mapped to generalized forces tau_c.
4. The acceleration is a = a_nc + M^-1 tau_c (the second solve reuses the articulated
   inertias of step 2).
5. :func:`position_correction`: the semi-implicit update below moves each footpad as if the
   step's velocity change had come at its start, the contact integration as the impulse
   really came; a correction dq = M^-1 J^T c (a third solve) puts the footpads where their
   contact integration put them.
6. :func:`stage_advance` moves the state by semi-implicit Euler on the Lie group:
   v += dt a, then q = q (+) (dt v + dq) (the free flyer through SE(3)'s exponential, as
   ``pin.integrate`` does), books the step's energies and advances the friction state.

Everything it needs is packed into three flat arrays (integers, reals, scratch/outputs) whose
offsets sit in the header slots below, so that a call crosses the Python/numba boundary
cheaply. The kernel is tested against the Pinocchio computations it replaces (placements,
velocities, Jacobians, ``pin.integrate``, ``pin.aba``).

Every compiled function of the step (here and in :mod:`uavland.aba`,
:mod:`uavland.contact_step`, :mod:`uavland.contact`, :mod:`uavland.absorber`,
:mod:`uavland.actuators`) uses numba's ``error_model="numpy"``: a float division by zero gives
inf or NaN, as it does in numpy and in the reference path's ``pin.aba``, instead of numba's
default ``ZeroDivisionError``, and the guards (:func:`stage_forces`, at every state of both
forward-dynamics paths) turn a non-finite or runaway state into
:class:`~uavland.errors.SimulationDiverged`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import NDArray

from uavland.absorber import absorber_energy_scalar, absorber_force_parts_scalar
from uavland.actuators import servo_torque_scalar
from uavland.contact import normal_force_scalar, stribeck_scalar
from uavland.contact_step import (
    MODE_NONE,
    crossing_time,
    footpads_step,
    substep_count,
    touching_law,
)
from uavland.layout import (
    ABSORBER_OUT_WIDTH,
    CONTACT_OUT_WIDTH,
    ENERGY_WIDTH,
    FRICTION_STATE_WIDTH,
    N_CONTACT_PARAMS,
    PEAK_WIDTH,
    TOUCH_WIDTH,
    AbsorberOut,
    Clock,
    ContactOut,
    Energy,
    FrictionState,
    Header,
    Param,
)
from uavland.stability import stability_distance_fast

# Joint types understood by the kernel.
J_UNIVERSE, J_FREEFLYER, J_REVOLUTE, J_PRISMATIC = 0, 1, 2, 3
# Terrain primitives (summed, as uavland.terrain.Compound does).
T_FLAT, T_STEP, T_SLOPE, T_HEIGHTFIELD = 0, 1, 2, 3
PRIM_WIDTH = 8


STATUS_OK, STATUS_NONFINITE, STATUS_RUNAWAY = 0, 1, 2
#: A free flyer's quaternion is an orientation while |q|^2 is within this of 1 [-]: far above
#: the round-off of the step's renormalisation (1e-16) and of a quaternion written with seven
#: digits (1e-7), far below a quaternion that lost its norm (an all-zero one: |q|^2 = 0).
QUATERNION_NORM2_TOLERANCE = 1e-6
#: The fixed part of the small scratch Header.W_SCRATCH (then 6 nj for point_increments).
TMP_FIXED = 51


def tmp_size(nj: int) -> int:
    """Size of the Header.W_SCRATCH block for nj joints."""
    return TMP_FIXED + 6 * nj


#: A position correction that moves no footpad by more than this is not applied [m]: a
#: thousandth of a nanometre (a footpad at rest has e ~ 1e-20 m). 1e-10 m would skip the
#: corrections of a standing vehicle's last vibrations (2e-11 m, seen) and save 0.6 us a step,
#: but a threshold that such values cross makes the compiled and the reference paths take
#: different decisions on round-off (tests/unit/test_aba.py); kept far below them.
CORRECTION_FLOOR_M = 1e-12
#: Scratch of the footpad integrator per footpad (displacement, velocity, two force sets).
FOOTPAD_SCRATCH = 15


def contact_scratch_size(nc: int) -> int:
    """Size of the Header.W_CONTACT_SCRATCH block for nc footpads."""
    return FOOTPAD_SCRATCH * nc + 9 + 13 * nc + 3 * nc


@nb.njit(cache=True, inline="always", error_model="numpy")
def _cross(
    a0: float, a1: float, a2: float, b0: float, b1: float, b2: float
) -> tuple[float, float, float]:
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@nb.njit(cache=True, error_model="numpy")
def _terrain(
    x: float, y: float, ints: NDArray[np.int64], reals: NDArray[np.float64]
) -> tuple[float, float, float]:
    """Height and gradient (h, dh/dx, dh/dy) of the packed terrain at (x, y)."""
    nprim = ints[Header.N_TERRAIN_PRIMITIVES]
    base = ints[Header.R_TERRAIN_PRIMITIVES]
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


@nb.njit(cache=True, error_model="numpy")
def _lone_step(ints: NDArray[np.int64], reals: NDArray[np.float64]) -> int:
    """Offset of the terrain's Step primitive if the terrain is one Step and flats, else -1.

    Such a terrain is a solid whose riser and edge are contact surfaces
    (:func:`_step_contact`, :meth:`uavland.terrain.Step.sphere_contact`).
    """
    found = -1
    for k in range(ints[Header.N_TERRAIN_PRIMITIVES]):
        o = ints[Header.R_TERRAIN_PRIMITIVES] + k * PRIM_WIDTH
        kind = int(reals[o])
        if kind == T_STEP and found < 0:
            found = o
        elif kind != T_FLAT:
            return -1
    return found


@nb.njit(cache=True, error_model="numpy")
def _step_contact(
    depth: float,
    h: float,
    x: float,
    y: float,
    z: float,
    radius: float,
    reals: NDArray[np.float64],
    o: int,
) -> tuple[float, float, float, float]:
    """A sphere against the step solid of primitive ``o``: (depth, nx, ny, nz).

    ``depth`` is the tread's (the height map's rule) and is kept wherever the tread is the
    nearest feature; the edge line or the riser take over where they are nearer (the rules of
    :meth:`uavland.terrain.Step.sphere_contact`, whose twin this is).
    """
    ux, uy, edge, height = reals[o + 1], reals[o + 2], reals[o + 3], reals[o + 4]
    s = x * ux + y * uy - edge
    towards = -1.0 if s >= 0.0 else 1.0  # along u, towards the other tread
    rise = -height if s >= 0.0 else height  # the other tread above this one
    a = abs(s)
    dz = z - h
    if rise > 0.0:
        above = dz - rise
        if above >= 0.0:
            corner = math.hypot(a, above)
            if corner < dz and corner > 0.0:
                horizontal = -towards * a / corner
                return radius - corner, horizontal * ux, horizontal * uy, above / corner
        elif dz >= 0.0 and a < dz:
            return radius - a, -towards * ux, -towards * uy, 0.0
    elif rise < 0.0 and dz < 0.0 and a < -dz:
        return radius + a, towards * ux, towards * uy, 0.0
    return depth, 0.0, 0.0, 1.0


@nb.njit(cache=True, error_model="numpy")
def _locate(axis: NDArray[np.float64], value: float) -> tuple[int, float, float]:
    """Cell index, fraction and derivative factor (1 / width, 0 where clamped) on a grid axis.

    As :class:`uavland.terrain.Heightfield`: beyond the grid the value is clamped to its border
    (and the derivative along the axis is zero); on the border lines themselves, as on every
    grid line, the cell is the one on the + side, or the last cell on the last line.
    """
    n = axis.size
    if value < axis[0]:
        return 0, 0.0, 0.0
    if value > axis[n - 1]:
        return n - 2, 1.0, 0.0
    if value == axis[n - 1]:
        return n - 2, 1.0, 1.0 / (axis[n - 1] - axis[n - 2])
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


@nb.njit(cache=True, error_model="numpy")
def _heightfield(
    x: float, y: float, ints: NDArray[np.int64], reals: NDArray[np.float64]
) -> tuple[float, float, float]:
    nx = ints[Header.N_HEIGHTFIELD_X]
    ny = ints[Header.N_HEIGHTFIELD_Y]
    ax = reals[ints[Header.R_HEIGHTFIELD_X] : ints[Header.R_HEIGHTFIELD_X] + nx]
    ay = reals[ints[Header.R_HEIGHTFIELD_Y] : ints[Header.R_HEIGHTFIELD_Y] + ny]
    zo = ints[Header.R_HEIGHTFIELD_Z]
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


@nb.njit(cache=True, error_model="numpy")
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


@nb.njit(cache=True, error_model="numpy")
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


@nb.njit(cache=True, error_model="numpy")
def kinematics(
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
) -> None:
    """World placement and velocity of every joint and point of interest (into ``work``)."""
    nj = ints[Header.N_JOINTS]
    rot = work[ints[Header.W_JOINT_ROT] : ints[Header.W_JOINT_ROT] + 9 * nj]
    pos = work[ints[Header.W_JOINT_POS] : ints[Header.W_JOINT_POS] + 3 * nj]
    om = work[ints[Header.W_JOINT_OMEGA] : ints[Header.W_JOINT_OMEGA] + 3 * nj]
    vel = work[ints[Header.W_JOINT_VEL] : ints[Header.W_JOINT_VEL] + 3 * nj]
    parent = ints[ints[Header.I_PARENT] : ints[Header.I_PARENT] + nj]
    jtype = ints[ints[Header.I_JOINT_TYPE] : ints[Header.I_JOINT_TYPE] + nj]
    idxq = ints[ints[Header.I_IDX_Q] : ints[Header.I_IDX_Q] + nj]
    idxv = ints[ints[Header.I_IDX_V] : ints[Header.I_IDX_V] + nj]
    axis = reals[ints[Header.R_JOINT_AXIS] : ints[Header.R_JOINT_AXIS] + 3 * nj]
    prot = reals[ints[Header.R_JOINT_PLACEMENT_ROT] : ints[Header.R_JOINT_PLACEMENT_ROT] + 9 * nj]
    ptr = reals[
        ints[Header.R_JOINT_PLACEMENT_TRANS] : ints[Header.R_JOINT_PLACEMENT_TRANS] + 3 * nj
    ]
    jflags = ints[ints[Header.I_JOINT_FLAGS] : ints[Header.I_JOINT_FLAGS] + nj]
    for k in range(9):
        rot[k] = 1.0 if k % 4 == 0 else 0.0
    for k in range(3):
        pos[k] = 0.0
        om[k] = 0.0
        vel[k] = 0.0
    tmp = work[
        ints[Header.W_SCRATCH] : ints[Header.W_SCRATCH] + 9
    ]  # small scratch: no allocation per call
    rr = work[ints[Header.W_SCRATCH] + 9 : ints[Header.W_SCRATCH] + 18]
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
    npt = ints[Header.N_POINTS]
    ptj = ints[ints[Header.I_POINT_JOINT] : ints[Header.I_POINT_JOINT] + npt]
    ploc = reals[ints[Header.R_POINT_LOCAL] : ints[Header.R_POINT_LOCAL] + 3 * npt]
    ppos = work[ints[Header.W_POINT_POS] : ints[Header.W_POINT_POS] + 3 * npt]
    pvel = work[ints[Header.W_POINT_VEL] : ints[Header.W_POINT_VEL] + 3 * npt]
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


@nb.njit(cache=True, error_model="numpy")
def moved(q: NDArray[np.float64], reference: NDArray[np.float64], tolerance: float) -> bool:
    """Whether a joint, or the base's orientation, turned more than ``tolerance`` [rad].

    Joints: max |q_j - ref_j| over the coordinates after the free flyer's seven; the base:
    the angle 2 acos |<quat, quat_ref>| between the two quaternions.
    """
    for i in range(7, q.size):
        if abs(q[i] - reference[i]) > tolerance:
            return True
    dot = abs(q[3] * reference[3] + q[4] * reference[4] + q[5] * reference[5] + q[6] * reference[6])
    return 2.0 * math.acos(min(1.0, dot)) > tolerance


@nb.njit(cache=True, error_model="numpy")
def gather(
    packed: NDArray[np.float64],
    work: NDArray[np.float64],
    reals: NDArray[np.float64],
    from_packed: NDArray[np.int64],
    from_work: NDArray[np.int64],
    from_reals: NDArray[np.int64],
    out: NDArray[np.float64],
) -> None:
    """One logged sample: ``out`` = packed[from_packed], work[from_work], reals[from_reals].

    :meth:`uavland.simulation.Simulation.run` logs a sample with this one call instead of ten
    array copies (the indices say where each logged table lives).
    """
    k = 0
    for i in from_packed:
        out[k] = packed[i]
        k += 1
    for i in from_work:
        out[k] = work[i]
        k += 1
    for i in from_reals:
        out[k] = reals[i]
        k += 1


@nb.njit(cache=True, error_model="numpy")
def log_sample(
    packed: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    from_packed: NDArray[np.int64],
    from_work: NDArray[np.int64],
    from_reals: NDArray[np.int64],
    out: NDArray[np.float64],
    watch: bool,
) -> float:
    """Log a sample (:func:`gather`); with ``watch``, return its stability distance [m].

    The distance is the one :func:`stability_at` gives at the run's state, from the placements
    the step has just computed there (``work`` holds the kinematics of the logged q, v), so
    without a second forward kinematics. NaN when not asked.
    """
    gather(packed, work, reals, from_packed, from_work, from_reals, out)
    if not watch:
        return math.nan
    nc = ints[Header.N_CONTACTS]
    return stability_from_work(ints, reals, work, np.empty((nc, 3)), np.empty(3))


@nb.njit(cache=True, error_model="numpy")
def center_of_mass(
    ints: NDArray[np.int64], reals: NDArray[np.float64], work: NDArray[np.float64]
) -> tuple[float, float, float]:
    """The centre of mass [m] (world frame) of the joint placements in ``work``.

    sum_j m_j (p_j + R_j c_j) / sum_j m_j over the bodies, as Pinocchio's ``centerOfMass``
    (tests/unit/test_kernel.py checks the two agree to round-off).
    """
    nj = ints[Header.N_JOINTS]
    inertia = reals[ints[Header.R_INERTIA] : ints[Header.R_INERTIA] + 13 * nj]
    rot = work[ints[Header.W_JOINT_ROT] : ints[Header.W_JOINT_ROT] + 9 * nj]
    pos = work[ints[Header.W_JOINT_POS] : ints[Header.W_JOINT_POS] + 3 * nj]
    total = 0.0
    sx = 0.0
    sy = 0.0
    sz = 0.0
    for j in range(1, nj):
        m = inertia[13 * j]
        lx, ly, lz = inertia[13 * j + 1], inertia[13 * j + 2], inertia[13 * j + 3]
        r9 = 9 * j
        r3 = 3 * j
        sx += m * (pos[r3] + rot[r9] * lx + rot[r9 + 1] * ly + rot[r9 + 2] * lz)
        sy += m * (pos[r3 + 1] + rot[r9 + 3] * lx + rot[r9 + 4] * ly + rot[r9 + 5] * lz)
        sz += m * (pos[r3 + 2] + rot[r9 + 6] * lx + rot[r9 + 7] * ly + rot[r9 + 8] * lz)
        total += m
    return sx / total, sy / total, sz / total


@nb.njit(cache=True, error_model="numpy")
def stability_at(
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    feet: NDArray[np.float64],
    com: NDArray[np.float64],
) -> float:
    """The stability distance d_min [m] (paper eq. 5) at (q, v), compiled.

    The kinematics at q (into ``work``: give it a scratch copy, not a running simulation's),
    the footpads' world positions (into ``feet``, (nc, 3)) and the centre of mass (into
    ``com``), then :func:`uavland.stability.stability_distance_fast` of the footpads' xy.
    """
    kinematics(q, v, ints, reals, work)
    return stability_from_work(ints, reals, work, feet, com)


@nb.njit(cache=True, error_model="numpy")
def stability_from_work(
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    feet: NDArray[np.float64],
    com: NDArray[np.float64],
) -> float:
    """The stability distance d_min [m] of the placements in ``work``.

    The footpads' world positions go into ``feet`` (nc, 3) and the centre of mass into
    ``com``; the distance is :func:`uavland.stability.stability_distance_fast` of the
    footpads' xy about the centre of mass's.
    """
    nc = ints[Header.N_CONTACTS]
    npt = ints[Header.N_POINTS]
    cpt = ints[ints[Header.I_CONTACT_POINT] : ints[Header.I_CONTACT_POINT] + nc]
    ppos = work[ints[Header.W_POINT_POS] : ints[Header.W_POINT_POS] + 3 * npt]
    xy = np.empty((nc, 2))
    for c in range(nc):
        i = cpt[c]
        for a in range(3):
            feet[c, a] = ppos[3 * i + a]
        xy[c, 0] = feet[c, 0]
        xy[c, 1] = feet[c, 1]
    cx, cy, cz = center_of_mass(ints, reals, work)
    com[0] = cx
    com[1] = cy
    com[2] = cz
    return stability_distance_fast(xy, cx, cy)


@nb.njit(cache=True, error_model="numpy")
def point_jacobians(
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    points: NDArray[np.int64],
    out: NDArray[np.float64],
) -> None:
    """World-frame linear Jacobians (len(points), 3, nv) of points, after :func:`kinematics`."""
    nj = ints[Header.N_JOINTS]
    parent = ints[ints[Header.I_PARENT] : ints[Header.I_PARENT] + nj]
    jtype = ints[ints[Header.I_JOINT_TYPE] : ints[Header.I_JOINT_TYPE] + nj]
    idxv = ints[ints[Header.I_IDX_V] : ints[Header.I_IDX_V] + nj]
    axis = reals[ints[Header.R_JOINT_AXIS] : ints[Header.R_JOINT_AXIS] + 3 * nj]
    prot = reals[ints[Header.R_JOINT_PLACEMENT_ROT] : ints[Header.R_JOINT_PLACEMENT_ROT] + 9 * nj]
    rot = work[ints[Header.W_JOINT_ROT] : ints[Header.W_JOINT_ROT] + 9 * nj]
    pos = work[ints[Header.W_JOINT_POS] : ints[Header.W_JOINT_POS] + 3 * nj]
    ptj = ints[ints[Header.I_POINT_JOINT] : ints[Header.I_POINT_JOINT] + ints[Header.N_POINTS]]
    ppos = work[ints[Header.W_POINT_POS] : ints[Header.W_POINT_POS] + 3 * ints[Header.N_POINTS]]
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


@nb.njit(cache=True, error_model="numpy")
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


@nb.njit(cache=True, error_model="numpy")
def _generalized_forces(
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    tau: NDArray[np.float64],
) -> None:
    """Add J^T f of the point forces in work (backward pass over the tree)."""
    nj = ints[Header.N_JOINTS]
    npt = ints[Header.N_POINTS]
    parent = ints[ints[Header.I_PARENT] : ints[Header.I_PARENT] + nj]
    jtype = ints[ints[Header.I_JOINT_TYPE] : ints[Header.I_JOINT_TYPE] + nj]
    idxv = ints[ints[Header.I_IDX_V] : ints[Header.I_IDX_V] + nj]
    axis = reals[ints[Header.R_JOINT_AXIS] : ints[Header.R_JOINT_AXIS] + 3 * nj]
    rot = work[ints[Header.W_JOINT_ROT] : ints[Header.W_JOINT_ROT] + 9 * nj]
    pos = work[ints[Header.W_JOINT_POS] : ints[Header.W_JOINT_POS] + 3 * nj]
    fj = work[ints[Header.W_JOINT_FORCE] : ints[Header.W_JOINT_FORCE] + 3 * nj]
    mj = work[ints[Header.W_JOINT_MOMENT] : ints[Header.W_JOINT_MOMENT] + 3 * nj]
    ptj = ints[ints[Header.I_POINT_JOINT] : ints[Header.I_POINT_JOINT] + npt]
    ppos = work[ints[Header.W_POINT_POS] : ints[Header.W_POINT_POS] + 3 * npt]
    pf = work[ints[Header.W_POINT_FORCE] : ints[Header.W_POINT_FORCE] + 3 * npt]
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


@nb.njit(cache=True, error_model="numpy")
def _solve_block3(
    wdel: NDArray[np.float64], row: int, n3: int, e0: float, e1: float, e2: float
) -> tuple[float, float, float]:
    """Solve the 3 x 3 block of ``wdel`` at (row) for e, by Cramer's rule (it is SPD)."""
    a00, a01, a02 = wdel[row], wdel[row + 1], wdel[row + 2]
    a10, a11, a12 = wdel[row + n3], wdel[row + n3 + 1], wdel[row + n3 + 2]
    a20, a21, a22 = wdel[row + 2 * n3], wdel[row + 2 * n3 + 1], wdel[row + 2 * n3 + 2]
    c00 = a11 * a22 - a12 * a21
    c01 = a12 * a20 - a10 * a22
    c02 = a10 * a21 - a11 * a20
    det = a00 * c00 + a01 * c01 + a02 * c02
    if not det > 0.0:
        return 0.0, 0.0, 0.0
    inv = 1.0 / det
    x0 = (e0 * c00 + e1 * (a02 * a21 - a01 * a22) + e2 * (a01 * a12 - a02 * a11)) * inv
    x1 = (e0 * c01 + e1 * (a00 * a22 - a02 * a20) + e2 * (a02 * a10 - a00 * a12)) * inv
    x2 = (e0 * c02 + e1 * (a01 * a20 - a00 * a21) + e2 * (a00 * a11 - a01 * a10)) * inv
    return x0, x1, x2


@nb.njit(cache=True, error_model="numpy")
def _guards(
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
) -> int:
    """STATUS_OK, or the failure (non-finite or runaway state) with its coordinate recorded."""
    nq = ints[Header.NQ]
    nv = ints[Header.NV]
    energy = work[ints[Header.W_ENERGY] : ints[Header.W_ENERGY] + ENERGY_WIDTH]
    vmax = reals[ints[Header.R_PARAMS] + Param.MAX_SPEED]
    for i in range(nq):
        if not math.isfinite(q[i]):
            energy[Energy.BAD_INDEX] = i
            return STATUS_NONFINITE
    for i in range(nv):
        if not math.isfinite(v[i]):
            energy[Energy.BAD_INDEX] = nq + i
            return STATUS_NONFINITE
        if abs(v[i]) > vmax:
            energy[Energy.BAD_INDEX] = nq + i
            return STATUS_RUNAWAY
    # a quaternion that lost its norm (an all-zero one, say) is no orientation
    for j in range(1, ints[Header.N_JOINTS]):
        if ints[ints[Header.I_JOINT_TYPE] + j] == J_FREEFLYER:
            iq = ints[ints[Header.I_IDX_Q] + j]
            norm2 = q[iq + 3] ** 2 + q[iq + 4] ** 2 + q[iq + 5] ** 2 + q[iq + 6] ** 2
            if not (abs(norm2 - 1.0) < QUATERNION_NORM2_TOLERANCE):
                energy[Energy.BAD_INDEX] = iq + 3
                return STATUS_NONFINITE
    return STATUS_OK


@nb.njit(cache=True, error_model="numpy")
def stage_forces(
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    tau: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    advanced: bool,
) -> int:
    """Guards, kinematics, and the absorber and servo generalized forces at the state (tau).

    ``advanced``: the state has just been advanced by a step, whose absorber dissipation is
    booked now (the damping forces of the step's start times the velocities at its end).
    Returns a status code: 0 ok, 1 non-finite state, 2 runaway velocity.
    """
    status = _guards(q, v, ints, reals, work)
    if status != STATUS_OK:
        return status
    npt = ints[Header.N_POINTS]
    na = ints[Header.N_ABSORBERS]
    ns = ints[Header.N_SERVOS]
    par = ints[Header.R_PARAMS]
    dt = reals[par + Param.DT]
    energy = work[ints[Header.W_ENERGY] : ints[Header.W_ENERGY] + ENERGY_WIDTH]
    kinematics(q, v, ints, reals, work)
    pf = work[ints[Header.W_POINT_FORCE] : ints[Header.W_POINT_FORCE] + 3 * npt]
    pf_dissipative = work[
        ints[Header.W_POINT_DISSIPATIVE_FORCE] : ints[Header.W_POINT_DISSIPATIVE_FORCE] + 3 * npt
    ]
    ppos = work[ints[Header.W_POINT_POS] : ints[Header.W_POINT_POS] + 3 * npt]
    pvel = work[ints[Header.W_POINT_VEL] : ints[Header.W_POINT_VEL] + 3 * npt]
    if advanced:
        d = 0.0
        for i in range(3 * npt):
            d -= pf_dissipative[i] * pvel[i]
        energy[Energy.DISSIPATED] += dt * d
    for i in range(3 * npt):
        pf[i] = 0.0
        pf_dissipative[i] = 0.0
    # ---- absorbers
    upper_points = ints[
        ints[Header.I_ABSORBER_UPPER_POINT] : ints[Header.I_ABSORBER_UPPER_POINT] + na
    ]
    lower_points = ints[
        ints[Header.I_ABSORBER_LOWER_POINT] : ints[Header.I_ABSORBER_LOWER_POINT] + na
    ]
    rest_length = reals[
        ints[Header.R_ABSORBER_REST_LENGTH] : ints[Header.R_ABSORBER_REST_LENGTH] + na
    ]
    max_stroke = reals[ints[Header.R_ABSORBER_MAX_STROKE] : ints[Header.R_ABSORBER_MAX_STROKE] + na]
    aout = work[ints[Header.W_ABSORBER_OUT] : ints[Header.W_ABSORBER_OUT] + ABSORBER_OUT_WIDTH * na]
    stiffness = reals[par + Param.ABSORBER_STIFFNESS]
    damping = reals[par + Param.ABSORBER_DAMPING]
    preload = reals[par + Param.ABSORBER_PRELOAD]
    stop_k = reals[par + Param.STOP_STIFFNESS]
    stop_d = reals[par + Param.STOP_DAMPING]
    e_abs = 0.0
    for k in range(na):
        u = upper_points[k]
        lo = lower_points[k]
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
        stroke = rest_length[k] - length
        force, fd = absorber_force_parts_scalar(
            stroke, rate, max_stroke[k], stiffness, damping, preload, stop_k, stop_d
        )
        e_abs += absorber_energy_scalar(stroke, max_stroke[k], stiffness, preload, stop_k)
        aout[ABSORBER_OUT_WIDTH * k + AbsorberOut.STROKE] = stroke
        aout[ABSORBER_OUT_WIDTH * k + AbsorberOut.STROKE_RATE] = rate
        aout[ABSORBER_OUT_WIDTH * k + AbsorberOut.FORCE] = force
        pf[3 * lo] += force * ux
        pf[3 * lo + 1] += force * uy
        pf[3 * lo + 2] += force * uz
        pf[3 * u] -= force * ux
        pf[3 * u + 1] -= force * uy
        pf[3 * u + 2] -= force * uz
        pf_dissipative[3 * lo] += fd * ux
        pf_dissipative[3 * lo + 1] += fd * uy
        pf_dissipative[3 * lo + 2] += fd * uz
        pf_dissipative[3 * u] -= fd * ux
        pf_dissipative[3 * u + 1] -= fd * uy
        pf_dissipative[3 * u + 2] -= fd * uz
    energy[Energy.ABSORBER_ELASTIC] = e_abs
    for i in range(tau.size):
        tau[i] = 0.0
    _generalized_forces(ints, reals, work, tau)
    # ---- servos (the damping's implicit part is in the armature)
    sq = ints[ints[Header.I_SERVO_IDX_Q] : ints[Header.I_SERVO_IDX_Q] + ns]
    sv = ints[ints[Header.I_SERVO_IDX_V] : ints[Header.I_SERVO_IDX_V] + ns]
    starget = reals[ints[Header.R_SERVO_TARGET] : ints[Header.R_SERVO_TARGET] + ns]
    skp = reals[ints[Header.R_SERVO_KP] : ints[Header.R_SERVO_KP] + ns]
    skd = reals[ints[Header.R_SERVO_KD] : ints[Header.R_SERVO_KD] + ns]
    stmax = reals[ints[Header.R_SERVO_TORQUE_LIMIT] : ints[Header.R_SERVO_TORQUE_LIMIT] + ns]
    sff = reals[ints[Header.R_SERVO_FEEDFORWARD] : ints[Header.R_SERVO_FEEDFORWARD] + ns]
    stau = work[ints[Header.W_SERVO_TORQUE] : ints[Header.W_SERVO_TORQUE] + ns]
    for k in range(ns):
        t = servo_torque_scalar(skp[k], skd[k], starget[k], q[sq[k]], v[sv[k]], sff[k], stmax[k])
        stau[k] = t
        tau[sv[k]] += t
    return STATUS_OK


@nb.njit(cache=True, error_model="numpy")
def foot_accelerations(
    ints: NDArray[np.int64], reals: NDArray[np.float64], work: NDArray[np.float64]
) -> None:
    """Each footpad centre's classical acceleration from the bodies' spatial accelerations.

    ``Header.W_SPATIAL_ACC`` holds the spatial accelerations at the world origin with the gravity
    offset of the articulated-body algorithm (A = true acceleration - gravity); the footpad's is
    a = A_lin + g + alpha x p + omega x v_p (world), into ``Header.W_FOOT_ACC``.
    """
    nc = ints[Header.N_CONTACTS]
    npt = ints[Header.N_POINTS]
    cpt = ints[ints[Header.I_CONTACT_POINT] : ints[Header.I_CONTACT_POINT] + nc]
    ptj = ints[ints[Header.I_POINT_JOINT] : ints[Header.I_POINT_JOINT] + npt]
    ppos = work[ints[Header.W_POINT_POS] : ints[Header.W_POINT_POS] + 3 * npt]
    pvel = work[ints[Header.W_POINT_VEL] : ints[Header.W_POINT_VEL] + 3 * npt]
    om = work[ints[Header.W_JOINT_OMEGA] : ints[Header.W_JOINT_OMEGA] + 3 * ints[Header.N_JOINTS]]
    spatial = work[
        ints[Header.W_SPATIAL_ACC] : ints[Header.W_SPATIAL_ACC] + 6 * ints[Header.N_JOINTS]
    ]
    grav = reals[ints[Header.R_GRAVITY] : ints[Header.R_GRAVITY] + 3]
    out = work[ints[Header.W_FOOT_ACC] : ints[Header.W_FOOT_ACC] + 3 * nc]
    for c in range(nc):
        i = cpt[c]
        j = ptj[i]
        o6 = 6 * j
        px, py, pz = ppos[3 * i], ppos[3 * i + 1], ppos[3 * i + 2]
        alx, aly, alz = spatial[o6 + 3], spatial[o6 + 4], spatial[o6 + 5]
        ax, ay, az = _cross(alx, aly, alz, px, py, pz)
        bx, by, bz = _cross(
            om[3 * j], om[3 * j + 1], om[3 * j + 2], pvel[3 * i], pvel[3 * i + 1], pvel[3 * i + 2]
        )
        out[3 * c] = spatial[o6] + grav[0] + ax + bx
        out[3 * c + 1] = spatial[o6 + 1] + grav[1] + ay + by
        out[3 * c + 2] = spatial[o6 + 2] + grav[2] + az + bz


@nb.njit(cache=True, error_model="numpy")
def _footpad_geometry(
    ints: NDArray[np.int64], reals: NDArray[np.float64], work: NDArray[np.float64]
) -> float:
    """Terrain normal, depth and rate of every footpad at the state (into Header.W_CONTACT_OUT).

    Returns the largest depth [m] (negative: the smallest clearance).
    """
    nc = ints[Header.N_CONTACTS]
    npt = ints[Header.N_POINTS]
    cpt = ints[ints[Header.I_CONTACT_POINT] : ints[Header.I_CONTACT_POINT] + nc]
    rad = reals[ints[Header.R_FOOTPAD_RADIUS] : ints[Header.R_FOOTPAD_RADIUS] + nc]
    cout = work[ints[Header.W_CONTACT_OUT] : ints[Header.W_CONTACT_OUT] + CONTACT_OUT_WIDTH * nc]
    ppos = work[ints[Header.W_POINT_POS] : ints[Header.W_POINT_POS] + 3 * npt]
    pvel = work[ints[Header.W_POINT_VEL] : ints[Header.W_POINT_VEL] + 3 * npt]
    wdel = reals[
        ints[Header.R_CONTACT_INVERSE_MASS] : ints[Header.R_CONTACT_INVERSE_MASS] + 9 * nc * nc
    ]
    n3 = 3 * nc
    deepest = -1e300
    step = _lone_step(ints, reals)
    for c in range(nc):
        i = cpt[c]
        o = CONTACT_OUT_WIDTH * c
        x, y, z = ppos[3 * i], ppos[3 * i + 1], ppos[3 * i + 2]
        h, gx, gy = _terrain(x, y, ints, reals)
        inv = 1.0 / math.sqrt(1.0 + gx * gx + gy * gy)
        nx, ny, nz = -gx * inv, -gy * inv, inv
        depth = rad[c] - (z - h) * nz
        if step >= 0:
            depth, nx, ny, nz = _step_contact(depth, h, x, y, z, rad[c], reals, step)
        if depth > deepest:
            deepest = depth
        vx, vy, vz = pvel[3 * i], pvel[3 * i + 1], pvel[3 * i + 2]
        vn = vx * nx + vy * ny + vz * nz
        tx, ty, tz = vx - vn * nx, vy - vn * ny, vz - vn * nz
        cout[o + ContactOut.DEPTH] = depth
        cout[o + ContactOut.DEPTH_RATE] = -vn
        cout[o + ContactOut.NORMAL_X] = nx
        cout[o + ContactOut.NORMAL_Y] = ny
        cout[o + ContactOut.NORMAL_Z] = nz
        cout[o + ContactOut.SLIP_SPEED] = math.sqrt(tx * tx + ty * ty + tz * tz)
        cout[o + ContactOut.ACTIVE] = 1.0 if depth > 0.0 else 0.0
        # mean tangential inverse effective mass: (trace W_cc - n^T W_cc n) / 2
        row = 3 * c * n3 + 3 * c
        tr = wdel[row] + wdel[row + n3 + 1] + wdel[row + 2 * n3 + 2]
        wnn = 0.0
        nn = (nx, ny, nz)
        for a in range(3):
            for b in range(3):
                wnn += nn[a] * wdel[row + a * n3 + b] * nn[b]
        cout[o + ContactOut.TANGENTIAL_INVERSE_MASS] = 0.5 * (tr - wnn)
    return deepest


@nb.njit(cache=True, error_model="numpy")
def stage_contacts(
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
) -> bool:
    """The footpads' contact dynamics over the step (:mod:`uavland.contact_step`).

    Needs the kinematics of the state (:func:`stage_forces`) and the footpads' contact-free
    accelerations (:func:`foot_accelerations`). Writes each footpad's impulse, the contact
    outputs, energies and peaks, the friction state at the step's end
    (``Header.W_FRICTION_NEXT``), the footpads' mean contact forces (``Header.W_CONTACT_FORCE``)
    and the position correction's footpad forces (``Header.W_CORRECTION_FORCE``, see below);
    returns whether any footpad touched in the step (else both are
    zero and need no solve).
    """
    nc = ints[Header.N_CONTACTS]
    npt = ints[Header.N_POINTS]
    n3 = 3 * nc
    dt = reals[ints[Header.R_PARAMS] + Param.DT]
    cpar = reals[ints[Header.R_CONTACT_PARAMS] : ints[Header.R_CONTACT_PARAMS] + N_CONTACT_PARAMS]
    cpt = ints[ints[Header.I_CONTACT_POINT] : ints[Header.I_CONTACT_POINT] + nc]
    cout = work[ints[Header.W_CONTACT_OUT] : ints[Header.W_CONTACT_OUT] + CONTACT_OUT_WIDTH * nc]
    ppos = work[ints[Header.W_POINT_POS] : ints[Header.W_POINT_POS] + 3 * npt]
    pvel = work[ints[Header.W_POINT_VEL] : ints[Header.W_POINT_VEL] + 3 * npt]
    energy = work[ints[Header.W_ENERGY] : ints[Header.W_ENERGY] + ENERGY_WIDTH]
    facc = work[ints[Header.W_FOOT_ACC] : ints[Header.W_FOOT_ACC] + n3]
    cstate = work[
        ints[Header.W_FRICTION_STATE] : ints[Header.W_FRICTION_STATE] + FRICTION_STATE_WIDTH * nc
    ]
    cnext = work[
        ints[Header.W_FRICTION_NEXT] : ints[Header.W_FRICTION_NEXT] + FRICTION_STATE_WIDTH * nc
    ]
    peak = work[ints[Header.W_CONTACT_PEAKS] : ints[Header.W_CONTACT_PEAKS] + PEAK_WIDTH * nc]
    touch = work[ints[Header.W_CONTACT_TOUCH] : ints[Header.W_CONTACT_TOUCH] + TOUCH_WIDTH * nc]
    impulse = work[ints[Header.W_CONTACT_IMPULSE] : ints[Header.W_CONTACT_IMPULSE] + n3]
    law0 = work[ints[Header.W_NORMAL_LAW_START] : ints[Header.W_NORMAL_LAW_START] + nc]
    # the scratch block (Header.W_CONTACT_SCRATCH): the footpad integrator's own, then the footpads'
    # positions, velocities, normals (3 nc each), depths, flags and W traces (nc each)
    sc = ints[Header.W_CONTACT_SCRATCH]
    own = sc + FOOTPAD_SCRATCH * nc + 9
    scratch = work[sc:own]
    pos = work[own : own + n3]
    vel = work[own + n3 : own + 2 * n3]
    nrm = work[own + 2 * n3 : own + 3 * n3]
    depth0 = work[own + 3 * n3 : own + 3 * n3 + nc]
    active = work[own + 3 * n3 + nc : own + 3 * n3 + 2 * nc]
    g_normal = work[own + 3 * n3 + 2 * nc : own + 3 * n3 + 3 * nc]
    g_tangent = work[own + 3 * n3 + 3 * nc : own + 3 * n3 + 4 * nc]
    wdel = reals[
        ints[Header.R_CONTACT_INVERSE_MASS] : ints[Header.R_CONTACT_INVERSE_MASS] + 9 * nc * nc
    ]
    energy[Energy.MAX_DEPTH] = _footpad_geometry(ints, reals, work)
    any_active = False
    for c in range(nc):
        i = cpt[c]
        o = CONTACT_OUT_WIDTH * c
        for a in range(3):
            pos[3 * c + a] = ppos[3 * i + a]
            vel[3 * c + a] = pvel[3 * i + a]
        nrm[3 * c] = cout[o + ContactOut.NORMAL_X]
        nrm[3 * c + 1] = cout[o + ContactOut.NORMAL_Y]
        nrm[3 * c + 2] = cout[o + ContactOut.NORMAL_Z]
        depth0[c] = cout[o + ContactOut.DEPTH]
        g_tangent[c] = 2.0 * cout[o + ContactOut.TANGENTIAL_INVERSE_MASS]
        row = 3 * c * n3 + 3 * c
        g_normal[c] = wdel[row] + wdel[row + n3 + 1] + wdel[row + 2 * n3 + 2] - g_tangent[c]
        touching = (
            depth0[c] > 0.0 or cstate[FRICTION_STATE_WIDTH * c + FrictionState.MODE] != MODE_NONE
        )
        if not touching:
            accel_n = -(
                nrm[3 * c] * facc[3 * c]
                + nrm[3 * c + 1] * facc[3 * c + 1]
                + nrm[3 * c + 2] * facc[3 * c + 2]
            )
            touching = crossing_time(depth0[c], cout[o + ContactOut.DEPTH_RATE], accel_n, dt) >= 0.0
        active[c] = 1.0 if touching else 0.0
        any_active = any_active or touching
    cf1 = work[ints[Header.W_CONTACT_FORCE] : ints[Header.W_CONTACT_FORCE] + n3]
    cf2 = work[ints[Header.W_CORRECTION_FORCE] : ints[Header.W_CORRECTION_FORCE] + n3]
    elastic = 0.0
    if any_active:
        rates = cout[ContactOut.DEPTH_RATE :: CONTACT_OUT_WIDTH]
        for c in range(nc):  # once: it sizes the sub-steps and starts them
            law0[c] = touching_law(depth0[c], rates[c], cpar[0], cpar[1], cpar[2], int(cpar[3]))[0]
        nsub = substep_count(dt, nc, active, depth0, rates, g_normal, g_tangent, cstate, law0, cpar)
        t_start = work[ints[Header.W_CLOCK] + Clock.STEPS] * dt
        dissipated, elastic = footpads_step(
            dt,
            nsub,
            t_start,
            pos,
            vel,
            facc,
            nrm,
            depth0,
            wdel,
            cstate,
            cnext,
            cpar,
            impulse,
            law0,
            peak,
            touch,
            scratch,
        )
        energy[Energy.STEP_CONTACT_DISSIPATION] = dissipated
        energy[Energy.SUBSTEPS] = nsub
        for k in range(n3):
            cf1[k] = impulse[k] / dt

    else:
        energy[Energy.SUBSTEPS] = 0
        energy[Energy.STEP_CONTACT_DISSIPATION] = 0.0
        for k in range(FRICTION_STATE_WIDTH * nc):
            cnext[k] = cstate[k]
        for k in range(n3):
            impulse[k] = 0.0
            cf1[k] = 0.0
            cf2[k] = 0.0
        for c in range(nc):
            law0[c] = 0.0
    energy[Energy.CONTACT_ELASTIC] = elastic
    for c in range(nc):
        o = CONTACT_OUT_WIDTH * c
        nx, ny, nz = nrm[3 * c], nrm[3 * c + 1], nrm[3 * c + 2]
        ix, iy, iz = impulse[3 * c], impulse[3 * c + 1], impulse[3 * c + 2]
        jn = ix * nx + iy * ny + iz * nz
        cout[o + ContactOut.NORMAL_FORCE] = law0[c]
        cout[o + ContactOut.APPLIED_NORMAL_FORCE] = jn / dt
        cout[o + ContactOut.FRICTION_X] = (ix - jn * nx) / dt
        cout[o + ContactOut.FRICTION_Y] = (iy - jn * ny) / dt
        cout[o + ContactOut.FRICTION_Z] = (iz - jn * nz) / dt
        cout[o + ContactOut.FRICTION_MODE] = cnext[FRICTION_STATE_WIDTH * c + FrictionState.MODE]
    return any_active


@nb.njit(cache=True, error_model="numpy")
def position_correction(
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    dv: NDArray[np.float64],
) -> bool:
    """The footpads' position correction (into ``Header.W_CORRECTION_FORCE``), after a solve.

    The semi-implicit update (q += dt v') moves each footpad as if the step's whole velocity
    change dv = v' - v had come at the step's start; the contact integration follows the
    contact impulse through the step. At the step's end they differ by e = -dt^2 / 2 a_p -
    sum_j W_ij (R_j - dt I_j / 2), with a_p = (J dv) / dt the footpad's acceleration in the
    step and R_j the first moment of footpad j's impulse I_j about the step's start: zero at
    rest, where both vanish. The state then moves by
    M^-1 J^T c with W_cc c = e (each footpad's own block, :func:`uavland.aba.resolve_contacts`
    or ``pin.aba``), which puts the footpads where their contact integration put them. The
    footpad's acceleration a_p is the one the articulated dynamics gives to dv (not the
    Delassus matrix's prediction), so that the correction vanishes exactly when the
    footpad does not accelerate.

    Returns whether the correction moves any footpad by more than ``CORRECTION_FLOOR_M`` (the
    solve is skipped when not: a footpad at rest).
    """
    nc = ints[Header.N_CONTACTS]
    n3 = 3 * nc
    dt = reals[ints[Header.R_PARAMS] + Param.DT]
    wdel = reals[
        ints[Header.R_CONTACT_INVERSE_MASS] : ints[Header.R_CONTACT_INVERSE_MASS] + 9 * nc * nc
    ]
    impulse = work[ints[Header.W_CONTACT_IMPULSE] : ints[Header.W_CONTACT_IMPULSE] + n3]
    cstate = work[
        ints[Header.W_FRICTION_STATE] : ints[Header.W_FRICTION_STATE] + FRICTION_STATE_WIDTH * nc
    ]
    cnext = work[
        ints[Header.W_FRICTION_NEXT] : ints[Header.W_FRICTION_NEXT] + FRICTION_STATE_WIDTH * nc
    ]
    sc = ints[Header.W_CONTACT_SCRATCH]
    moment = work[sc + 4 * n3 : sc + 5 * n3]
    cf2 = work[ints[Header.W_CORRECTION_FORCE] : ints[Header.W_CORRECTION_FORCE] + n3]
    jdv = work[sc + 5 * n3 : sc + 6 * n3]  # J dv: each footpad's velocity change in the step
    point_increments(ints, reals, work, dv, jdv)
    half = 0.5 * dt
    largest = 0.0
    for c in range(nc):
        o = 3 * c
        if (
            cnext[FRICTION_STATE_WIDTH * c + FrictionState.MODE] == MODE_NONE
            and cstate[FRICTION_STATE_WIDTH * c + FrictionState.MODE] == MODE_NONE
        ):
            cf2[o] = cf2[o + 1] = cf2[o + 2] = 0.0  # in flight over the whole step
            continue
        e0 = -half * jdv[o]
        e1 = -half * jdv[o + 1]
        e2 = -half * jdv[o + 2]
        for r in range(n3):
            dev = moment[r] - half * impulse[r]
            e0 -= wdel[o * n3 + r] * dev
            e1 -= wdel[(o + 1) * n3 + r] * dev
            e2 -= wdel[(o + 2) * n3 + r] * dev
        cf2[o], cf2[o + 1], cf2[o + 2] = _solve_block3(wdel, o * n3 + o, n3, e0, e1, e2)
        largest = max(largest, abs(e0), abs(e1), abs(e2))
    return largest > CORRECTION_FLOOR_M


@nb.njit(cache=True, error_model="numpy")
def point_increments(
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    dv: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """J dv for each footpad centre (world, 3 nc): the point velocities of a joint velocity dv.

    A pass from the root with the world placements of the kinematics (the state's), no
    velocity products: the change of each footpad's velocity that dv makes.
    """
    nj = ints[Header.N_JOINTS]
    nc = ints[Header.N_CONTACTS]
    npt = ints[Header.N_POINTS]
    parent = ints[ints[Header.I_PARENT] : ints[Header.I_PARENT] + nj]
    jtype = ints[ints[Header.I_JOINT_TYPE] : ints[Header.I_JOINT_TYPE] + nj]
    idxv = ints[ints[Header.I_IDX_V] : ints[Header.I_IDX_V] + nj]
    axis = reals[ints[Header.R_JOINT_AXIS] : ints[Header.R_JOINT_AXIS] + 3 * nj]
    rot = work[ints[Header.W_JOINT_ROT] : ints[Header.W_JOINT_ROT] + 9 * nj]
    pos = work[ints[Header.W_JOINT_POS] : ints[Header.W_JOINT_POS] + 3 * nj]
    cpt = ints[ints[Header.I_CONTACT_POINT] : ints[Header.I_CONTACT_POINT] + nc]
    ptj = ints[ints[Header.I_POINT_JOINT] : ints[Header.I_POINT_JOINT] + npt]
    ppos = work[ints[Header.W_POINT_POS] : ints[Header.W_POINT_POS] + 3 * npt]
    # spatial velocity of each body at the world origin, (v_O, omega)
    vel = work[ints[Header.W_SCRATCH] + TMP_FIXED : ints[Header.W_SCRATCH] + TMP_FIXED + 6 * nj]
    for j in range(1, nj):
        o6 = 6 * j
        iv = idxv[j]
        r9 = 9 * j
        if jtype[j] == J_FREEFLYER:
            wx = rot[r9] * dv[iv + 3] + rot[r9 + 1] * dv[iv + 4] + rot[r9 + 2] * dv[iv + 5]
            wy = rot[r9 + 3] * dv[iv + 3] + rot[r9 + 4] * dv[iv + 4] + rot[r9 + 5] * dv[iv + 5]
            wz = rot[r9 + 6] * dv[iv + 3] + rot[r9 + 7] * dv[iv + 4] + rot[r9 + 8] * dv[iv + 5]
            lx = rot[r9] * dv[iv] + rot[r9 + 1] * dv[iv + 1] + rot[r9 + 2] * dv[iv + 2]
            ly = rot[r9 + 3] * dv[iv] + rot[r9 + 4] * dv[iv + 1] + rot[r9 + 5] * dv[iv + 2]
            lz = rot[r9 + 6] * dv[iv] + rot[r9 + 7] * dv[iv + 1] + rot[r9 + 8] * dv[iv + 2]
            # the linear velocity above is the base origin's: move it to the world origin
            cx, cy, cz = _cross(pos[3 * j], pos[3 * j + 1], pos[3 * j + 2], wx, wy, wz)
            vel[o6], vel[o6 + 1], vel[o6 + 2] = lx + cx, ly + cy, lz + cz
            vel[o6 + 3], vel[o6 + 4], vel[o6 + 5] = wx, wy, wz
            continue
        o6p = 6 * parent[j]
        for k in range(6):
            vel[o6 + k] = vel[o6p + k]
        ax, ay, az = axis[3 * j], axis[3 * j + 1], axis[3 * j + 2]
        ux = rot[r9] * ax + rot[r9 + 1] * ay + rot[r9 + 2] * az
        uy = rot[r9 + 3] * ax + rot[r9 + 4] * ay + rot[r9 + 5] * az
        uz = rot[r9 + 6] * ax + rot[r9 + 7] * ay + rot[r9 + 8] * az
        qd = dv[iv]
        if jtype[j] == J_REVOLUTE:
            sx, sy, sz = _cross(pos[3 * j], pos[3 * j + 1], pos[3 * j + 2], ux, uy, uz)
            vel[o6] += sx * qd
            vel[o6 + 1] += sy * qd
            vel[o6 + 2] += sz * qd
            vel[o6 + 3] += ux * qd
            vel[o6 + 4] += uy * qd
            vel[o6 + 5] += uz * qd
        else:
            vel[o6] += ux * qd
            vel[o6 + 1] += uy * qd
            vel[o6 + 2] += uz * qd
    for c in range(nc):
        i = cpt[c]
        o6 = 6 * ptj[i]
        cx, cy, cz = _cross(
            vel[o6 + 3], vel[o6 + 4], vel[o6 + 5], ppos[3 * i], ppos[3 * i + 1], ppos[3 * i + 2]
        )
        out[3 * c] = vel[o6] + cx
        out[3 * c + 1] = vel[o6 + 1] + cy
        out[3 * c + 2] = vel[o6 + 2] + cz


@nb.njit(cache=True, error_model="numpy")
def stage_advance(
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    a: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
) -> None:
    """Semi-implicit Euler on the Lie group: v += dt a, then q = q (+) dt v.

    The clock and the friction state move on to the step's end.
    """
    nv = ints[Header.NV]
    nj = ints[Header.N_JOINTS]
    ns = ints[Header.N_SERVOS]
    nc = ints[Header.N_CONTACTS]
    dt = reals[ints[Header.R_PARAMS] + Param.DT]
    energy = work[ints[Header.W_ENERGY] : ints[Header.W_ENERGY] + ENERGY_WIDTH]
    stau = work[ints[Header.W_SERVO_TORQUE] : ints[Header.W_SERVO_TORQUE] + ns]
    sv = ints[ints[Header.I_SERVO_IDX_V] : ints[Header.I_SERVO_IDX_V] + ns]
    skd = reals[ints[Header.R_SERVO_KD] : ints[Header.R_SERVO_KD] + ns]
    jtype = ints[ints[Header.I_JOINT_TYPE] : ints[Header.I_JOINT_TYPE] + nj]
    idxq = ints[ints[Header.I_IDX_Q] : ints[Header.I_IDX_Q] + nj]
    idxv = ints[ints[Header.I_IDX_V] : ints[Header.I_IDX_V] + nj]
    for i in range(nv):
        v[i] += dt * a[i]
    # servo work with the implicit damping part (-Kd theta dt a) included: tau_n . v_{n+1} dt
    theta = reals[ints[Header.R_PARAMS] + Param.SERVO_THETA]
    w = 0.0
    for k in range(ns):
        w += (stau[k] - skd[k] * theta * dt * a[sv[k]]) * v[sv[k]]
    energy[Energy.SERVO_WORK] += dt * w
    energy[Energy.DISSIPATED] += energy[
        Energy.STEP_CONTACT_DISSIPATION
    ]  # the contacts' dissipation over this step
    # the displacement: dt v plus the footpads' position correction dq
    dq = work[ints[Header.W_POSITION_CORRECTION] : ints[Header.W_POSITION_CORRECTION] + nv]
    for j in range(1, nj):
        if jtype[j] == J_FREEFLYER:
            iv = idxv[j]
            step6 = work[ints[Header.W_SCRATCH] + 45 : ints[Header.W_SCRATCH] + 51]
            for k in range(6):
                step6[k] = v[iv + k] + dq[iv + k] / dt
            integrate_freeflyer(q[idxq[j] : idxq[j] + 7], step6, dt)
        else:
            q[idxq[j]] += dt * v[idxv[j]] + dq[idxv[j]]
    for k in range(nv):
        dq[k] = 0.0
    cstate = work[
        ints[Header.W_FRICTION_STATE] : ints[Header.W_FRICTION_STATE] + FRICTION_STATE_WIDTH * nc
    ]
    cnext = work[
        ints[Header.W_FRICTION_NEXT] : ints[Header.W_FRICTION_NEXT] + FRICTION_STATE_WIDTH * nc
    ]
    for k in range(FRICTION_STATE_WIDTH * nc):
        cstate[k] = cnext[k]
    work[ints[Header.W_CLOCK] + Clock.STEPS] += 1.0


@nb.njit(cache=True, error_model="numpy")
def contact_generalized_forces(
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    tau: NDArray[np.float64],
    slot: int,
) -> None:
    """Set tau = J^T f for a footpad force set of :func:`stage_contacts`.

    ``slot`` is ``Header.W_CONTACT_FORCE`` or ``Header.W_CORRECTION_FORCE`` (as an int).

    The reference path's, which hands them to ``pin.aba``; the compiled path never forms them
    (:func:`uavland.aba.resolve_contacts`).
    """
    nc = ints[Header.N_CONTACTS]
    npt = ints[Header.N_POINTS]
    cpt = ints[ints[Header.I_CONTACT_POINT] : ints[Header.I_CONTACT_POINT] + nc]
    pf = work[ints[Header.W_POINT_FORCE] : ints[Header.W_POINT_FORCE] + 3 * npt]
    f = work[ints[slot] : ints[slot] + 3 * nc]
    for k in range(3 * npt):
        pf[k] = 0.0
    for c in range(nc):
        i = cpt[c]
        pf[3 * i], pf[3 * i + 1], pf[3 * i + 2] = f[3 * c], f[3 * c + 1], f[3 * c + 2]
    for k in range(tau.size):
        tau[k] = 0.0
    _generalized_forces(ints, reals, work, tau)


@nb.njit(cache=True, error_model="numpy")
def law_forces(
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    tau: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
) -> int:
    """Generalized forces of the force laws at a state, without memory (the reference's).

    Absorbers and servos as :func:`stage_forces`; each footpad in contact adds its normal law
    and *sliding* friction, -mu(s) F_n along its slip (s the slip speed): the continuous
    dynamics of a sliding or bouncing footpad, for :func:`uavland.integrators.rk4_reference`.
    """
    status = stage_forces(q, v, tau, ints, reals, work, False)
    if status != STATUS_OK:
        return status
    nc = ints[Header.N_CONTACTS]
    npt = ints[Header.N_POINTS]
    cpar = reals[ints[Header.R_CONTACT_PARAMS] : ints[Header.R_CONTACT_PARAMS] + N_CONTACT_PARAMS]
    cpt = ints[ints[Header.I_CONTACT_POINT] : ints[Header.I_CONTACT_POINT] + nc]
    cout = work[ints[Header.W_CONTACT_OUT] : ints[Header.W_CONTACT_OUT] + CONTACT_OUT_WIDTH * nc]
    pf = work[ints[Header.W_POINT_FORCE] : ints[Header.W_POINT_FORCE] + 3 * npt]
    pvel = work[ints[Header.W_POINT_VEL] : ints[Header.W_POINT_VEL] + 3 * npt]
    _footpad_geometry(ints, reals, work)
    for k in range(3 * npt):
        pf[k] = 0.0
    for c in range(nc):
        o = CONTACT_OUT_WIDTH * c
        depth = cout[o + ContactOut.DEPTH]
        if depth <= 0.0:
            continue
        i = cpt[c]
        nx, ny, nz = (
            cout[o + ContactOut.NORMAL_X],
            cout[o + ContactOut.NORMAL_Y],
            cout[o + ContactOut.NORMAL_Z],
        )
        fn = normal_force_scalar(
            depth, cout[o + ContactOut.DEPTH_RATE], cpar[0], cpar[1], cpar[2], int(cpar[3])
        )
        vx, vy, vz = pvel[3 * i], pvel[3 * i + 1], pvel[3 * i + 2]
        vn = vx * nx + vy * ny + vz * nz
        tx, ty, tz = vx - vn * nx, vy - vn * ny, vz - vn * nz
        speed = math.sqrt(tx * tx + ty * ty + tz * tz)
        ft = 0.0
        if speed > 0.0:
            ft = stribeck_scalar(speed, cpar[4], cpar[5], cpar[6]) * fn / speed
        pf[3 * i] = fn * nx - ft * tx
        pf[3 * i + 1] = fn * ny - ft * ty
        pf[3 * i + 2] = fn * nz - ft * tz
    extra = np.zeros(tau.size)
    _generalized_forces(ints, reals, work, extra)
    for k in range(tau.size):
        tau[k] += extra[k]
    return STATUS_OK
