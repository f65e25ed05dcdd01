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

from uavland import kernel as K


@nb.njit(cache=True, error_model="numpy")
def _motion_terms(
    ints: NDArray[np.int64], reals: NDArray[np.float64], work: NDArray[np.float64]
) -> None:
    """Spatial velocities V_j, motion subspaces S_j and velocity products c_j (world, origin).

    From the kinematics in ``work``: V_j = (v_O, omega) with v_O the velocity of the body's
    point at the world origin; c_j = V_j x (V_j - V_parent) (zero for the free-flyer root).
    """
    nj = ints[K.H_NJ]
    nv = ints[K.H_NV]
    parent = ints[ints[K.I_PARENT] : ints[K.I_PARENT] + nj]
    jtype = ints[ints[K.I_JTYPE] : ints[K.I_JTYPE] + nj]
    idxv = ints[ints[K.I_IDXV] : ints[K.I_IDXV] + nj]
    axis = reals[ints[K.R_AXIS] : ints[K.R_AXIS] + 3 * nj]
    rot = work[ints[K.W_ROT] : ints[K.W_ROT] + 9 * nj]
    pos = work[ints[K.W_POS] : ints[K.W_POS] + 3 * nj]
    om = work[ints[K.W_OMEGA] : ints[K.W_OMEGA] + 3 * nj]
    vel = work[ints[K.W_VEL] : ints[K.W_VEL] + 3 * nj]
    V = work[ints[K.W_SV] : ints[K.W_SV] + 6 * nj]
    C = work[ints[K.W_SC] : ints[K.W_SC] + 6 * nj]
    S = work[ints[K.W_S] : ints[K.W_S] + 6 * nv]
    for j in range(1, nj):
        r3 = 3 * j
        r9 = 9 * j
        o6 = 6 * j
        wx, wy, wz = om[r3], om[r3 + 1], om[r3 + 2]
        px, py, pz = pos[r3], pos[r3 + 1], pos[r3 + 2]
        cx, cy, cz = K._cross(px, py, pz, wx, wy, wz)
        vox, voy, voz = vel[r3] + cx, vel[r3 + 1] + cy, vel[r3 + 2] + cz  # velocity at origin
        V[o6], V[o6 + 1], V[o6 + 2], V[o6 + 3], V[o6 + 4], V[o6 + 5] = vox, voy, voz, wx, wy, wz
        iv = idxv[j]
        if jtype[j] == K.J_FREEFLYER:
            for k in range(3):
                rx, ry, rz = rot[r9 + k], rot[r9 + 3 + k], rot[r9 + 6 + k]  # column k of R
                s0 = 6 * (iv + k)
                S[s0], S[s0 + 1], S[s0 + 2] = rx, ry, rz
                S[s0 + 3], S[s0 + 4], S[s0 + 5] = 0.0, 0.0, 0.0
                s1 = 6 * (iv + 3 + k)
                ax_, ay_, az_ = K._cross(px, py, pz, rx, ry, rz)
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
        if jtype[j] == K.J_REVOLUTE:
            sx, sy, sz = K._cross(px, py, pz, ux, uy, uz)
            S[s0], S[s0 + 1], S[s0 + 2] = sx, sy, sz
            S[s0 + 3], S[s0 + 4], S[s0 + 5] = ux, uy, uz
        else:
            S[s0], S[s0 + 1], S[s0 + 2] = ux, uy, uz
            S[s0 + 3], S[s0 + 4], S[s0 + 5] = 0.0, 0.0, 0.0
        # c = V x (V - V_parent) (motion cross product)
        o6p = 6 * parent[j]
        dlx, dly, dlz = vox - V[o6p], voy - V[o6p + 1], voz - V[o6p + 2]
        dax, day, daz = wx - V[o6p + 3], wy - V[o6p + 4], wz - V[o6p + 5]
        t1x, t1y, t1z = K._cross(wx, wy, wz, dlx, dly, dlz)
        t2x, t2y, t2z = K._cross(vox, voy, voz, dax, day, daz)
        t3x, t3y, t3z = K._cross(wx, wy, wz, dax, day, daz)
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
    nj = ints[K.H_NJ]
    nv = ints[K.H_NV]
    parent = ints[ints[K.I_PARENT] : ints[K.I_PARENT] + nj]
    jtype = ints[ints[K.I_JTYPE] : ints[K.I_JTYPE] + nj]
    idxv = ints[ints[K.I_IDXV] : ints[K.I_IDXV] + nj]
    inertia = reals[ints[K.R_INERTIA] : ints[K.R_INERTIA] + 13 * nj]
    arm = reals[ints[K.R_ARMATURE] : ints[K.R_ARMATURE] + nv]
    grav = reals[ints[K.R_GRAVITY] : ints[K.R_GRAVITY] + 3]
    rot = work[ints[K.W_ROT] : ints[K.W_ROT] + 9 * nj]
    pos = work[ints[K.W_POS] : ints[K.W_POS] + 3 * nj]
    om = work[ints[K.W_OMEGA] : ints[K.W_OMEGA] + 3 * nj]
    IA = work[ints[K.W_IA] : ints[K.W_IA] + 36 * nj]
    pA = work[ints[K.W_PA] : ints[K.W_PA] + 6 * nj]
    V = work[ints[K.W_SV] : ints[K.W_SV] + 6 * nj]
    C = work[ints[K.W_SC] : ints[K.W_SC] + 6 * nj]
    A = work[ints[K.W_SA] : ints[K.W_SA] + 6 * nj]
    S = work[ints[K.W_S] : ints[K.W_S] + 6 * nv]
    U = work[ints[K.W_U] : ints[K.W_U] + 6 * nv]
    dinv = work[ints[K.W_DINV] : ints[K.W_DINV] + nv]
    uu = work[ints[K.W_UU] : ints[K.W_UU] + nv]
    droot = work[ints[K.W_DROOT] : ints[K.W_DROOT] + 36].reshape(6, 6)
    tmp = ints[K.W_TMP]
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
        fx, fy, fz = K._cross(wx, wy, wz, h[0], h[1], h[2])
        nx, ny, nz = K._cross(wx, wy, wz, h[3], h[4], h[5])
        ex, ey, ez = K._cross(vox, voy, voz, h[0], h[1], h[2])
        pA[o6], pA[o6 + 1], pA[o6 + 2] = fx, fy, fz
        pA[o6 + 3], pA[o6 + 4], pA[o6 + 5] = nx + ex, ny + ey, nz + ez
    # ---- pass 2: articulated inertias and bias forces, leaves to root
    for j in range(nj - 1, 0, -1):
        o6 = 6 * j
        o36 = 36 * j
        iv = idxv[j]
        Ij = IA[o36 : o36 + 36]
        if jtype[j] == K.J_FREEFLYER:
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
        if jtype[j] == K.J_FREEFLYER:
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
    nj = ints[K.H_NJ]
    nv = ints[K.H_NV]
    nc = ints[K.H_NC]
    npt = ints[K.H_NPT]
    parent = ints[ints[K.I_PARENT] : ints[K.I_PARENT] + nj]
    jtype = ints[ints[K.I_JTYPE] : ints[K.I_JTYPE] + nj]
    idxv = ints[ints[K.I_IDXV] : ints[K.I_IDXV] + nj]
    cpt = ints[ints[K.I_CPT] : ints[K.I_CPT] + nc]
    ptj = ints[ints[K.I_PTJOINT] : ints[K.I_PTJOINT] + npt]
    ppos = work[ints[K.W_PTPOS] : ints[K.W_PTPOS] + 3 * npt]
    S = work[ints[K.W_S] : ints[K.W_S] + 6 * nv]
    U = work[ints[K.W_U] : ints[K.W_U] + 6 * nv]
    dinv = work[ints[K.W_DINV] : ints[K.W_DINV] + nv]
    droot = work[ints[K.W_DROOT] : ints[K.W_DROOT] + 36].reshape(6, 6)
    pA = work[ints[K.W_PA2] : ints[K.W_PA2] + 6 * nj]
    A = work[ints[K.W_A2] : ints[K.W_A2] + 6 * nj]
    uu = work[ints[K.W_UU2] : ints[K.W_UU2] + nv]
    rhs = work[ints[K.W_TMP] + 39 : ints[K.W_TMP] + 45]
    for k in range(6 * nj):
        pA[k] = 0.0
    # external spatial forces at the world origin (f, p x f), with ABA's sign: p = -f_ext
    for c in range(nc):
        i = cpt[c]
        o6 = 6 * ptj[i]
        fx, fy, fz = forces[3 * c], forces[3 * c + 1], forces[3 * c + 2]
        mx, my, mz = K._cross(ppos[3 * i], ppos[3 * i + 1], ppos[3 * i + 2], fx, fy, fz)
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
        if jtype[j] == K.J_FREEFLYER:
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
    nj = ints[K.H_NJ]
    nv = ints[K.H_NV]
    parent = ints[ints[K.I_PARENT] : ints[K.I_PARENT] + nj]
    jtype = ints[ints[K.I_JTYPE] : ints[K.I_JTYPE] + nj]
    idxv = ints[ints[K.I_IDXV] : ints[K.I_IDXV] + nj]
    grav = reals[ints[K.R_GRAVITY] : ints[K.R_GRAVITY] + 3]
    C = work[ints[K.W_SC] : ints[K.W_SC] + 6 * nj]
    A = work[ints[K.W_SA] : ints[K.W_SA] + 6 * nj]
    S = work[ints[K.W_S] : ints[K.W_S] + 6 * nv]
    for j in range(1, nj):
        o6 = 6 * j
        iv = idxv[j]
        if jtype[j] == K.J_FREEFLYER:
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
    nq = ints[K.H_NQ]
    nv = ints[K.H_NV]
    q = state[:nq]
    v = state[nq : nq + nv]
    tau = state[nq + nv : nq + 2 * nv]
    status = K.stage_forces(q, v, tau, ints, reals, work, advanced)
    if status != K.STATUS_OK:
        return status
    aba_world(q, v, tau, a, ints, reals, work)
    if ints[K.H_NC] == 0:
        return K.STATUS_OK
    K.foot_accelerations(ints, reals, work)
    if K.stage_contacts(ints, reals, work):
        # a += M^-1 J^T (mean contact forces); then the position correction dq = M^-1 J^T c
        acc2 = work[ints[K.W_ACC2] : ints[K.W_ACC2] + nv]
        nc3 = 3 * ints[K.H_NC]
        resolve_contacts(ints, work, work[ints[K.W_CF1] : ints[K.W_CF1] + nc3], acc2)
        dt = reals[ints[K.R_PARAMS] + K.P_DT]
        for i in range(nv):
            a[i] += acc2[i]
            acc2[i] = dt * a[i]  # the step's velocity change
        if K.position_correction(ints, reals, work, acc2):
            dq = work[ints[K.W_DQC] : ints[K.W_DQC] + nv]
            resolve_contacts(ints, work, work[ints[K.W_CF2] : ints[K.W_CF2] + nc3], dq)
    return K.STATUS_OK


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
    nq = ints[K.H_NQ]
    nv = ints[K.H_NV]
    q = state[:nq]
    v = state[nq : nq + nv]
    energy = work[ints[K.W_ENERGY] : ints[K.W_ENERGY] + K.E_WIDTH]
    for i in range(n):
        K.stage_advance(q, v, a, ints, reals, work)
        status = compute(state, a, ints, reals, work, True)
        if status != K.STATUS_OK:
            energy[K.E_STATUS] = status
            return i + 1
    return 0
