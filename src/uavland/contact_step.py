"""The footpads' contact dynamics within one time step, resolved on sub-steps.

Why: a footpad is a light body (its inverse effective mass along the normal, g_n = n^T J M^-1
J^T n, is about 3.3 /kg on the paper's UAV) pressed by a stiff, strongly damped contact: the
Kelvin-Voigt damping alone gives it a time constant 1 / (D g_n) of about 0.17 ms, under two
default steps. A force law sampled once per step cannot follow that transient: the
touchdown peak becomes a sample, the force history depends on where touchdown falls inside
the step, and friction, which scales with the normal force, inherits the error.

How: each step, before the vehicle's state is advanced, this module integrates the
contact-space dynamics of every footpad over the step,

    dp/dt = w,    dw/dt = a_f + sum_j W_ij F_j(p, w),

where p and w are the footpad centre's position and velocity, a_f its acceleration without
contact forces (from the articulated-body algorithm at the step's start: gravity, absorbers,
servos, velocity products), W the Delassus matrix J M^-1 J^T of the footpads (at the step's
start, :func:`uavland.aba.delassus`; its 3 x 3 blocks W_ii are each footpad's inverse effective
mass) and F the contact forces of :mod:`uavland.contact` (Hertz normal force, elasto-plastic
Stribeck friction). The
terrain is its tangent plane under the footpad at the step's start. The sub-steps are the
linearly implicit midpoint rule (second order, A-stable) on each footpad's 3-D system,
coupled to the other footpads through their forces of the previous sub-step; touchdown is
located inside a sub-step from the free motion (a quadratic in time), so contact starts at
zero depth with the exact approach speed, wherever it falls in the step. The step then applies
each footpad's mean force (its impulse over the step divided by dt) to the vehicle, whose
state advances with the exact articulated-body dynamics at that force.

The module also keeps what the step's samples cannot: the supremum of each footpad's normal
law over the run and its time, evaluated at every sub-step and at touchdown, the mean force
the step applied, and the time of each footpad's first touchdown.

Friction state (per footpad, 8 numbers): mode (-1 no contact, 0 sticking, 1 sliding over the
last sub-step), the anchor point of the pad's tangential spring (world, 3; the spring's
stretch is the footpad centre's tangential offset from it), the slider's velocity over the
last sub-step (3) [m/s] and the age of the contact (the time since its touchdown) [s].

Sub-steps: the touchdown transient is the fast part (the footpad stops within a few time
constants 1 / (c_n g_n)); once it has decayed, the contact evolves at the pace of the vehicle
and the midpoint rule follows it with far fewer sub-steps (it damps the fast mode it leaves
behind: its amplification is 0 at a sub-step of 2 / rate). So a step takes sub-steps of
``SUBSTEP_RATE`` / rate while any footpad is in a transient (it touches down in the step, is
younger than ``TRANSIENT_TIME_CONSTANTS`` of its fast time constant, slides, carries less than
``LIGHT_LOAD_FRACTION`` of its share of the vehicle's weight, so that it may lift off, or its
depth changes by more than ``DEPTH_CHANGE_FRACTION`` of itself in the step: an impact), and of
``SETTLED_SUBSTEP_RATE`` / rate otherwise.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import NDArray

from uavland.contact import (
    KELVIN_VOIGT,
    normal_force_scalar,
    normal_force_slopes_scalar,
    stribeck_scalar,
)
from uavland.layout import FRICTION_STATE_WIDTH, PEAK_WIDTH, ContactParam, FrictionState

MODE_NONE, MODE_STICK, MODE_SLIP = -1.0, 0.0, 1.0
#: Sub-steps are sized so that (sub-step) x (fastest contact rate) <= this [-] in a transient.
#: The implicit midpoint rule follows an exponential decay to 0.2 % per sub-step at x = 0.25
#: (its amplification (1 - x/2) / (1 + x/2) against exp(-x)); what sets 0.125 is friction. A
#: sliding sub-step holds the limit of the slider's speed over the sub-step before, so a slide
#: is first order in the sub-step (the onset of a slide is located inside its sub-step:
#: ``SPLIT_MIN``): the flat vy = 1.5 m/s landing's steady roll at dt = 1e-4 is 0.0127, 0.0042,
#: 0.0031 and 0.0025 deg at 0.25, 0.125, 0.0625 and 0.03125 (its dt -> 0 limit 0.0019 deg),
#: the step drop's largest roll 0.2829, 0.2866, 0.2880 and 0.2889 deg. 0.125 puts the first
#: within its 0.01 deg target at +10 to 20 % of a near-boundary landing's cost
#: (``benchmarks/bench_dt.py``, docs/convergence.rst).
SUBSTEP_RATE = 0.125
#: An oscillation (an elastic rate sqrt(k g)) counts this many times a decay rate: at the
#: transient's sub-steps, h omega = SUBSTEP_RATE / ELASTIC_WEIGHT = 0.05, where the midpoint
#: rule's phase error per sub-step, (h omega)^2 / 12, is below 1e-3 [-].
ELASTIC_WEIGHT = 2.5
#: After the touchdown transient: sub-steps of at most this / rate [-]. The midpoint rule
#: then follows a decaying mode to 2 % per sub-step ((1 - x/2) / (1 + x/2) = 0.538 against
#: exp(-x) = 0.549 at x = 0.6), a mode the transient has already damped to exp(-8) of its
#: jump, and an oscillation (h omega <= 0.24) to a phase error below 0.5 % per sub-step (2 is
#: where a decaying mode is damped completely in one sub-step, amplification 0). The paper's
#: UAV standing has a fastest rate D g_n = 5776 /s, so one sub-step a step at the default dt
#: (dt rate = 0.578), where 0.5 gave it two: the convergence study's figures at the default
#: step moved by at most 0.0003 deg in roll, 0.004 mm/s in speed and 0.0005 J in the energy
#: balance error, and no verdict changed (``benchmarks/bench_dt.py``, docs/convergence.rst).
SETTLED_SUBSTEP_RATE = 0.6
#: The touchdown transient lasts this many fast time constants 1 / rate of the footpad
#: (exp(-8) = 3e-4 of the initial velocity jump is left) [-].
TRANSIENT_TIME_CONSTANTS = 8.0
#: A footpad whose depth changes by more than this fraction of itself in one step is in a
#: transient (an impact's compression or rebound) [-].
DEPTH_CHANGE_FRACTION = 0.02
#: At most this many sub-steps per step (a cap on the cost of a very stiff contact): a
#: transient step resolves a contact up to dt x rate = MAX_SUBSTEPS x SUBSTEP_RATE = 16, as
#: 64 sub-steps did at the former 0.25.
MAX_SUBSTEPS = 128
#: A sub-step is taken in two where its footpad starts to slide (:func:`_contact_substep`)
#: unless the limit is reached within this fraction of its ends [-]: a shorter part changes
#: nothing the sub-step's own error does not.
SPLIT_MIN = 1e-3
#: A footpad is lightly loaded, and may lift off, below this share of the vehicle's weight per
#: footpad (m g / n): its steps take the fine sub-steps [-].
LIGHT_LOAD_FRACTION = 0.5


@nb.njit(cache=True, inline="always", error_model="numpy")
def _dot(ax: float, ay: float, az: float, bx: float, by: float, bz: float) -> float:
    return ax * bx + ay * by + az * bz


@nb.njit(cache=True, error_model="numpy")
def crossing_time(depth: float, rate: float, accel: float, horizon: float) -> float:
    """First time in [0, horizon] at which depth + rate t + accel t^2 / 2 reaches 0 from below.

    Returns -1 when it does not (the footpad stays clear of the ground over the horizon).
    """
    if depth >= 0.0:
        return 0.0
    c2 = 0.5 * accel
    c1 = rate
    c0 = depth
    if c2 == 0.0:
        if c1 <= 0.0:
            return -1.0
        t = -c0 / c1
        return t if t <= horizon else -1.0
    disc = c1 * c1 - 4.0 * c2 * c0
    if disc < 0.0:
        return -1.0
    root = math.sqrt(disc)
    # the two roots without cancellation
    qq = -0.5 * (c1 + root) if c1 >= 0.0 else -0.5 * (c1 - root)
    best = -1.0
    for t in (qq / c2, c0 / qq if qq != 0.0 else -1.0):
        if 0.0 <= t <= horizon and (best < 0.0 or t < best):
            best = t
    return best


@nb.njit(cache=True, error_model="numpy")
def substep_count(
    dt: float,
    nc: int,
    active: NDArray[np.float64],
    depth0: NDArray[np.float64],
    rate0: NDArray[np.float64],
    g_normal: NDArray[np.float64],
    g_tangent: NDArray[np.float64],
    state: NDArray[np.float64],
    law0: NDArray[np.float64],
    par: NDArray[np.float64],
) -> int:
    """Sub-steps for this step: the fastest rate of any footpad that touches in it.

    The rates of a footpad of inverse effective masses g_n (along the normal) and g_t (the
    sum of the tangential ones, an upper bound of the larger): its normal damping c_n g_n and
    stiffness sqrt(k_n g_n) at its state, and the pad's tangential c_t g_t and sqrt(k_t g_t).
    Sub-steps of at most ``par[ContactParam.SUBSTEP_RATE]`` / rate while a footpad is in a
    transient (it touches down in this step, its contact is younger than
    ``par[ContactParam.TRANSIENT_TIME_CONSTANTS]`` time constants, it slides, its normal law
    ``law0`` at the state is below ``par[ContactParam.LIGHT_LOAD]`` so that it may lift
    off, or its depth changes by more than ``DEPTH_CHANGE_FRACTION`` of itself in the step),
    ``par[ContactParam.SETTLED_SUBSTEP_RATE]`` / rate otherwise (see the module docstring).
    """
    fastest = 0.0
    transient = False
    for c in range(nc):
        if active[c] == 0.0:
            continue
        gn = g_normal[c]
        gt = g_tangent[c]
        d = depth0[c] if depth0[c] > 0.0 else 0.0
        # The normal law's slopes at the deeper of the state and the depth at which an
        # undamped impact at the approach rate would stop, (5 u^2 / (4 K g_n))^(2/5): the
        # stiffness ahead, not the zero of a touchdown.
        u = rate0[c]
        if u > 0.0 and gn > 0.0:
            reach = (
                1.25 * u * u / (par[ContactParam.STIFFNESS] * gn)
            )  # the impact depth to the power 2.5
            if reach > d * d * math.sqrt(d):
                d = reach**0.4
        _, kn, cn = normal_force_slopes_scalar(
            d + 1e-12,
            u,
            par[ContactParam.STIFFNESS],
            par[ContactParam.DAMPING],
            par[ContactParam.HUNT_CROSSLEY],
            int(par[ContactParam.LAW]),
        )
        rate = max(
            cn * gn,
            par[ContactParam.TANGENTIAL_DAMPING] * gt,
            ELASTIC_WEIGHT * math.sqrt(kn * gn),
            ELASTIC_WEIGHT * math.sqrt(par[ContactParam.TANGENTIAL_STIFFNESS] * gt),
        )
        if rate > fastest:
            fastest = rate
        row = FRICTION_STATE_WIDTH * c
        if (
            state[row + FrictionState.MODE] != MODE_STICK  # touching down in this step, or sliding
            or state[row + FrictionState.AGE] * rate
            < par[ContactParam.TRANSIENT_TIME_CONSTANTS]  # just touched down
            or law0[c] < par[ContactParam.LIGHT_LOAD]  # lightly loaded: may lift off
            or abs(u) * dt > DEPTH_CHANGE_FRACTION * depth0[c]  # compressing or rebounding
        ):
            transient = True
    n = int(
        math.ceil(
            dt
            * fastest
            / (
                par[ContactParam.SUBSTEP_RATE]
                if transient
                else par[ContactParam.SETTLED_SUBSTEP_RATE]
            )
        )
    )
    if n < 1:
        return 1
    return n if n < MAX_SUBSTEPS else MAX_SUBSTEPS


@nb.njit(cache=True, error_model="numpy")
def footpads_step(
    dt: float,
    nsub: int,
    t_start: float,
    pos: NDArray[np.float64],
    vel: NDArray[np.float64],
    acc: NDArray[np.float64],
    nrm: NDArray[np.float64],
    depth0: NDArray[np.float64],
    wdel: NDArray[np.float64],
    state: NDArray[np.float64],
    state_next: NDArray[np.float64],
    par: NDArray[np.float64],
    impulse: NDArray[np.float64],
    law0: NDArray[np.float64],
    peak: NDArray[np.float64],
    touch: NDArray[np.float64],
    scratch: NDArray[np.float64],
) -> tuple[float, float]:
    """Integrate the footpads' contact dynamics over one step of ``nsub`` sub-steps.

    Args:
        dt: Step [s].
        nsub: Sub-steps.
        t_start: Time of the step's start since the run began [s] (for the peaks' times).
        pos: Footpad centres' positions, world (3 nc,) [m].
        vel: Their velocities (3 nc,) [m/s].
        acc: Their contact-free accelerations (3 nc,) [m/s^2].
        nrm: Terrain normals under the footpads (3 nc,).
        depth0: The footpads' depths at the step's start (nc,) [m].
        wdel: Delassus matrix J M^-1 J^T, row-major (3 nc x 3 nc) [1/kg].
        state: Friction state at the step's start (7 nc, see the module docstring).
        state_next: Out: the friction state at the step's end.
        par: Contact and friction parameters (P_* indices).
        impulse: Out: each footpad's contact impulse over the step, world (3 nc,) [N s].
        law0: The normal law at the step's start (nc,), :func:`touching_law` of each
            footpad's depth and depth rate [N] (the caller's: it sizes the sub-steps too).
        peak: In/out: per footpad (``PEAK_WIDTH``), the supremum of the normal law so far and
            its time, the largest mean normal force a step applied and its step's start, and
            the largest depth and its time.
        touch: In/out: per footpad, the first touchdown and the last lift-off, located inside
            their sub-steps (-1: none yet) (2 nc,) [s].
        scratch: Work space (at least 15 nc); its first 3 nc are the displacements at the
            step's end, then their velocities, and at 12 nc the first moments of the impulses
            about the step's start, int_0^dt s F(s) ds [N s^2].

    Returns:
        The energy the contacts dissipated over the step [J] and their elastic energy at the
        step's start [J].
    """
    nc = depth0.size
    n3 = 3 * nc
    kk, dd, hc, law = (
        par[ContactParam.STIFFNESS],
        par[ContactParam.DAMPING],
        par[ContactParam.HUNT_CROSSLEY],
        int(par[ContactParam.LAW]),
    )
    kt = par[ContactParam.TANGENTIAL_STIFFNESS]
    dp = scratch[0:n3]  # displacement of each centre since the step's start
    w = scratch[n3 : 2 * n3]  # velocity
    fprev = scratch[2 * n3 : 3 * n3]  # force of the last sub-step (the coupling)
    fnow = scratch[3 * n3 : 4 * n3]
    moment = scratch[4 * n3 : 5 * n3]  # the impulse's first moment about the step's start
    for k in range(n3):
        dp[k] = 0.0
        w[k] = vel[k]
        impulse[k] = 0.0
        moment[k] = 0.0
    for k in range(FRICTION_STATE_WIDTH * nc):
        state_next[k] = state[k]
    elastic = 0.0
    released = 0.0
    # ---- the state at the step's start: law values, friction state, first coupling forces
    for c in range(nc):
        o = 3 * c
        row = FRICTION_STATE_WIDTH * c
        nx, ny, nz = nrm[o], nrm[o + 1], nrm[o + 2]
        depth = depth0[c]
        fprev[o] = fprev[o + 1] = fprev[o + 2] = 0.0
        zx = pos[o] - state_next[row + FrictionState.ANCHOR_X]
        zy = pos[o + 1] - state_next[row + FrictionState.ANCHOR_Y]
        zz = pos[o + 2] - state_next[row + FrictionState.ANCHOR_Z]
        zn = _dot(zx, zy, zz, nx, ny, nz)
        zx, zy, zz = zx - zn * nx, zy - zn * ny, zz - zn * nz
        rate = -_dot(nx, ny, nz, vel[o], vel[o + 1], vel[o + 2])
        if depth < 0.0 or (depth == 0.0 and rate <= 0.0):
            # left the ground since: the pad lets go
            if state_next[row + FrictionState.MODE] != MODE_NONE:
                released += 0.5 * kt * _dot(zx, zy, zz, zx, zy, zz)
            state_next[row + FrictionState.MODE] = MODE_NONE
            continue
        fn = law0[c]
        if fn > peak[PEAK_WIDTH * c]:
            peak[PEAK_WIDTH * c] = fn
            peak[PEAK_WIDTH * c + 1] = t_start
        # in contact without a friction state: anchor here
        if state_next[row + FrictionState.MODE] == MODE_NONE:
            state_next[row + FrictionState.MODE] = MODE_STICK
            state_next[row + FrictionState.AGE] = 0.0
            for a in range(3):
                state_next[row + FrictionState.ANCHOR_X + a] = pos[o + a]
                state_next[row + FrictionState.SLIP_X + a] = 0.0
            zx = zy = zz = 0.0
            if touch[2 * c] < 0.0:  # touching from the run's start: its touchdown is now
                touch[2 * c] = t_start
        elastic += 0.4 * kk * depth * depth * math.sqrt(depth)
        elastic += 0.5 * kt * _dot(zx, zy, zz, zx, zy, zz)
        fprev[o] = fn * nx - kt * zx
        fprev[o + 1] = fn * ny - kt * zy
        fprev[o + 2] = fn * nz - kt * zz
    dissipated = released
    h = dt / nsub
    for sub in range(nsub):
        t_sub = sub * h
        for c in range(nc):
            o = 3 * c
            row = FRICTION_STATE_WIDTH * c
            nx, ny, nz = nrm[o], nrm[o + 1], nrm[o + 2]
            # contact-free acceleration plus the other footpads' pull through the vehicle
            ax, ay, az = acc[o], acc[o + 1], acc[o + 2]
            for d in range(nc):
                if d == c:
                    continue
                od = 3 * d
                f0, f1, f2 = fprev[od], fprev[od + 1], fprev[od + 2]
                r0 = o * n3 + od
                ax += wdel[r0] * f0 + wdel[r0 + 1] * f1 + wdel[r0 + 2] * f2
                r1 = r0 + n3
                ay += wdel[r1] * f0 + wdel[r1 + 1] * f1 + wdel[r1 + 2] * f2
                r2 = r1 + n3
                az += wdel[r2] * f0 + wdel[r2 + 1] * f1 + wdel[r2 + 2] * f2
            wx, wy, wz = w[o], w[o + 1], w[o + 2]
            depth = depth0[c] - _dot(nx, ny, nz, dp[o], dp[o + 1], dp[o + 2])
            rate = -_dot(nx, ny, nz, wx, wy, wz)
            remaining = h
            t_here = t_sub
            if state_next[row + FrictionState.MODE] == MODE_NONE:
                # free flight; touchdown inside this sub-step?
                accel_n = -_dot(nx, ny, nz, ax, ay, az)
                tc = crossing_time(depth, rate, accel_n, h)
                if tc < 0.0:
                    dp[o] += h * wx + 0.5 * h * h * ax
                    dp[o + 1] += h * wy + 0.5 * h * h * ay
                    dp[o + 2] += h * wz + 0.5 * h * h * az
                    w[o], w[o + 1], w[o + 2] = wx + h * ax, wy + h * ay, wz + h * az
                    fnow[o] = fnow[o + 1] = fnow[o + 2] = 0.0
                    continue
                dp[o] += tc * wx + 0.5 * tc * tc * ax
                dp[o + 1] += tc * wy + 0.5 * tc * tc * ay
                dp[o + 2] += tc * wz + 0.5 * tc * tc * az
                wx, wy, wz = wx + tc * ax, wy + tc * ay, wz + tc * az
                remaining = h - tc
                t_here = t_sub + tc
                depth = 0.0
                rate = -_dot(nx, ny, nz, wx, wy, wz)
                # the pad touches: its spring is unstretched, anchored where it touched
                state_next[row + FrictionState.MODE] = MODE_STICK
                state_next[
                    row + FrictionState.AGE
                ] = -t_here  # the age at the step's end: dt - t_here
                for a in range(3):
                    state_next[row + FrictionState.ANCHOR_X + a] = pos[o + a] + dp[o + a]
                    state_next[row + FrictionState.SLIP_X + a] = 0.0
                if touch[2 * c] < 0.0:
                    touch[2 * c] = t_start + t_here
                if law == KELVIN_VOIGT and dd * rate > peak[PEAK_WIDTH * c]:  # the jump D delta_dot
                    peak[PEAK_WIDTH * c] = dd * rate
                    peak[PEAK_WIDTH * c + 1] = t_start + t_here
                w[o], w[o + 1], w[o + 2] = wx, wy, wz  # the velocity at touchdown
            fnow[o] = fnow[o + 1] = fnow[o + 2] = 0.0
            span = remaining  # the part of the sub-step taken now: all, or up to a split
            split = True  # a split is asked of the first part only
            part = 0
            while span > 0.0:
                fn_, kn_, cn_ = touching_law(depth, rate, kk, dd, hc, law)
                if fn_ > peak[PEAK_WIDTH * c]:
                    peak[PEAK_WIDTH * c] = fn_
                    peak[PEAK_WIDTH * c + 1] = t_start + t_here
                px, py, pz = pos[o] + dp[o], pos[o + 1] + dp[o + 1], pos[o + 2] + dp[o + 2]
                fx, fy, fz, diss, law_mid, depth_mid, theta = _contact_substep(
                    span,
                    c,
                    px,
                    py,
                    pz,
                    w[o],
                    w[o + 1],
                    w[o + 2],
                    ax,
                    ay,
                    az,
                    nx,
                    ny,
                    nz,
                    depth,
                    fn_,
                    kn_,
                    cn_,
                    wdel,
                    n3,
                    state_next,
                    par,
                    w,
                    dp,
                    split,
                )
                split = False
                if theta > 0.0:  # sticks up to theta of the span, then slides: two parts
                    span = theta * remaining
                    continue
                dissipated += diss
                # the peaks also at the part's midpoint: the law's supremum and the depth's
                t_mid = t_start + t_here + 0.5 * span
                if law_mid > peak[PEAK_WIDTH * c]:
                    peak[PEAK_WIDTH * c] = law_mid
                    peak[PEAK_WIDTH * c + 1] = t_mid
                if depth_mid > peak[PEAK_WIDTH * c + 4]:
                    peak[PEAK_WIDTH * c + 4] = depth_mid
                    peak[PEAK_WIDTH * c + 5] = t_mid
                # the mean force over the sub-step (zero before a touchdown inside it)
                frac = span / h
                fnow[o] += fx * frac
                fnow[o + 1] += fy * frac
                fnow[o + 2] += fz * frac
                impulse[o] += span * fx
                impulse[o + 1] += span * fy
                impulse[o + 2] += span * fz
                # the impulse's first moment about the step's start, int s F ds
                arm = span * (t_here + 0.5 * span)
                moment[o] += arm * fx
                moment[o + 1] += arm * fy
                moment[o + 2] += arm * fz
                depth_end = depth0[c] - _dot(nx, ny, nz, dp[o], dp[o + 1], dp[o + 2])
                if depth_end > peak[PEAK_WIDTH * c + 4]:
                    peak[PEAK_WIDTH * c + 4] = depth_end
                    peak[PEAK_WIDTH * c + 5] = t_start + t_here + span
                rest = remaining - span if part == 0 and span < remaining else 0.0
                # lift-off at the part's end: the pad's spring lets go of what it held; the
                # time where the depth crossed zero, interpolated on the part
                if depth_end <= 0.0:
                    frac0 = depth / (depth - depth_end) if depth > depth_end else 1.0
                    touch[2 * c + 1] = t_start + t_here + frac0 * span
                    zx = pos[o] + dp[o] - state_next[row + FrictionState.ANCHOR_X]
                    zy = pos[o + 1] + dp[o + 1] - state_next[row + FrictionState.ANCHOR_Y]
                    zz = pos[o + 2] + dp[o + 2] - state_next[row + FrictionState.ANCHOR_Z]
                    zn = _dot(zx, zy, zz, nx, ny, nz)
                    zx, zy, zz = zx - zn * nx, zy - zn * ny, zz - zn * nz
                    dissipated += 0.5 * kt * _dot(zx, zy, zz, zx, zy, zz)
                    state_next[row + FrictionState.MODE] = MODE_NONE
                    if rest > 0.0:  # the rest of the sub-step in free flight
                        dp[o] += rest * w[o] + 0.5 * rest * rest * ax
                        dp[o + 1] += rest * w[o + 1] + 0.5 * rest * rest * ay
                        dp[o + 2] += rest * w[o + 2] + 0.5 * rest * rest * az
                        w[o], w[o + 1], w[o + 2] = (
                            w[o] + rest * ax,
                            w[o + 1] + rest * ay,
                            w[o + 2] + rest * az,
                        )
                    break
                t_here += span
                span = rest
                part = 1
                depth = depth_end
                rate = -_dot(nx, ny, nz, w[o], w[o + 1], w[o + 2])
        for k in range(n3):
            fprev[k] = fnow[k]
    for c in range(nc):
        o = 3 * c
        row = FRICTION_STATE_WIDTH * c
        if state_next[row + FrictionState.MODE] == MODE_NONE:
            state_next[row + FrictionState.AGE] = 0.0
        else:
            state_next[row + FrictionState.AGE] += dt
        fn_mean = _dot(nrm[o], nrm[o + 1], nrm[o + 2], impulse[o], impulse[o + 1], impulse[o + 2])
        fn_mean /= dt
        if fn_mean > peak[PEAK_WIDTH * c + 2]:
            peak[PEAK_WIDTH * c + 2] = fn_mean
            peak[PEAK_WIDTH * c + 3] = t_start
    return dissipated, elastic


@nb.njit(cache=True, inline="always", error_model="numpy")
def touching_law(
    depth: float, rate: float, kk: float, dd: float, hc: float, law: int
) -> tuple[float, float, float]:
    """The normal law and its slopes (force, dF/d depth, dF/d rate) of a touching footpad.

    At zero depth while penetrating, a touchdown, the right limit depth -> 0+: Kelvin-Voigt's
    jump D rate with its damping slope D, not the law's out-of-contact zero (which would leave
    the footpad's first sub-step in contact undamped: an error proportional to that
    sub-step's length). Zero out of contact.
    """
    if depth > 0.0:
        return normal_force_slopes_scalar(depth, rate, kk, dd, hc, law)
    if depth == 0.0 and law == KELVIN_VOIGT and rate > 0.0:
        return dd * rate, 0.0, dd
    return 0.0, 0.0, 0.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def _law_and_damping_power(
    depth: float, rate: float, par: NDArray[np.float64]
) -> tuple[float, float]:
    """The normal law [N] at (depth, rate) and the power its damping takes, (F - K d^1.5) rate [W].

    The law's own value, not the linearised force the sub-step applied: the difference is the
    integrator's error, which shows in the energy balance, not as dissipation. Where the law
    is clamped at zero (it would pull), its damping takes the elastic force's whole power.
    """
    if depth <= 0.0:
        return 0.0, 0.0
    kk = par[ContactParam.STIFFNESS]
    elastic = kk * depth * math.sqrt(depth)
    law = normal_force_scalar(
        depth,
        rate,
        kk,
        par[ContactParam.DAMPING],
        par[ContactParam.HUNT_CROSSLEY],
        int(par[ContactParam.LAW]),
    )
    return law, (law - elastic) * rate


@nb.njit(cache=True, error_model="numpy")
def _contact_substep(
    hh: float,
    c: int,
    px: float,
    py: float,
    pz: float,
    wx: float,
    wy: float,
    wz: float,
    ax: float,
    ay: float,
    az: float,
    nx: float,
    ny: float,
    nz: float,
    depth: float,
    fn: float,
    kn: float,
    cn: float,
    wdel: NDArray[np.float64],
    n3: int,
    st: NDArray[np.float64],
    par: NDArray[np.float64],
    w: NDArray[np.float64],
    dp: NDArray[np.float64],
    allow_split: bool,
) -> tuple[float, float, float, float, float, float, float]:
    """One footpad in contact over one sub-step.

    Returns its mean force (world, 3), the energy dissipated, the normal law and the depth
    at the sub-step's midpoint (for the peaks of the law and of the depth), and 0; or, with
    ``allow_split``, for a footpad in the sticking mode (it stuck over the sub-step before, or
    has just touched down) whose tangential force reaches the friction limit inside this one,
    the fraction of the sub-step where it does (linear in the stick attempt's force, in
    (0, 1)) with nothing changed: the caller then
    takes the sub-step in two, so that sliding starts where the limit is reached instead of
    at a sub-step's start (a first-order error in the sub-step otherwise).

    First as sticking: the pad's spring (stretch z = P (p - anchor)) and damper with the normal
    law, all linearised, by the linearly implicit midpoint rule on the footpad's 3-D system
    (straight-line code: the common case). When the midpoint normal force would pull, the
    sub-step carries no force; when the pad's midpoint tangential force exceeds the friction
    limit mu F_n (mu of the slider's speed over the last sub-step: mu_s from rest), the force is
    the limit in that direction, and the slider moves just as far as keeps the spring's
    stretch within the limit's, cap / kt (a return map; it stays when the damper carried the
    excess). Either way the footpad then moves under that fixed force exactly. Updates the
    footpad's ``w``, ``dp`` and friction state ``st``.
    """
    o = 3 * c
    row = FRICTION_STATE_WIDTH * c
    mu_static, mu_sliding, stribeck_speed = (
        par[ContactParam.MU_STATIC],
        par[ContactParam.MU_SLIDING],
        par[ContactParam.STRIBECK_SPEED],
    )
    kt, ct = par[ContactParam.TANGENTIAL_STIFFNESS], par[ContactParam.TANGENTIAL_DAMPING]
    # the pad's stretch and the tangential velocity
    zx, zy, zz = (
        px - st[row + FrictionState.ANCHOR_X],
        py - st[row + FrictionState.ANCHOR_Y],
        pz - st[row + FrictionState.ANCHOR_Z],
    )
    zn = zx * nx + zy * ny + zz * nz
    zx, zy, zz = zx - zn * nx, zy - zn * ny, zz - zn * nz
    wn = wx * nx + wy * ny + wz * nz
    tx, ty, tz = wx - wn * nx, wy - wn * ny, wz - wn * nz
    r0 = o * n3 + o
    r1 = r0 + n3
    r2 = r1 + n3
    w00, w01, w02 = wdel[r0], wdel[r0 + 1], wdel[r0 + 2]
    w10, w11, w12 = wdel[r1], wdel[r1 + 1], wdel[r1 + 2]
    w20, w21, w22 = wdel[r2], wdel[r2 + 1], wdel[r2 + 2]
    half = 0.5 * hh
    # (I + h/2 W (C + h/2 Kel)) dw = h (a + W (F - h/2 Kel w)), -dF/dw = C = cn n n^T + ct P,
    # -dF/dp = Kel = kn n n^T + kt P; C + h/2 Kel = beta I + (alpha - beta) n n^T.
    alpha = cn + half * kn
    beta = ct + half * kt
    wnx = w00 * nx + w01 * ny + w02 * nz
    wny = w10 * nx + w11 * ny + w12 * nz
    wnz = w20 * nx + w21 * ny + w22 * nz
    hb = half * beta
    hg = half * (alpha - beta)
    a00 = 1.0 + hb * w00 + hg * wnx * nx
    a01 = hb * w01 + hg * wnx * ny
    a02 = hb * w02 + hg * wnx * nz
    a10 = hb * w10 + hg * wny * nx
    a11 = 1.0 + hb * w11 + hg * wny * ny
    a12 = hb * w12 + hg * wny * nz
    a20 = hb * w20 + hg * wnz * nx
    a21 = hb * w21 + hg * wnz * ny
    a22 = 1.0 + hb * w22 + hg * wnz * nz
    # F - h/2 Kel w, with F = fn n - kt z - ct t
    gx = fn * nx - kt * zx - ct * tx - half * (kn * wn * nx + kt * tx)
    gy = fn * ny - kt * zy - ct * ty - half * (kn * wn * ny + kt * ty)
    gz = fn * nz - kt * zz - ct * tz - half * (kn * wn * nz + kt * tz)
    b0 = hh * (ax + w00 * gx + w01 * gy + w02 * gz)
    b1 = hh * (ay + w10 * gx + w11 * gy + w12 * gz)
    b2 = hh * (az + w20 * gx + w21 * gy + w22 * gz)
    c00 = a11 * a22 - a12 * a21
    c01 = a12 * a20 - a10 * a22
    c02 = a10 * a21 - a11 * a20
    inv = 1.0 / (a00 * c00 + a01 * c01 + a02 * c02)
    dwx = (b0 * c00 + b1 * (a02 * a21 - a01 * a22) + b2 * (a01 * a12 - a02 * a11)) * inv
    dwy = (b0 * c01 + b1 * (a00 * a22 - a02 * a20) + b2 * (a02 * a10 - a00 * a12)) * inv
    dwz = (b0 * c02 + b1 * (a01 * a20 - a00 * a21) + b2 * (a00 * a11 - a01 * a10)) * inv
    dpx, dpy, dpz = hh * wx + half * dwx, hh * wy + half * dwy, hh * wz + half * dwz
    dwn = dwx * nx + dwy * ny + dwz * nz
    dpn = dpx * nx + dpy * ny + dpz * nz
    # the midpoint force F - (C dw + Kel dp) / 2
    fn_mid = fn - 0.5 * (cn * dwn + kn * dpn)
    ftx = -kt * zx - ct * tx - 0.5 * (ct * (dwx - dwn * nx) + kt * (dpx - dpn * nx))
    fty = -kt * zy - ct * ty - 0.5 * (ct * (dwy - dwn * ny) + kt * (dpy - dpn * ny))
    ftz = -kt * zz - ct * tz - 0.5 * (ct * (dwz - dwn * nz) + kt * (dpz - dpn * nz))
    e_start = 0.5 * kt * (zx * zx + zy * zy + zz * zz)
    if fn_mid > 0.0:
        # the limit: mu of the slider's speed over the last sub-step (mu_s from rest)
        sx, sy, sz = (
            st[row + FrictionState.SLIP_X],
            st[row + FrictionState.SLIP_Y],
            st[row + FrictionState.SLIP_Z],
        )
        mu = stribeck_scalar(
            math.sqrt(sx * sx + sy * sy + sz * sz), mu_static, mu_sliding, stribeck_speed
        )
        cap = mu * fn_mid
        ft2 = ftx * ftx + fty * fty + ftz * ftz
        if allow_split and st[row + FrictionState.MODE] == MODE_STICK:
            # the stick attempt's tangential force and limit, linear over the sub-step: their
            # margin g = |F_t| - mu F_n at its start (from the state), midpoint and end (the
            # square roots only where the midpoint or the end is beyond the limit)
            f0x, f0y, f0z = -kt * zx - ct * tx, -kt * zy - ct * ty, -kt * zz - ct * tz
            e1x, e1y, e1z = 2.0 * ftx - f0x, 2.0 * fty - f0y, 2.0 * ftz - f0z
            cap1 = mu * (2.0 * fn_mid - fn)
            e12 = e1x * e1x + e1y * e1y + e1z * e1z
            if ft2 > cap * cap or cap1 < 0.0 or e12 > cap1 * cap1:
                g0 = math.sqrt(f0x * f0x + f0y * f0y + f0z * f0z) - mu * fn
                g_mid = math.sqrt(ft2) - cap
                g1 = math.sqrt(e12) - cap1
                if g0 < 0.0 and (g1 > 0.0 or g_mid > 0.0):
                    theta = g0 / (g0 - g1) if g1 > 0.0 else 0.5 * g0 / (g0 - g_mid)
                    if SPLIT_MIN < theta < 1.0 - SPLIT_MIN:
                        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, theta
        if ft2 <= cap * cap:  # sticks over the sub-step
            umx, umy, umz = wx + 0.5 * dwx, wy + 0.5 * dwy, wz + 0.5 * dwz
            umn = umx * nx + umy * ny + umz * nz
            d_mid = depth - 0.5 * dpn
            tmx, tmy, tmz = umx - umn * nx, umy - umn * ny, umz - umn * nz
            law_mid, power = _law_and_damping_power(d_mid, -umn, par)
            diss = hh * (power + ct * (tmx * tmx + tmy * tmy + tmz * tmz))
            w[o], w[o + 1], w[o + 2] = wx + dwx, wy + dwy, wz + dwz
            dp[o] += dpx
            dp[o + 1] += dpy
            dp[o + 2] += dpz
            st[row + FrictionState.MODE] = MODE_STICK
            st[row + FrictionState.SLIP_X] = 0.0
            st[row + FrictionState.SLIP_Y] = 0.0
            st[row + FrictionState.SLIP_Z] = 0.0
            fx, fy, fz = fn_mid * nx + ftx, fn_mid * ny + fty, fn_mid * nz + ftz
            return fx, fy, fz, diss, law_mid, d_mid, 0.0
        # Slides: the friction force is the limit, along the pad's force, held over the
        # sub-step; the normal law stays implicit (the same midpoint rule without the pad's
        # spring and damper), and the limit follows its midpoint force.
        ux, uy, uz = ftx / math.sqrt(ft2), fty / math.sqrt(ft2), ftz / math.sqrt(ft2)
        hg = half * alpha
        a00 = 1.0 + hg * wnx * nx
        a01 = hg * wnx * ny
        a02 = hg * wnx * nz
        a10 = hg * wny * nx
        a11 = 1.0 + hg * wny * ny
        a12 = hg * wny * nz
        a20 = hg * wnz * nx
        a21 = hg * wnz * ny
        a22 = 1.0 + hg * wnz * nz
        c00 = a11 * a22 - a12 * a21
        c01 = a12 * a20 - a10 * a22
        c02 = a10 * a21 - a11 * a20
        inv = 1.0 / (a00 * c00 + a01 * c01 + a02 * c02)
        # the limit of the stick attempt's midpoint force first, then of the slide's own
        fn_ = fn_mid
        for _ in range(2):
            cap = mu * fn_
            ftx, fty, ftz = cap * ux, cap * uy, cap * uz
            gx = fn * nx + ftx - half * kn * wn * nx
            gy = fn * ny + fty - half * kn * wn * ny
            gz = fn * nz + ftz - half * kn * wn * nz
            b0 = hh * (ax + w00 * gx + w01 * gy + w02 * gz)
            b1 = hh * (ay + w10 * gx + w11 * gy + w12 * gz)
            b2 = hh * (az + w20 * gx + w21 * gy + w22 * gz)
            dwx = (b0 * c00 + b1 * (a02 * a21 - a01 * a22) + b2 * (a01 * a12 - a02 * a11)) * inv
            dwy = (b0 * c01 + b1 * (a00 * a22 - a02 * a20) + b2 * (a02 * a10 - a00 * a12)) * inv
            dwz = (b0 * c02 + b1 * (a01 * a20 - a00 * a21) + b2 * (a00 * a11 - a01 * a10)) * inv
            dpx, dpy, dpz = hh * wx + half * dwx, hh * wy + half * dwy, hh * wz + half * dwz
            dpn = dpx * nx + dpy * ny + dpz * nz
            fn_ = fn - 0.5 * (cn * (dwx * nx + dwy * ny + dwz * nz) + kn * dpn)
            if fn_ <= 0.0:
                break
        if fn_ > 0.0:
            fn_mid = fn_  # the motion above is that of fn_mid n + the limit (last pass)
            fn_mid = fn - 0.5 * (cn * (dwx * nx + dwy * ny + dwz * nz) + kn * dpn)
            mode = MODE_SLIP
        else:
            fn_mid = 0.0
            ftx = fty = ftz = 0.0
            mode = MODE_SLIP
    else:  # the ground never pulls: no force over this sub-step, the pad lets go
        fn_mid = 0.0
        ftx = fty = ftz = 0.0
        mode = MODE_SLIP
    mx, my, mz = fn_mid * nx + ftx, fn_mid * ny + fty, fn_mid * nz + ftz
    if fn_mid == 0.0:  # no force: the footpad's motion follows its free acceleration
        dwx, dwy, dwz = hh * ax, hh * ay, hh * az
        dpx, dpy, dpz = hh * wx + half * dwx, hh * wy + half * dwy, hh * wz + half * dwz
        dpn = dpx * nx + dpy * ny + dpz * nz
    umx, umy, umz = wx + 0.5 * dwx, wy + 0.5 * dwy, wz + 0.5 * dwz
    umn = umx * nx + umy * ny + umz * nz
    d_mid = depth - 0.5 * dpn
    # The slider: the pad's trial stretch (the anchor held) is z + P dp. Beyond the limit's
    # stretch cap / kt the slider follows the pad so that the spring holds the limit; within
    # it (the damper carried part of the force) the slider stays. It never moves back against
    # the pad's pull: that would hand the spring energy the footpad never gave it.
    ex, ey, ez = px + dpx, py + dpy, pz + dpz
    dpn_ = dpx * nx + dpy * ny + dpz * nz
    trx = zx + dpx - dpn_ * nx
    tr_y = zy + dpy - dpn_ * ny
    trz = zz + dpz - dpn_ * nz
    trial = math.sqrt(trx * trx + tr_y * tr_y + trz * trz)
    hold = math.sqrt(ftx * ftx + fty * fty + ftz * ftz) / kt
    if trial > hold:
        scale = hold / trial
        ax_, ay_, az_ = ex - scale * trx, ey - scale * tr_y, ez - scale * trz
    else:
        ax_, ay_, az_ = ex - trx, ey - tr_y, ez - trz
    # its speed (the tangential part of the anchor's move), for the next sub-step's mu
    vx, vy, vz = (
        (ax_ - st[row + FrictionState.ANCHOR_X]) / hh,
        (ay_ - st[row + FrictionState.ANCHOR_Y]) / hh,
        (az_ - st[row + FrictionState.ANCHOR_Z]) / hh,
    )
    vn = vx * nx + vy * ny + vz * nz
    (
        st[row + FrictionState.SLIP_X],
        st[row + FrictionState.SLIP_Y],
        st[row + FrictionState.SLIP_Z],
    ) = vx - vn * nx, vy - vn * ny, vz - vn * nz
    (
        st[row + FrictionState.ANCHOR_X],
        st[row + FrictionState.ANCHOR_Y],
        st[row + FrictionState.ANCHOR_Z],
    ) = ax_, ay_, az_
    st[row + FrictionState.MODE] = mode
    e_end = 0.5 * kt * min(trial, hold) ** 2
    # dissipated: the normal damping's, and the friction's work less the spring's gain
    dptx, dpty, dptz = dpx - dpn * nx, dpy - dpn * ny, dpz - dpn * nz
    law_mid, power = _law_and_damping_power(d_mid, -umn, par)
    diss = hh * power
    diss += -(ftx * dptx + fty * dpty + ftz * dptz) - (e_end - e_start)
    w[o], w[o + 1], w[o + 2] = wx + dwx, wy + dwy, wz + dwz
    dp[o] += dpx
    dp[o + 1] += dpy
    dp[o + 2] += dpz
    return mx, my, mz, diss, law_mid, d_mid, 0.0
