"""A compiled articulated-body algorithm, and the compiled step loop built on it.

:func:`aba_world` computes the same forward dynamics as ``pin.aba(model, data, q, v, tau)``
(armature included, as Pinocchio 3+ does) for the trees the step kernel handles: a free-flyer
root and revolute or prismatic joints. It is Featherstone's articulated-body algorithm written
in the world frame, the formulation Pinocchio itself uses: every spatial quantity is expressed
at the world origin, so the passes need no frame transforms at all, and the world placements
and velocities the step kernel has just computed (``kinematics``) are reused instead of being
computed a second time.

- Pass 1 (forward): spatial velocity V_j, world spatial inertia M_j, the motion subspace S_j,
  the velocity-product acceleration c_j = V_j x (V_j - V_parent) and the bias force
  p_j = V_j x* (M_j V_j).
- Pass 2 (backward): U = I^A S, D = S^T U + armature, u = tau - S^T p^A; the parent receives
  I^A - U D^-1 U^T and p^A + I^A c + U D^-1 (u - U^T c).
- Pass 3 (forward): A_j = A_parent + c_j, qdd = D^-1 (u - U^T A_j), A_j += S qdd, starting
  from A_0 = -gravity.

For the free flyer, qdd is Pinocchio's acceleration of the local twist (the derivative of v),
which is what the integrator needs. The tests check :func:`aba_world` against ``pin.aba`` on
the UAV, the conventional gear, quadrupeds from example-robot-data and random states.

:func:`advance` runs a block of steps (ABA, then the step kernel) in one call, so that the
Python/numba boundary is crossed once per block instead of twice per step.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import NDArray

from uavland import kernel
from uavland.layout import ENERGY_WIDTH, Energy, Header, Param
from uavland.stability import is_overturned


@nb.njit(cache=True, error_model="numpy")
def _motion_terms(
    ints: NDArray[np.int64], reals: NDArray[np.float64], work: NDArray[np.float64]
) -> None:
    """Spatial velocities V_j, motion subspaces S_j and velocity products c_j (world, origin).

    From the kinematics in ``work``: V_j = (v_O, omega) with v_O the velocity of the body's
    point at the world origin; c_j = V_j x (V_j - V_parent) (zero for the free-flyer root).
    """
    nj = ints[Header.N_JOINTS]
    nv = ints[Header.NV]
    parent = ints[ints[Header.I_PARENT] : ints[Header.I_PARENT] + nj]
    jtype = ints[ints[Header.I_JOINT_TYPE] : ints[Header.I_JOINT_TYPE] + nj]
    idxv = ints[ints[Header.I_IDX_V] : ints[Header.I_IDX_V] + nj]
    axis = reals[ints[Header.R_JOINT_AXIS] : ints[Header.R_JOINT_AXIS] + 3 * nj]
    rot = work[ints[Header.W_JOINT_ROT] : ints[Header.W_JOINT_ROT] + 9 * nj]
    pos = work[ints[Header.W_JOINT_POS] : ints[Header.W_JOINT_POS] + 3 * nj]
    om = work[ints[Header.W_JOINT_OMEGA] : ints[Header.W_JOINT_OMEGA] + 3 * nj]
    vel = work[ints[Header.W_JOINT_VEL] : ints[Header.W_JOINT_VEL] + 3 * nj]
    V = work[ints[Header.W_SPATIAL_VEL] : ints[Header.W_SPATIAL_VEL] + 6 * nj]
    C = work[ints[Header.W_SPATIAL_BIAS_ACC] : ints[Header.W_SPATIAL_BIAS_ACC] + 6 * nj]
    S = work[ints[Header.W_ABA_S] : ints[Header.W_ABA_S] + 6 * nv]
    for j in range(1, nj):
        r3 = 3 * j
        r9 = 9 * j
        o6 = 6 * j
        wx, wy, wz = om[r3], om[r3 + 1], om[r3 + 2]
        px, py, pz = pos[r3], pos[r3 + 1], pos[r3 + 2]
        cx, cy, cz = kernel._cross(px, py, pz, wx, wy, wz)
        vox, voy, voz = vel[r3] + cx, vel[r3 + 1] + cy, vel[r3 + 2] + cz  # velocity at origin
        V[o6], V[o6 + 1], V[o6 + 2], V[o6 + 3], V[o6 + 4], V[o6 + 5] = vox, voy, voz, wx, wy, wz
        iv = idxv[j]
        if jtype[j] == kernel.J_FREEFLYER:
            for k in range(3):
                rx, ry, rz = rot[r9 + k], rot[r9 + 3 + k], rot[r9 + 6 + k]  # column k of R
                s0 = 6 * (iv + k)
                S[s0], S[s0 + 1], S[s0 + 2] = rx, ry, rz
                S[s0 + 3], S[s0 + 4], S[s0 + 5] = 0.0, 0.0, 0.0
                s1 = 6 * (iv + 3 + k)
                ax_, ay_, az_ = kernel._cross(px, py, pz, rx, ry, rz)
                S[s1], S[s1 + 1], S[s1 + 2] = ax_, ay_, az_
                S[s1 + 3], S[s1 + 4], S[s1 + 5] = rx, ry, rz
            for k in range(6):
                C[o6 + k] = 0.0  # V x (V - V_universe) = V x V = 0
            continue
        ax, ay, az = axis[r3], axis[r3 + 1], axis[r3 + 2]
        ux = rot[r9] * ax + rot[r9 + 1] * ay + rot[r9 + 2] * az
        uy = rot[r9 + 3] * ax + rot[r9 + 4] * ay + rot[r9 + 5] * az
        uz = rot[r9 + 6] * ax + rot[r9 + 7] * ay + rot[r9 + 8] * az
        s0 = 6 * iv
        if jtype[j] == kernel.J_REVOLUTE:
            sx, sy, sz = kernel._cross(px, py, pz, ux, uy, uz)
            S[s0], S[s0 + 1], S[s0 + 2] = sx, sy, sz
            S[s0 + 3], S[s0 + 4], S[s0 + 5] = ux, uy, uz
        else:
            S[s0], S[s0 + 1], S[s0 + 2] = ux, uy, uz
            S[s0 + 3], S[s0 + 4], S[s0 + 5] = 0.0, 0.0, 0.0
        # c = V x (V - V_parent) (motion cross product)
        o6p = 6 * parent[j]
        dlx, dly, dlz = vox - V[o6p], voy - V[o6p + 1], voz - V[o6p + 2]
        dax, day, daz = wx - V[o6p + 3], wy - V[o6p + 4], wz - V[o6p + 5]
        t1x, t1y, t1z = kernel._cross(wx, wy, wz, dlx, dly, dlz)
        t2x, t2y, t2z = kernel._cross(vox, voy, voz, dax, day, daz)
        t3x, t3y, t3z = kernel._cross(wx, wy, wz, dax, day, daz)
        C[o6], C[o6 + 1], C[o6 + 2] = t1x + t2x, t1y + t2y, t1z + t2z
        C[o6 + 3], C[o6 + 4], C[o6 + 5] = t3x, t3y, t3z


@nb.njit(cache=True, error_model="numpy")
def aba_world(
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    tau: NDArray[np.float64],
    a: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
) -> None:
    """Set a to ABA(q, v, tau), from the world kinematics already in ``work`` (at q, v)."""
    nj = ints[Header.N_JOINTS]
    nv = ints[Header.NV]
    parent = ints[ints[Header.I_PARENT] : ints[Header.I_PARENT] + nj]
    jtype = ints[ints[Header.I_JOINT_TYPE] : ints[Header.I_JOINT_TYPE] + nj]
    idxv = ints[ints[Header.I_IDX_V] : ints[Header.I_IDX_V] + nj]
    inertia = reals[ints[Header.R_INERTIA] : ints[Header.R_INERTIA] + 13 * nj]
    arm = reals[ints[Header.R_ARMATURE] : ints[Header.R_ARMATURE] + nv]
    grav = reals[ints[Header.R_GRAVITY] : ints[Header.R_GRAVITY] + 3]
    rot = work[ints[Header.W_JOINT_ROT] : ints[Header.W_JOINT_ROT] + 9 * nj]
    pos = work[ints[Header.W_JOINT_POS] : ints[Header.W_JOINT_POS] + 3 * nj]
    om = work[ints[Header.W_JOINT_OMEGA] : ints[Header.W_JOINT_OMEGA] + 3 * nj]
    IA = work[ints[Header.W_ABA_IA] : ints[Header.W_ABA_IA] + 36 * nj]
    pA = work[ints[Header.W_ABA_PA] : ints[Header.W_ABA_PA] + 6 * nj]
    V = work[ints[Header.W_SPATIAL_VEL] : ints[Header.W_SPATIAL_VEL] + 6 * nj]
    C = work[ints[Header.W_SPATIAL_BIAS_ACC] : ints[Header.W_SPATIAL_BIAS_ACC] + 6 * nj]
    A = work[ints[Header.W_SPATIAL_ACC] : ints[Header.W_SPATIAL_ACC] + 6 * nj]
    S = work[ints[Header.W_ABA_S] : ints[Header.W_ABA_S] + 6 * nv]
    U = work[ints[Header.W_ABA_U] : ints[Header.W_ABA_U] + 6 * nv]
    dinv = work[ints[Header.W_ABA_DINV] : ints[Header.W_ABA_DINV] + nv]
    uu = work[ints[Header.W_ABA_UU] : ints[Header.W_ABA_UU] + nv]
    droot = work[ints[Header.W_ABA_DROOT] : ints[Header.W_ABA_DROOT] + 36].reshape(6, 6)
    tmp = ints[Header.W_SCRATCH]
    h = work[tmp + 18 : tmp + 24]
    iw = work[tmp + 24 : tmp + 33]
    rhs = work[tmp + 33 : tmp + 39]
    # ---- pass 1: velocities, subspaces and velocity products; inertias and bias forces
    _motion_terms(ints, reals, work)
    for j in range(1, nj):
        r3 = 3 * j
        r9 = 9 * j
        o6 = 6 * j
        o36 = 36 * j
        wx, wy, wz = om[r3], om[r3 + 1], om[r3 + 2]
        px, py, pz = pos[r3], pos[r3 + 1], pos[r3 + 2]
        vox, voy, voz = V[o6], V[o6 + 1], V[o6 + 2]
        # world spatial inertia at the origin: [[m 1, -m [c]x], [m [c]x, Iw - m [c]x [c]x]]
        b = 13 * j
        m = inertia[b]
        lx, ly, lz = inertia[b + 1], inertia[b + 2], inertia[b + 3]
        gx = px + rot[r9] * lx + rot[r9 + 1] * ly + rot[r9 + 2] * lz
        gy = py + rot[r9 + 3] * lx + rot[r9 + 4] * ly + rot[r9 + 5] * lz
        gz = pz + rot[r9 + 6] * lx + rot[r9 + 7] * ly + rot[r9 + 8] * lz
        for r in range(3):  # iw = R I R^T
            for c in range(r, 3):
                s = 0.0
                for k in range(3):
                    t = 0.0
                    for k2 in range(3):
                        t += inertia[b + 4 + 3 * k + k2] * rot[r9 + 3 * c + k2]
                    s += rot[r9 + 3 * r + k] * t
                iw[3 * r + c] = s
                iw[3 * c + r] = s
        mx, my, mz = m * gx, m * gy, m * gz
        M = IA[o36 : o36 + 36]
        for k in range(36):
            M[k] = 0.0
        M[0] = m
        M[7] = m
        M[14] = m
        # upper right -m [c]x ; lower left m [c]x
        M[4], M[5], M[9], M[11], M[15], M[16] = mz, -my, -mz, mx, my, -mx
        M[19], M[20], M[24], M[26], M[30], M[31] = -mz, my, mz, -mx, -my, mx
        # lower right: Iw + m (|c|^2 1 - c c^T)
        c2 = gx * gx + gy * gy + gz * gz
        M[21] = iw[0] + m * c2 - mx * gx
        M[22] = iw[1] - mx * gy
        M[23] = iw[2] - mx * gz
        M[27] = iw[3] - my * gx
        M[28] = iw[4] + m * c2 - my * gy
        M[29] = iw[5] - my * gz
        M[33] = iw[6] - mz * gx
        M[34] = iw[7] - mz * gy
        M[35] = iw[8] + m * c2 - mz * gz
        for r in range(6):
            s = 0.0
            for c in range(6):
                s += M[6 * r + c] * V[o6 + c]
            h[r] = s
        # bias force V x* h = (w x f, w x n + vo x f)
        fx, fy, fz = kernel._cross(wx, wy, wz, h[0], h[1], h[2])
        nx, ny, nz = kernel._cross(wx, wy, wz, h[3], h[4], h[5])
        ex, ey, ez = kernel._cross(vox, voy, voz, h[0], h[1], h[2])
        pA[o6], pA[o6 + 1], pA[o6 + 2] = fx, fy, fz
        pA[o6 + 3], pA[o6 + 4], pA[o6 + 5] = nx + ex, ny + ey, nz + ez
    # ---- pass 2: articulated inertias and bias forces, leaves to root
    for j in range(nj - 1, 0, -1):
        o6 = 6 * j
        o36 = 36 * j
        iv = idxv[j]
        Ij = IA[o36 : o36 + 36]
        if jtype[j] == kernel.J_FREEFLYER:
            for k in range(6):
                s0 = 6 * (iv + k)
                for r in range(6):
                    s = 0.0
                    for c in range(6):
                        s += Ij[6 * r + c] * S[s0 + c]
                    U[s0 + r] = s
                s = tau[iv + k]
                for r in range(6):
                    s -= S[s0 + r] * pA[o6 + r]
                uu[iv + k] = s
            for k in range(6):
                for k2 in range(6):
                    s = 0.0
                    for r in range(6):
                        s += S[6 * (iv + k) + r] * U[6 * (iv + k2) + r]
                    droot[k, k2] = s
                droot[k, k] += arm[iv + k]
            continue  # the root of the tree: nothing to hand on
        s0 = 6 * iv
        d = arm[iv]
        w = tau[iv]
        uc = 0.0
        for r in range(6):
            s = 0.0
            for c in range(6):
                s += Ij[6 * r + c] * S[s0 + c]
            U[s0 + r] = s
            d += S[s0 + r] * s
            w -= S[s0 + r] * pA[o6 + r]
            uc += s * C[o6 + r]
        di = 1.0 / d
        dinv[iv] = di
        uu[iv] = w
        p = parent[j]
        if p == 0:
            continue
        o6p = 6 * p
        o36p = 36 * p
        g = (w - uc) * di
        for r in range(6):
            s = pA[o6 + r] + g * U[s0 + r]
            ur = U[s0 + r] * di
            for c in range(6):
                irc = Ij[6 * r + c]
                s += irc * C[o6 + c]
                IA[o36p + 6 * r + c] += irc - ur * U[s0 + c]
            pA[o6p + r] += s
    # ---- pass 3: accelerations, root to leaves
    for j in range(1, nj):
        o6 = 6 * j
        iv = idxv[j]
        if jtype[j] == kernel.J_FREEFLYER:
            # A_0 = -gravity (linear part), so that gravity enters through the bias alone
            g0, g1, g2 = -grav[0], -grav[1], -grav[2]
            for k in range(6):
                s0 = 6 * (iv + k)
                rhs[k] = uu[iv + k] - (U[s0] * g0 + U[s0 + 1] * g1 + U[s0 + 2] * g2)
            _cholesky6(droot)
            _cholesky6_solve(droot, rhs)
            A[o6], A[o6 + 1], A[o6 + 2] = g0, g1, g2
            A[o6 + 3], A[o6 + 4], A[o6 + 5] = 0.0, 0.0, 0.0
            for k in range(6):
                a[iv + k] = rhs[k]
                s0 = 6 * (iv + k)
                for r in range(6):
                    A[o6 + r] += S[s0 + r] * rhs[k]
            continue
        o6p = 6 * parent[j]
        s0 = 6 * iv
        w = uu[iv]
        for r in range(6):
            ar = A[o6p + r] + C[o6 + r]
            A[o6 + r] = ar
            w -= U[s0 + r] * ar
        qdd = w * dinv[iv]
        a[iv] = qdd
        for r in range(6):
            A[o6 + r] += S[s0 + r] * qdd


@nb.njit(cache=True, error_model="numpy")
def _cholesky6(m: NDArray[np.float64]) -> None:
    """In place: the lower Cholesky factor L of a symmetric positive-definite 6 x 6 (m = L L^T).

    The root's articulated inertia (plus armature) is such a matrix; the factor stays in the
    work array for the second solve of the step (:func:`resolve`).
    """
    for j in range(6):
        s = m[j, j]
        for k in range(j):
            s -= m[j, k] * m[j, k]
        d = np.sqrt(s)
        m[j, j] = d
        for i in range(j + 1, 6):
            s = m[i, j]
            for k in range(j):
                s -= m[i, k] * m[j, k]
            m[i, j] = s / d
        for i in range(j + 1, 6):
            m[j, i] = 0.0


@nb.njit(cache=True, error_model="numpy")
def _cholesky6_solve(lower: NDArray[np.float64], b: NDArray[np.float64]) -> None:
    """In place: b <- (L L^T)^-1 b with the factor of :func:`_cholesky6`."""
    for i in range(6):
        s = b[i]
        for k in range(i):
            s -= lower[i, k] * b[k]
        b[i] = s / lower[i, i]
    for i in range(5, -1, -1):
        s = b[i]
        for k in range(i + 1, 6):
            s -= lower[k, i] * b[k]
        b[i] = s / lower[i, i]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _factorization(
    ints: NDArray[np.int64], work: NDArray[np.float64]
) -> tuple[
    NDArray[np.int64],
    NDArray[np.int64],
    NDArray[np.int64],
    NDArray[np.int64],
    NDArray[np.int64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
]:
    """The tree, the footpads' points and the last :func:`aba_world` factorization, as views.

    (parent, joint type, velocity index, each footpad's point, each point's joint, the points'
    world positions, S, U, D^-1, the root's Cholesky factor (6 x 6)): what the solves that
    reuse the factorization read (:func:`resolve_contacts`, :func:`delassus`).
    """
    nj = ints[Header.N_JOINTS]
    nv = ints[Header.NV]
    nc = ints[Header.N_CONTACTS]
    npt = ints[Header.N_POINTS]
    return (
        ints[ints[Header.I_PARENT] : ints[Header.I_PARENT] + nj],
        ints[ints[Header.I_JOINT_TYPE] : ints[Header.I_JOINT_TYPE] + nj],
        ints[ints[Header.I_IDX_V] : ints[Header.I_IDX_V] + nj],
        ints[ints[Header.I_CONTACT_POINT] : ints[Header.I_CONTACT_POINT] + nc],
        ints[ints[Header.I_POINT_JOINT] : ints[Header.I_POINT_JOINT] + npt],
        work[ints[Header.W_POINT_POS] : ints[Header.W_POINT_POS] + 3 * npt],
        work[ints[Header.W_ABA_S] : ints[Header.W_ABA_S] + 6 * nv],
        work[ints[Header.W_ABA_U] : ints[Header.W_ABA_U] + 6 * nv],
        work[ints[Header.W_ABA_DINV] : ints[Header.W_ABA_DINV] + nv],
        work[ints[Header.W_ABA_DROOT] : ints[Header.W_ABA_DROOT] + 36].reshape(6, 6),
    )


@nb.njit(cache=True, error_model="numpy")
def resolve_contacts(
    ints: NDArray[np.int64],
    work: NDArray[np.float64],
    forces: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """Set out = M^-1 J^T f for forces f at the footpad centres (world, 3 nc).

    The forces enter the articulated-body recursion as external spatial forces on their
    bodies, so the generalized force is never formed; the recursion reuses the factorization
    (U, D^-1 and the root's Cholesky factor) of the last :func:`aba_world` call, which depends
    on the configuration only: two light passes over the tree, no velocity terms, no gravity.
    """
    nj, nv, nc = ints[Header.N_JOINTS], ints[Header.NV], ints[Header.N_CONTACTS]
    parent, jtype, idxv, cpt, ptj, ppos, S, U, dinv, droot = _factorization(ints, work)
    pA = work[ints[Header.W_SOLVE_PA] : ints[Header.W_SOLVE_PA] + 6 * nj]
    A = work[ints[Header.W_SOLVE_SPATIAL_ACC] : ints[Header.W_SOLVE_SPATIAL_ACC] + 6 * nj]
    uu = work[ints[Header.W_SOLVE_UU] : ints[Header.W_SOLVE_UU] + nv]
    rhs = work[ints[Header.W_SCRATCH] + 39 : ints[Header.W_SCRATCH] + 45]
    for k in range(6 * nj):
        pA[k] = 0.0
    # external spatial forces at the world origin (f, p x f), with ABA's sign: p = -f_ext
    for c in range(nc):
        i = cpt[c]
        o6 = 6 * ptj[i]
        fx, fy, fz = forces[3 * c], forces[3 * c + 1], forces[3 * c + 2]
        mx, my, mz = kernel._cross(ppos[3 * i], ppos[3 * i + 1], ppos[3 * i + 2], fx, fy, fz)
        pA[o6] -= fx
        pA[o6 + 1] -= fy
        pA[o6 + 2] -= fz
        pA[o6 + 3] -= mx
        pA[o6 + 4] -= my
        pA[o6 + 5] -= mz
    root = 1
    for j in range(nj - 1, 0, -1):
        o6 = 6 * j
        iv = idxv[j]
        if jtype[j] == kernel.J_FREEFLYER:
            root = j
            for k in range(6):
                s0 = 6 * (iv + k)
                t = 0.0
                for r in range(6):
                    t -= S[s0 + r] * pA[o6 + r]
                rhs[k] = t
            continue
        s0 = 6 * iv
        w = 0.0
        for r in range(6):
            w -= S[s0 + r] * pA[o6 + r]
        uu[iv] = w
        p = parent[j]
        if p == 0:
            continue
        o6p = 6 * p
        g = w * dinv[iv]
        for r in range(6):
            pA[o6p + r] += pA[o6 + r] + g * U[s0 + r]
    for j in range(1, nj):
        o6 = 6 * j
        iv = idxv[j]
        if j == root:
            _cholesky6_solve(droot, rhs)
            for r in range(6):
                A[o6 + r] = 0.0
            for k in range(6):
                out[iv + k] = rhs[k]
                s0 = 6 * (iv + k)
                for r in range(6):
                    A[o6 + r] += S[s0 + r] * rhs[k]
            continue
        o6p = 6 * parent[j]
        s0 = 6 * iv
        w = uu[iv]
        for r in range(6):
            w -= U[s0 + r] * A[o6p + r]
        qdd = w * dinv[iv]
        out[iv] = qdd
        for r in range(6):
            A[o6 + r] = A[o6p + r] + S[s0 + r] * qdd


def delassus_size(nc: int, nv: int, nq: int) -> int:
    """Size of the work block ``W_DELASSUS_SCRATCH`` for nc footpads, nv velocities, nq positions.

    The scratch of :func:`delassus`, then the configuration of its last call (nq), a flag (1
    once there is one) and the number of its calls since :func:`delassus_forget`.
    """
    return 3 * nc * nv + 18 * nc + 27 + nq + 2


@nb.njit(cache=True, inline="always", error_model="numpy")
def _delassus_record(ints: NDArray[np.int64]) -> int:
    """Where, in work, the Delassus matrix's record starts (:func:`delassus_size`'s layout).

    Its configuration (nq), then the flag and the count.
    """
    nc = ints[Header.N_CONTACTS]
    return ints[Header.W_DELASSUS_SCRATCH] + 3 * nc * ints[Header.NV] + 18 * nc + 27


@nb.njit(cache=True, error_model="numpy")
def delassus_due(
    q: NDArray[np.float64], ints: NDArray[np.int64], reals: NDArray[np.float64], work: NDArray
) -> bool:
    """Whether the step recomputes the Delassus matrix at q (kinematics done).

    There is no matrix yet (a run's first step computes one wherever the vehicle is); or a
    footpad is within ``Param.CONTACT_PROXIMITY`` of the terrain and a joint or the base
    turned by more than ``Param.DELASSUS_TOLERANCE`` since the matrix's configuration
    (:func:`uavland.kernel.moved`). The depth is the deepest footpad's of the step before
    (the step computes its own after this), a lag of one step.
    """
    prm = ints[Header.R_PARAMS]
    nq = ints[Header.NQ]
    ref = _delassus_record(ints)
    if work[ref + nq] == 0.0:
        return True
    if work[ints[Header.W_ENERGY] + Energy.MAX_DEPTH] <= -reals[prm + Param.CONTACT_PROXIMITY]:
        return False
    return kernel.moved(q, work[ref : ref + nq], reals[prm + Param.DELASSUS_TOLERANCE])


@nb.njit(cache=True, error_model="numpy")
def delassus_computed(q: NDArray[np.float64], ints: NDArray[np.int64], work: NDArray) -> None:
    """Record q as the configuration of the Delassus matrix (:func:`delassus_due`)."""
    nq = ints[Header.NQ]
    ref = _delassus_record(ints)
    for i in range(nq):
        work[ref + i] = q[i]
    work[ref + nq] = 1.0
    work[ref + nq + 1] += 1.0


@nb.njit(cache=True, error_model="numpy")
def delassus_forget(ints: NDArray[np.int64], work: NDArray) -> None:
    """No Delassus matrix yet: the next :func:`delassus_due` near contact is true."""
    flag = _delassus_record(ints) + ints[Header.NQ]
    work[flag] = 0.0
    work[flag + 1] = 0.0


@nb.njit(cache=True, error_model="numpy")
def delassus_count(ints: NDArray[np.int64], work: NDArray) -> int:
    """How many times the steps computed the Delassus matrix since :func:`delassus_forget`."""
    return int(work[_delassus_record(ints) + ints[Header.NQ] + 1])


@nb.njit(cache=True, error_model="numpy")
def delassus(
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
) -> None:
    """The footpads' Delassus matrix W = J M^-1 J^T from the last :func:`aba_world` call.

    Into ``R_CONTACT_INVERSE_MASS`` (3 nc x 3 nc, row-major), at the configuration of that
    call, with its inertia (armature and the servos' implicit damping included): the same
    matrix as ``J computeMinverse J^T``, from the articulated-body factorization (U, D^-1 and
    the root's Cholesky factor) instead of M^-1. A unit force at a footpad, carried from its
    body towards the root as the backward pass carries an external force (F <- F - U D^-1
    S^T F at each joint), gives the row c_j = S_j^T F at each joint j of its path, and H = L^-1
    S_0^T F at the free-flyer root (D_0 = L L^T). The forward pass then gives

        W_ik = sum over the joints j on both paths of c_ij^T D_j^-1 c_kj + H_i^T H_k,

    the inverse operational-space inertia read off the articulated-body factorization (the
    response of the forward pass to a unit force, as in Featherstone's Rigid Body Dynamics
    Algorithms, 2008, for the articulated-body algorithm with external forces). A footpad
    costs a few 6 x 3 updates per joint of its leg, no M^-1 and no Jacobian: 1.0 us for the
    paper's UAV against 12.8 us for ``J computeMinverse J^T`` from Python
    (``benchmarks/bench_step.py``). ``tests/unit/test_aba.py`` checks it against the latter.
    """
    nv, nc = ints[Header.NV], ints[Header.N_CONTACTS]
    parent, jtype, idxv, cpt, ptj, ppos, S, U, dinv, droot = _factorization(ints, work)
    base = ints[Header.W_DELASSUS_SCRATCH]
    crow = work[base : base + 3 * nc * nv]  # c_ij (3 per footpad and velocity coordinate)
    hroot = work[base + 3 * nc * nv : base + 3 * nc * nv + 18 * nc]  # H (6 x 3 per footpad)
    G = work[base + 3 * nc * nv + 18 * nc : base + 3 * nc * nv + 18 * nc + 18]  # F (6 x 3)
    out = reals[
        ints[Header.R_CONTACT_INVERSE_MASS] : ints[Header.R_CONTACT_INVERSE_MASS] + 9 * nc * nc
    ]
    n3 = 3 * nc
    for k in range(3 * nc * nv):
        crow[k] = 0.0
    for k in range(18 * nc):
        hroot[k] = 0.0
    for c in range(nc):
        i = cpt[c]
        px, py, pz = ppos[3 * i], ppos[3 * i + 1], ppos[3 * i + 2]
        # unit forces at p, as spatial forces at the world origin (f, p x f); G[3 r + e]
        for k in range(18):
            G[k] = 0.0
        G[0] = 1.0
        G[4] = 1.0
        G[8] = 1.0
        G[12], G[15] = pz, -py  # p x e_x = (0, pz, -py)
        G[10], G[16] = -pz, px  # p x e_y = (-pz, 0, px)
        G[11], G[14] = py, -px  # p x e_z = (py, -px, 0)
        j = ptj[i]
        while j > 0:
            iv = idxv[j]
            if jtype[j] == kernel.J_FREEFLYER:
                h = hroot[18 * c : 18 * c + 18]
                for k in range(6):
                    s0 = 6 * (iv + k)
                    for e in range(3):
                        t = 0.0
                        for r in range(6):
                            t += S[s0 + r] * G[3 * r + e]
                        h[3 * k + e] = t
                for e in range(3):  # forward substitution L H = S^T F
                    for k in range(6):
                        t = h[3 * k + e]
                        for m in range(k):
                            t -= droot[k, m] * h[3 * m + e]
                        h[3 * k + e] = t / droot[k, k]
                break
            s0 = 6 * iv
            o = 3 * (c * nv + iv)
            for e in range(3):
                t = 0.0
                for r in range(6):
                    t += S[s0 + r] * G[3 * r + e]
                crow[o + e] = t
                g = t * dinv[iv]
                for r in range(6):
                    G[3 * r + e] -= g * U[s0 + r]
            j = parent[j]
    w9 = work[base + 3 * nc * nv + 18 * nc + 18 : base + 3 * nc * nv + 18 * nc + 27]  # a block
    for c in range(nc):
        hc = hroot[18 * c : 18 * c + 18]
        jc = ptj[cpt[c]]
        for d in range(c, nc):
            hd = hroot[18 * d : 18 * d + 18]
            for a in range(3):
                for b in range(3):
                    t = 0.0
                    for k in range(6):
                        t += hc[3 * k + a] * hd[3 * k + b]
                    w9[3 * a + b] = t
            # the joints on both paths: c's path, where d's rows are zero off its own path
            j = jc
            while j > 0 and jtype[j] != kernel.J_FREEFLYER:
                iv = idxv[j]
                oc = 3 * (c * nv + iv)
                od = 3 * (d * nv + iv)
                di = dinv[iv]
                for a in range(3):
                    ca = crow[oc + a] * di
                    for b in range(3):
                        w9[3 * a + b] += ca * crow[od + b]
                j = parent[j]
            for a in range(3):
                for b in range(3):
                    out[(3 * c + a) * n3 + 3 * d + b] = w9[3 * a + b]
                    out[(3 * d + b) * n3 + 3 * c + a] = w9[3 * a + b]


@nb.njit(cache=True, error_model="numpy")
def spatial_accelerations(
    qdd: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
) -> None:
    """The bodies' spatial accelerations of a joint acceleration, as :func:`aba_world` leaves them.

    Into ``W_SA``: A_j = A_parent + c_j + S_j qdd_j from the root's A_0 = -gravity, with the
    motion subspaces and velocity products of the kinematics in ``work`` (the forward pass of
    the articulated-body algorithm given qdd). The reference path, whose accelerations come
    from ``pin.aba``, uses it to give the footpads the same contact-free accelerations as the
    compiled path.
    """
    _motion_terms(ints, reals, work)
    nj = ints[Header.N_JOINTS]
    nv = ints[Header.NV]
    parent = ints[ints[Header.I_PARENT] : ints[Header.I_PARENT] + nj]
    jtype = ints[ints[Header.I_JOINT_TYPE] : ints[Header.I_JOINT_TYPE] + nj]
    idxv = ints[ints[Header.I_IDX_V] : ints[Header.I_IDX_V] + nj]
    grav = reals[ints[Header.R_GRAVITY] : ints[Header.R_GRAVITY] + 3]
    C = work[ints[Header.W_SPATIAL_BIAS_ACC] : ints[Header.W_SPATIAL_BIAS_ACC] + 6 * nj]
    A = work[ints[Header.W_SPATIAL_ACC] : ints[Header.W_SPATIAL_ACC] + 6 * nj]
    S = work[ints[Header.W_ABA_S] : ints[Header.W_ABA_S] + 6 * nv]
    for j in range(1, nj):
        o6 = 6 * j
        iv = idxv[j]
        if jtype[j] == kernel.J_FREEFLYER:
            A[o6], A[o6 + 1], A[o6 + 2] = -grav[0], -grav[1], -grav[2]
            A[o6 + 3], A[o6 + 4], A[o6 + 5] = 0.0, 0.0, 0.0
            for k in range(6):
                s0 = 6 * (iv + k)
                for r in range(6):
                    A[o6 + r] += S[s0 + r] * qdd[iv + k]
            continue
        o6p = 6 * parent[j]
        s0 = 6 * iv
        for r in range(6):
            A[o6 + r] = A[o6p + r] + C[o6 + r] + S[s0 + r] * qdd[iv]


@nb.njit(cache=True, error_model="numpy")
def compute(
    state: NDArray[np.float64],
    a: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    advanced: bool,
) -> int:
    """Everything at the packed state (q, v, tau): forces, contacts over the step, a.

    :func:`uavland.kernel.stage_forces`, ABA of the contact-free forces, the footpads'
    contact-free accelerations and their dynamics over the step
    (:func:`uavland.kernel.stage_contacts`), and a = a_nc + M^-1 tau_c. ``tau`` is left as
    the contact-free generalized force. Returns the status of the guards.
    """
    nq = ints[Header.NQ]
    nv = ints[Header.NV]
    q = state[:nq]
    v = state[nq : nq + nv]
    tau = state[nq + nv : nq + 2 * nv]
    status = kernel.stage_forces(q, v, tau, ints, reals, work, advanced)
    if status != kernel.STATUS_OK:
        return status
    aba_world(q, v, tau, a, ints, reals, work)
    if ints[Header.N_CONTACTS] == 0:
        return kernel.STATUS_OK
    if delassus_due(q, ints, reals, work):
        delassus(ints, reals, work)
        delassus_computed(q, ints, work)
    kernel.foot_accelerations(ints, reals, work)
    if kernel.stage_contacts(ints, reals, work):
        # a += M^-1 J^T (mean contact forces); then the position correction dq = M^-1 J^T c
        acc2 = work[ints[Header.W_SOLVE_ACC] : ints[Header.W_SOLVE_ACC] + nv]
        nc3 = 3 * ints[Header.N_CONTACTS]
        resolve_contacts(
            ints,
            work,
            work[ints[Header.W_CONTACT_FORCE] : ints[Header.W_CONTACT_FORCE] + nc3],
            acc2,
        )
        dt = reals[ints[Header.R_PARAMS] + Param.DT]
        for i in range(nv):
            a[i] += acc2[i]
            acc2[i] = dt * a[i]  # the step's velocity change
        if kernel.position_correction(ints, reals, work, acc2):
            dq = work[ints[Header.W_POSITION_CORRECTION] : ints[Header.W_POSITION_CORRECTION] + nv]
            resolve_contacts(
                ints,
                work,
                work[ints[Header.W_CORRECTION_FORCE] : ints[Header.W_CORRECTION_FORCE] + nc3],
                dq,
            )
    return kernel.STATUS_OK


@nb.njit(cache=True, error_model="numpy")
def advance(
    state: NDArray[np.float64],
    a: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    n: int,
) -> int:
    """Run n steps on the packed state (q, v, tau) with the acceleration ``a`` of its state.

    Each step: :func:`uavland.kernel.stage_advance` with ``a``, then :func:`compute` at the new
    state (which sets ``a`` and the outputs for the next step). A first :func:`compute`
    without advancing sets up the run. Returns 0, or the number of steps taken when one failed
    (its status code is then in the energy slot ``E_STATUS``).
    """
    nq = ints[Header.NQ]
    nv = ints[Header.NV]
    q = state[:nq]
    v = state[nq : nq + nv]
    energy = work[ints[Header.W_ENERGY] : ints[Header.W_ENERGY] + ENERGY_WIDTH]
    for i in range(n):
        kernel.stage_advance(q, v, a, ints, reals, work)
        status = compute(state, a, ints, reals, work, True)
        if status != kernel.STATUS_OK:
            energy[Energy.STATUS] = status
            return i + 1
    return 0


@nb.njit(cache=True, error_model="numpy")
def advance_logged(
    state: NDArray[np.float64],
    a: NDArray[np.float64],
    ints: NDArray[np.int64],
    reals: NDArray[np.float64],
    work: NDArray[np.float64],
    n_blocks: int,
    log_every: int,
    from_packed: NDArray[np.int64],
    from_work: NDArray[np.int64],
    from_reals: NDArray[np.int64],
    rows: NDArray[np.float64],
    first_row: int,
    distances: NDArray[np.float64],
    watch: bool,
    min_radius: float,
) -> tuple[int, int, int, int]:
    """Several logging periods in one call: :func:`advance` ``log_every`` steps, a sample.

    The samples after the first ``n_blocks - 1`` blocks are logged here
    (:func:`uavland.kernel.log_sample`, into ``rows[first_row + i]``, their stability
    distances into ``distances``); the one after the last block is left to the caller, which
    asks its stop conditions there. A block that fails, a sample whose deepest footpad is past
    ``min_radius`` [m], or one overturned (with ``watch``) ends the call at once.

    Returns:
        (blocks run in full, samples logged, steps of a failed block or 0, why it ended: 0 all
        done, 1 overturned at the last sample logged, 2 a footpad deeper than ``min_radius``
        at the last sample logged).
    """
    energy = work[ints[Header.W_ENERGY] : ints[Header.W_ENERGY] + ENERGY_WIDTH]
    logged = 0
    for i in range(n_blocks):
        failed = advance(state, a, ints, reals, work, log_every)
        if failed:
            return i, logged, failed, 0
        if i == n_blocks - 1:
            break
        d = kernel.log_sample(
            state,
            ints,
            reals,
            work,
            from_packed,
            from_work,
            from_reals,
            rows[first_row + logged],
            watch,
        )
        distances[first_row + logged] = d
        logged += 1
        if energy[Energy.MAX_DEPTH] > min_radius:
            return i + 1, logged, 0, 2
        if watch and is_overturned(d):
            return i + 1, logged, 0, 1
    return n_blocks, logged, 0, 0
