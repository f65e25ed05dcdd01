"""Whole-scenario tests of the contact dynamics engine against analytic anchors.

Modelling facts these tests rely on (see :mod:`uavland.simulation`):

* the contact force acts at the contact sphere's centre, so a sphere never rolls: friction
  decelerates its centre as it would a sliding block, and a ball on an incline slides or
  sticks like a block (a real ball would roll);
* the scheme is semi-implicit Euler on the Lie group (v += dt a, then q = q (+) dt v), first
  order, with each footpad's contact dynamics integrated on sub-steps of the step
  (uavland.contact_step) and the footpads' positions corrected to where that integration puts
  them;
* friction is elasto-plastic: a footpad under a load within mu_s F_n does not move at all.
"""

from __future__ import annotations

import dataclasses
import json
import math
import site
import sysconfig
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from uavland.absorber import AbsorberParams
from uavland.actuators import ServoParams
from uavland.constants import DEFAULT_DT as _DEFAULT_DT
from uavland.contact import ContactParams, FrictionParams, hertz_impact
from uavland.errors import (
    InitialPenetrationError,
    ParameterError,
    SimulationDiverged,
    StableStepWarning,
)
from uavland.gear import adapt, rest_on_terrain
from uavland.layout import CONTACT_OUT_WIDTH, LAYOUT_VERSION
from uavland.physics import Physics
from uavland.simulation import Simulation, State
from uavland.terrain import Flat, Slope, Step, Terrain
from uavland.trajectory import Trajectory
from uavland.vehicle.model import Footpad, Vehicle

G = 9.81  # [m/s^2], Physics' default
BALL_RADIUS = 0.05  # [m], tests/assets/ball.urdf
DEFAULT_DT = _DEFAULT_DT  # [s], Simulation's default
RNG_SEED = 20240613

# ---------------------------------------------------------------------------- tolerances
# Hertz impact (peak penetration, peak force, duration, restitution): 1e-3 relative, asked.
# At 200 steps per contact the scheme's errors are ~1e-5 (peak -7.6e-6, force -1.1e-5,
# duration -1.3e-5 against the exact coefficient 3.2180655 and -2.3e-5 against hertz_impact's
# 5-digit 3.2181, restitution -7.6e-7): the same figures for every (K, v0), since the impact
# is self-similar in units of its duration.
HERTZ_REL_TOL = 1e-3
# Steps per analytic contact duration. The duration comes from the sub-step interpolated zero
# crossings of the logged penetration: counting the logged contact flags instead is off by up
# to one step, 1/N (exactly -1e-3 at 1000 steps when touchdown falls on a sample), too coarse
# for 1e-3 even at 1000 steps; with the interpolation 200 steps are plenty.
HERTZ_STEPS_PER_CONTACT = 200
# Static penetration (m g / (n K))^(2/3): 1e-3 relative, asked; a settled state balances the
# forces exactly, so the penetration agrees to round-off (1e-12 seen).
STATIC_PENETRATION_REL_TOL = 1e-3
# Sum of the settled normal forces against m g: the damping term vanishes at rest (|v| <
# 1e-13 after 0.3 s), so the sum is exact to round-off of ~10 N (0 seen); 1e-9 relative.
WEIGHT_REL_TOL = 1e-9
# Sliding distance v0^2 / (2 mu g): 0.5 %, asked. The pad's elastic pre-slip before the slider
# moves is mu F_n / k_t = 6e-6 m here, and the last sub-steps of the stop add the rest.
SLIDING_REL_TOL = 5e-3
# A sliding footpad is stopped below this speed [m/s]: the stiction bound, 1 um/s.
STOPPED_MPS = 1e-6
# Acceleration down an incline beyond the stick angle, g (sin a - mu_m cos a), and without
# friction g sin a: 0.5 %, asked (the friction is the slider's Stribeck force at the sliding
# speed; 1e-5 seen).
INCLINE_ACCELERATION_REL_TOL = 5e-3
# A footpad at rest on an incline within its friction cone: no motion, below 1 um/s, asked;
# from a resting state (the pad's spring already holding the pull) its speed is at round-off.
AT_REST_MPS = 1e-6
# The paper's UAV at rest for 5 s from a settled state: footpads move less than 5 um and the
# base height changes less than 1 um between 2 s and 5 s (asked).
REST_FOOTPAD_M = 5e-6
REST_HEIGHT_M = 1e-6
# Free flight of a rigid vehicle: the exact discrete solution, 1e-9 m asked; the positions are
# sums of up to 1000 terms of O(1e-4 m), round-off ~1e-14 m (7e-15 seen).
FREE_FLIGHT_TOL_M = 1e-9
# Momentum in flight (gravity 0, internal absorber and servo forces): conserved in continuous
# time, not by the discrete scheme: the velocity update uses M(q_n) and the configuration
# update changes the joints, so each step errs by O(dt^2) and the drift after a fixed time is
# O(dt). Seen after 0.2 s at dt = 2e-4: 6.3e-5 (linear) and 4.0e-5 (angular) of |p| and |L|,
# halving with dt (ratios 2.000 and 2.000). The bound is 3x that; the halving is asserted too.
MOMENTUM_REL_TOL = 2e-4
MOMENTUM_ORDER_RANGE = (1.6, 2.4)  # drift(dt) / drift(dt / 2) of a first-order drift
# Undamped bouncing ball. The contact phase is integrated on sub-steps and conserves energy to
# ~1e-6 of it; the flights are semi-implicit Euler, whose conserved (shadow) energy is
# E - (dt / 2) m g v_z. Entering a contact at v_z = -v and leaving it at +v therefore costs
# the apex energy dt m g v per bounce: a first-order error of the flight, 2 g dt / v of the
# bounce's energy (1e-3 at dt = 5e-5 and 1 m/s). Seen: loss / (dt m g v) = 0.990-0.999 over
# ten bounces at dt = 1e-4, 5e-5 and 2.5e-5 (the rest is the contact's own error, which
# does not scale with dt); asked within 2 %.
BOUNCE_LOSS_REL_TOL = 2e-2
# In a flight the shadow energy is constant to round-off of ~1e-15 J; 1e-12 relative.
SHADOW_REL_TOL = 1e-12
# "Never grows": the energy of the paper's vehicle (~130 J) minus the servos' work, sampled
# at every step of a damped landing, may rise only by what semi-implicit Euler's energy
# oscillation, (dt / 2) F v, lends and takes back where the velocity reverses: 1.7e-5 J seen
# (locked motors, at 0.122 s, 1.3e-7 of it) and 2e-9 J (servos) at dt = 1e-4; below 1e-11 J
# at dt / 2. Bound 1e-6 of the energy: ten times what is seen, and far below any energy a
# wrongly booked contact or friction step would create (a slider moving back against its
# spring gave 0.8 J in one step).
ENERGY_RISE_REL_TOL = 1e-6
# Each step's dissipation is a loss, up to the one-step lag of the absorbers' booking (their
# damping force at the step's start times the stroke rate at its end, the work the scheme
# really does): where an unloaded absorber's rate reverses within a step the product is
# negative, -2.8e-5 J seen once (servos, in the rebound's flight at 0.081 s, dt = 1e-4). The
# same bound as above.
# energy_balance_error of the paper's vehicle dropped 2 cm at 1 m/s onto flat ground, 0.6 s at
# the default dt = 1e-4, relative to the initial mechanical energy (132.5 J): 9.9e-4 (servos)
# and 1.2e-3 (locked) seen, 0.8 % and 0.7 % of the 16-23 J dissipated. It is the integrator's
# first-order energy error (the flights' and the absorbers' semi-implicit Euler; the contacts'
# sub-steps are second order) and shrinks with dt (5.5e-4 and 6.5e-4 at dt / 2, 3.2e-4 and
# 3.7e-4 at dt / 4: python benchmarks/bench_dt.py). Bound: 5e-3.
ENERGY_BALANCE_REL_TOL = 5e-3
# Observed order of convergence in dt, asked; the error of a first-order scheme.
ORDER_RANGE = (0.8, 1.3)
# Settled quadruped: the normal forces against m g once every velocity stayed below 1e-3 for
# 0.1 s (settle=True); the remaining damping force is D |v| < 1.5 N at worst, but the decay
# is exponential and 7e-10 relative is seen at the stop. Bound 1e-6.
QUADRUPED_WEIGHT_REL_TOL = 1e-6
# Chatter detector: fraction of the last 100 steps in which a loaded footpad's friction force
# reverses. A period-2 cycle reverses at every step (1.0 seen at the default dt); a resting or
# sliding footpad never does (0.0 seen at dt = 1e-4). Forces below FORCE_ROUNDOFF_N count as
# unloaded (round-off at rest, ~1e-14 N seen).
CHATTER_FRACTION_MAX = 0.1
FORCE_ROUNDOFF_N = 1e-6

NO_HUMP = FrictionParams(mu_s=0.6, mu_m=0.6)
STRIBECK = FrictionParams(mu_s=0.8, mu_m=0.6, v_m=0.1)


# ---------------------------------------------------------------------------- helpers
def _quiet_sim(vehicle: Vehicle, terrain: Terrain, physics: Physics, dt: float) -> Simulation:
    """A Simulation that must not warn about its step."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", StableStepWarning)
        return Simulation(vehicle, terrain, physics, dt=dt)


def _ball_state(z: float, v: tuple[float, ...] = (0.0,) * 6) -> tuple[np.ndarray, np.ndarray]:
    q = np.array([0.0, 0.0, z, 0.0, 0.0, 0.0, 1.0])
    return q, np.array(v, dtype=float)


def _zero_crossing(t: np.ndarray, d: np.ndarray, i: int) -> float:
    """Time where d crosses zero between samples i and i + 1 (linear interpolation)."""
    return float(t[i] + d[i] / (d[i] - d[i + 1]) * (t[i + 1] - t[i]))


def _touchdown(vehicle: Vehicle, terrain: Terrain | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The paper's vehicle adapted to the terrain: (configuration at touchdown, targets)."""
    terrain = Flat() if terrain is None else terrain
    touchdown = adapt(vehicle, terrain)
    return touchdown.configuration(vehicle), touchdown.motor_targets(vehicle)


# ---------------------------------------------------------------------------- Hertz impact
HERTZ_CASES = [
    pytest.param(1.0e6, 1.0, id="K=1e6-v=1"),
    pytest.param(2.0e7, 0.5, id="K=2e7-v=0.5"),
    pytest.param(2.0e7, 2.0, id="K=2e7-v=2"),
]
# Exact coefficient of the Hertz contact duration (the 3.2181 of hertz_impact, unrounded).
HERTZ_DURATION_COEFFICIENT = (
    2.0 * 1.25**0.4 * math.gamma(0.4) * math.gamma(0.5) / (2.5 * math.gamma(0.9))
)


@pytest.mark.parametrize(("stiffness", "speed"), HERTZ_CASES)
def test_hertz_impact(ball: Vehicle, stiffness: float, speed: float) -> None:
    mass = ball.total_mass
    ref = hertz_impact(mass, speed, stiffness)
    duration = HERTZ_DURATION_COEFFICIENT * (mass**2 / (stiffness**2 * speed)) ** 0.2
    dt = ref["duration"] / HERTZ_STEPS_PER_CONTACT
    physics = Physics(gravity=0.0, contact=ContactParams(stiffness=stiffness, damping=0.0))
    sim = _quiet_sim(ball, Flat(), physics, dt)
    gap = 0.37 * speed * dt  # just above the ground, touching within the first step
    state = _ball_state(BALL_RADIUS + gap, (0.0, 0.0, -speed, 0.0, 0.0, 0.0))
    traj = sim.run(state, 1.5 * duration, log_rate=1.0 / dt)
    assert len(traj) > 1.4 * HERTZ_STEPS_PER_CONTACT  # every step logged

    depth = traj.penetration[:, 0]
    inside = np.nonzero(depth > 0.0)[0]
    assert np.all(np.diff(inside) == 1)  # a single contact
    t_in = _zero_crossing(traj.time, depth, inside[0] - 1)
    t_out = _zero_crossing(traj.time, depth, inside[-1])
    rebound = traj.base_linear_velocity[-1, 2]

    assert depth.max() == pytest.approx(ref["peak_penetration"], rel=HERTZ_REL_TOL)
    assert traj.normal_force[:, 0].max() == pytest.approx(ref["peak_force"], rel=HERTZ_REL_TOL)
    assert t_out - t_in == pytest.approx(duration, rel=HERTZ_REL_TOL)
    assert t_out - t_in == pytest.approx(ref["duration"], rel=HERTZ_REL_TOL)
    assert rebound / speed == pytest.approx(1.0, abs=HERTZ_REL_TOL)
    assert traj.contact_active[:, 0].sum() == inside.size  # the flag agrees with the depth


# At the default step the contact of a 1 kg sphere (K = 2e7, 1.5 m/s) lasts 3.5 ms, 35 steps;
# its sub-steps and the touchdown located inside the step give the closed forms to 1e-3
# whatever the touchdown's phase within the step (seen: peak force <= 9.7e-4 at dt = 2e-4,
# smaller at 1e-4; the kernel keeps the peaks and the touchdown and lift-off times).
TOUCHDOWN_PHASES = [0.0, 0.25, 0.5, 0.75]


def _sphere(mass: float, radius: float = BALL_RADIUS) -> Vehicle:
    """A free sphere of the given mass with one contact sphere of its radius."""
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(joint, pin.Inertia.FromSphere(mass, radius), pin.SE3.Identity())
    frame = model.addFrame(pin.Frame("pad", joint, 0, pin.SE3.Identity(), pin.OP_FRAME))
    return Vehicle(model, name="sphere", footpads=[Footpad("pad", int(frame), radius, 1)])


def _impact(
    vehicle: Vehicle, contact: ContactParams, speed: float, phase: float, duration: float
) -> Trajectory:
    """The sphere arriving at `speed`, touching down `phase` of a default step into a step."""
    physics = Physics(gravity=0.0, contact=contact, friction=FrictionParams(mu_s=0.0, mu_m=0.0))
    sim = _quiet_sim(vehicle, Flat(), physics, DEFAULT_DT)
    gap = (1.0 + phase) * speed * DEFAULT_DT  # touchdown in the second step, at `phase`
    state = _ball_state(BALL_RADIUS + gap, (0.0, 0.0, -speed, 0.0, 0.0, 0.0))
    return sim.run(state, duration, log_rate=1.0 / DEFAULT_DT)


@pytest.mark.parametrize("phase", TOUCHDOWN_PHASES)
def test_hertz_impact_at_the_default_step(phase: float) -> None:
    mass, speed, stiffness = 1.0, 1.5, 2.0e7
    ref = hertz_impact(mass, speed, stiffness)
    duration = HERTZ_DURATION_COEFFICIENT * (mass**2 / (stiffness**2 * speed)) ** 0.2
    assert duration / DEFAULT_DT < 40  # few steps a contact: the sub-steps do the work
    traj = _impact(
        _sphere(mass), ContactParams(stiffness=stiffness, damping=0.0), speed, phase, 3 * duration
    )
    touchdown, liftoff = traj.touchdown_times[0], traj.liftoff_times[0]
    assert touchdown == pytest.approx((1.0 + phase) * DEFAULT_DT, rel=1e-9)
    assert traj.peak_normal_force[0] == pytest.approx(ref["peak_force"], rel=HERTZ_REL_TOL)
    assert traj.peak_penetration[0] == pytest.approx(ref["peak_penetration"], rel=HERTZ_REL_TOL)
    assert liftoff - touchdown == pytest.approx(duration, rel=HERTZ_REL_TOL)
    assert traj.base_linear_velocity[-1, 2] / speed == pytest.approx(1.0, abs=HERTZ_REL_TOL)


def _kelvin_voigt_impact(mass: float, stiffness: float, damping: float, speed: float) -> dict:
    """The same impact by scipy's Radau (rtol 1e-10): restitution and peak force."""
    from scipy.integrate import solve_ivp

    def law(depth: float, rate: float) -> float:
        return max(stiffness * max(depth, 0.0) ** 1.5 + damping * rate, 0.0)

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], -law(y[0], y[1]) / mass]  # depth and its rate

    def released(_t: float, y: np.ndarray) -> float:  # the law reaches 0 while rebounding
        return stiffness * max(y[0], 0.0) ** 1.5 + damping * y[1] if y[1] < 0.0 else 1.0

    released.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(
        rhs,
        (0.0, 0.1),
        [0.0, speed],
        method="Radau",
        rtol=1e-10,
        atol=1e-14,
        events=released,
        dense_output=True,
    )
    t = np.linspace(0.0, sol.t[-1], 20001)
    depth, rate = sol.sol(t)
    forces = [law(d, r) for d, r in zip(depth, rate, strict=True)]
    return {"restitution": -sol.y[1, -1] / speed, "peak_force": max(forces)}


# Kelvin-Voigt impact with the paper's K and D at 1.5 m/s, gravity off, against Radau: the
# restitution to 0.01 absolute and the peak force to 1 %, asked, for any touchdown phase.
# A 0.1 kg sphere is overdamped (D / m = 1.8e4 /s): its contact lasts ~0.1 ms, one step, all
# sub-steps (restitution 0.00555 against Radau's 0.00555); the 2 kg one rebounds (0.18478 and
# 0.18474 at phases 0 and 0.5 against 0.18443, converging at second order: 0.18451 at dt / 2).
# The peak is the jump D v at touchdown, 2643.00 N, kept by the kernel at the crossing.
KV_RESTITUTION_ABS_TOL = 0.01
KV_PEAK_REL_TOL = 0.01


@pytest.mark.parametrize("mass", [0.1, 2.0])
@pytest.mark.parametrize("phase", TOUCHDOWN_PHASES)
def test_damped_impact_matches_radau(mass: float, phase: float) -> None:
    contact = Physics.paper().contact
    speed = 1.5
    ref = _kelvin_voigt_impact(mass, contact.stiffness, contact.damping, speed)
    traj = _impact(_sphere(mass), contact, speed, phase, 0.02)
    rebound = traj.base_linear_velocity[-1, 2] / speed
    assert rebound == pytest.approx(ref["restitution"], abs=KV_RESTITUTION_ABS_TOL)
    assert traj.peak_normal_force[0] == pytest.approx(ref["peak_force"], rel=KV_PEAK_REL_TOL)
    assert 0.0 < ref["restitution"] < 1.0  # a real rebound, not a stop


# ---------------------------------------------------------------------------- static
@pytest.mark.parametrize("fixture", ["ball", "box4"])
def test_static_penetration_and_weight(request: pytest.FixtureRequest, fixture: str) -> None:
    vehicle: Vehicle = request.getfixturevalue(fixture)
    physics = Physics()  # damping on
    sim = _quiet_sim(vehicle, Flat(), physics, DEFAULT_DT)
    q = rest_on_terrain(vehicle, Flat())
    traj = sim.run((q, np.zeros(vehicle.nv)), 0.3)
    weight = vehicle.total_mass * G
    n = vehicle.n_footpads
    expected = (weight / (n * physics.contact.stiffness)) ** (2.0 / 3.0)
    assert np.max(np.abs(traj.v[-1])) < 1e-9  # settled
    np.testing.assert_allclose(traj.penetration[-1], expected, rtol=STATIC_PENETRATION_REL_TOL)
    assert traj.normal_force[-1].sum() == pytest.approx(weight, rel=WEIGHT_REL_TOL)


# ---------------------------------------------------------------------------- sliding
def _slide(ball: Vehicle, friction: FrictionParams, speed: float, heading_deg: float) -> float:
    dt = 1e-4
    sim = _quiet_sim(ball, Flat(), Physics(friction=friction), dt)
    h = math.radians(heading_deg)
    state = _ball_state(BALL_RADIUS, (speed * math.cos(h), speed * math.sin(h), 0, 0, 0, 0))
    duration = 1.3 * speed / (friction.mu_m * G)
    traj = sim.run(state, duration, log_rate=100.0)
    final = traj.base_linear_velocity[-1]
    assert np.linalg.norm(final) < STOPPED_MPS  # stopped
    assert np.all(traj.v[:, 3:] == 0.0)  # friction acts at the centre: the ball never spins
    moved = traj.base_position[-1, :2] - traj.base_position[0, :2]
    # straight along the initial heading
    assert abs(moved[0] * math.sin(h) - moved[1] * math.cos(h)) < 1e-9
    return float(np.linalg.norm(moved))


@pytest.mark.parametrize("heading_deg", [0.0, 135.0])
def test_sliding_distance_without_stribeck_hump(ball: Vehicle, heading_deg: float) -> None:
    speed = 2.0  # [m/s]
    distance = _slide(ball, NO_HUMP, speed, heading_deg)
    assert distance == pytest.approx(speed**2 / (2 * NO_HUMP.mu_m * G), rel=SLIDING_REL_TOL)


def test_sliding_distance_with_stribeck_hump(ball: Vehicle) -> None:
    speed = 2.0  # [m/s]
    distance = _slide(ball, STRIBECK, speed, 30.0)
    shortest = speed**2 / (2 * STRIBECK.mu_s * G)
    longest = speed**2 / (2 * STRIBECK.mu_m * G)
    assert shortest * (1 - SLIDING_REL_TOL) < distance < longest * (1 + SLIDING_REL_TOL)


# ---------------------------------------------------------------------------- step solid
# A step's riser and edge are contact surfaces (Terrain.sphere_contact). Frictionless and
# undamped, gravity off: a sphere thrown horizontally at the riser is the Hertz impact turned
# on its side (same closed forms, same 1e-3); one dropped on the edge line leaves with its
# energy (the edge pushes along the line through the centre, so no spin) and away from the
# raised side, and never reaches the lower tread.
STEP_SOLID_SPEED = 1.5  # [m/s]


def _step_solid_sim(vehicle: Vehicle, step: Step, dt: float = DEFAULT_DT) -> Simulation:
    physics = Physics(
        gravity=0.0,
        contact=ContactParams(stiffness=2.0e7, damping=0.0),
        friction=FrictionParams(mu_s=0.0, mu_m=0.0),
    )
    return _quiet_sim(vehicle, step, physics, dt)


@pytest.mark.parametrize("phase", TOUCHDOWN_PHASES)
def test_a_sphere_thrown_at_a_riser_is_a_hertz_impact(phase: float) -> None:
    vehicle = _sphere(1.0)
    gap = (1.0 + phase) * STEP_SOLID_SPEED * DEFAULT_DT
    step = Step(step_height=0.1, edge=BALL_RADIUS + gap)  # rises at +y, above the centre
    sim = _step_solid_sim(vehicle, step)
    z0 = BALL_RADIUS + 0.01  # 1 cm above the lower tread, 4 cm below the upper one
    q, v = _ball_state(z0, (0.0, STEP_SOLID_SPEED, 0.0, 0.0, 0.0, 0.0))
    traj = sim.run((q, v), 0.012, log_rate=1.0 / DEFAULT_DT)
    ref = hertz_impact(1.0, STEP_SOLID_SPEED, 2.0e7)
    assert traj.penetration[:, 0].max() == pytest.approx(ref["peak_penetration"], rel=HERTZ_REL_TOL)
    assert traj.peak_normal_force[0] == pytest.approx(ref["peak_force"], rel=HERTZ_REL_TOL)
    vel = traj.base_linear_velocity[-1]
    assert vel[1] / STEP_SOLID_SPEED == pytest.approx(-1.0, abs=HERTZ_REL_TOL)
    assert vel[0] == 0.0 and vel[2] == 0.0  # the riser's normal is horizontal
    assert np.all(traj.q[:, 2] == z0)


# The edge's normal turns with the sphere during the contact while a step holds it fixed: the
# energy error is first order in dt (measured: 0.015 % to 0.19 % at the default step, halving
# with dt), so the energy is checked to 0.5 % and the order of its error in ORDER_RANGE.
EDGE_ENERGY_REL_TOL = 5e-3


def _edge_bounce(offset: float, dt: float) -> Trajectory:
    step = Step(step_height=0.05)  # edge y = 0, rising at +y
    sim = _step_solid_sim(_sphere(1.0), step, dt)
    a = offset * BALL_RADIUS
    gap = 1.4 * STEP_SOLID_SPEED * DEFAULT_DT
    z0 = step.step_height + math.sqrt((BALL_RADIUS + gap) ** 2 - a * a)
    q, v = _ball_state(z0, (0.0, 0.0, -STEP_SOLID_SPEED, 0.0, 0.0, 0.0))
    q[1] = -a
    return sim.run((q, v), 0.012)


@pytest.mark.parametrize("offset", [0.2, 0.6, 0.9])  # of the radius, on the lower side
def test_a_sphere_dropped_on_a_step_edge_bounces_off_it(offset: float) -> None:
    losses = []
    for dt in (DEFAULT_DT, DEFAULT_DT / 2):
        traj = _edge_bounce(offset, dt)
        assert traj.penetration[:, 0].max() > 0.0  # it did touch
        vel = traj.base_linear_velocity[-1]
        energy = float(vel @ vel) / STEP_SOLID_SPEED**2
        assert energy == pytest.approx(1.0, rel=EDGE_ENERGY_REL_TOL)
        losses.append(1.0 - energy)
        assert vel[1] < 0.0  # away from the raised side
        assert np.all(traj.v[:, 3:] == 0.0)  # no spin
        assert traj.q[:, 2].min() > BALL_RADIUS  # never near the lower tread
    if offset > 0.5:  # a glancing touch (0.2 r) loses 0.015 % only: round-off blurs its order
        assert ORDER_RANGE[0] <= math.log2(losses[0] / losses[1]) <= ORDER_RANGE[1]


# ---------------------------------------------------------------------------- incline
def _incline(
    ball: Vehicle, angle_deg: float, friction: FrictionParams, duration: float
) -> Trajectory:
    """Ball released at rest, touching Slope(angle_deg) (rising towards +y), default step."""
    a = math.radians(angle_deg)
    sim = _quiet_sim(ball, Slope(angle_deg=angle_deg), Physics(friction=friction), DEFAULT_DT)
    traj = sim.run(_ball_state(BALL_RADIUS / math.cos(a)), duration, log_rate=1000.0)
    assert np.all(traj.v[:, 3:] == 0.0)  # no rolling: the contact force acts at the centre
    return traj


def _downhill(angle_deg: float) -> np.ndarray:
    a = math.radians(angle_deg)
    return np.array([0.0, -math.cos(a), -math.sin(a)])


@pytest.mark.parametrize("angle_deg", [10.0, 20.0, 30.0])
def test_incline_within_the_friction_cone_holds(ball: Vehicle, angle_deg: float) -> None:
    # tan a < mu_s: the pad's spring holds the pull. Settled into the contact (0.2 s), the
    # ball then stays put for 2 s: no creep at all.
    assert math.tan(math.radians(angle_deg)) < STRIBECK.mu_s
    a = math.radians(angle_deg)
    sim = _quiet_sim(ball, Slope(angle_deg=angle_deg), Physics(friction=STRIBECK), DEFAULT_DT)
    settled = sim.run(_ball_state(BALL_RADIUS / math.cos(a)), 0.2)
    assert np.all(settled.contact[-1, :, -1] == 0.0)  # sticking
    traj = sim.run(settled.state(-1), 2.0, log_rate=100.0)
    speed = np.linalg.norm(traj.base_linear_velocity, axis=1)
    assert np.max(speed) < AT_REST_MPS
    moved = np.abs((traj.base_position - traj.base_position[0]) @ _downhill(angle_deg))
    assert np.max(moved) < AT_REST_MPS * traj.time[-1]
    # what holds it is friction within the cone: |F_t| = m g sin a < mu_s F_n
    ft = np.linalg.norm(traj.friction_force[-1, 0])
    assert ft == pytest.approx(ball.total_mass * G * math.sin(a), rel=1e-9)


@pytest.mark.parametrize(
    ("angle_deg", "friction"),
    [
        pytest.param(40.0, STRIBECK, id="40-deg-stribeck"),
        pytest.param(45.0, STRIBECK, id="45-deg-stribeck"),
        pytest.param(10.0, FrictionParams(mu_s=0.15, mu_m=0.1), id="10-deg-mu-below-tan"),
        pytest.param(10.0, FrictionParams(mu_s=0.0, mu_m=0.0), id="10-deg-frictionless"),
    ],
)
def test_incline_beyond_the_cone_slides_at_the_kinetic_friction(
    ball: Vehicle, angle_deg: float, friction: FrictionParams
) -> None:
    a = math.radians(angle_deg)
    assert math.tan(a) > friction.mu_s
    expected = G * (math.sin(a) - friction.mu_m * math.cos(a))
    traj = _incline(ball, angle_deg, friction, max(0.6, 1.2 / expected))  # to over 0.6 m/s
    speed = traj.base_linear_velocity @ _downhill(angle_deg)
    fast = speed > 0.5  # well beyond v_m: mu = mu_m
    assert fast.sum() > 100
    acceleration = np.polyfit(traj.time[fast], speed[fast], 1)[0]
    assert acceleration == pytest.approx(expected, rel=INCLINE_ACCELERATION_REL_TOL)


def test_the_paper_uav_at_rest_does_not_move(paper_vehicle: Vehicle) -> None:
    q, targets = _touchdown(paper_vehicle)
    sim = Simulation(paper_vehicle, Flat(), Physics.paper(), targets=targets)
    q[2] += 0.002  # [m]: let it settle onto its footpads first
    settled = sim.run((q, np.zeros(paper_vehicle.nv)), 1.0)
    traj = sim.run(settled.state(-1), 5.0, log_rate=100.0)
    feet = traj.footpad_positions
    assert np.max(np.linalg.norm(feet - feet[0], axis=2)) < REST_FOOTPAD_M
    height = traj.base_position[:, 2]
    later = traj.time >= traj.time[0] + 2.0
    assert np.ptp(height[later]) < REST_HEIGHT_M
    # continuing from a stored state: the rest state needs no settling, and the steady figures
    # do not depend on how long the run is
    assert np.ptp(height) < REST_HEIGHT_M


# ---------------------------------------------------------------------------- free flight
def _free_fall(vehicle: Vehicle, physics: Physics, base_quaternion: np.ndarray) -> float:
    """Largest deviation of the base from semi-implicit Euler's exact free fall [m]."""
    dt, n, z0, vz0 = DEFAULT_DT, 1000, 5.0, -1.5  # [s], steps, [m], [m/s]
    q = vehicle.nominal_configuration()
    q[2] = z0
    q[3:7] = base_quaternion
    rotation = pin.Quaternion(base_quaternion).toRotationMatrix()
    v = np.zeros(vehicle.nv)
    v[:3] = rotation.T @ np.array([0.0, 0.0, vz0])  # Pinocchio's v is in the base frame
    sim = _quiet_sim(vehicle, Flat(), physics, dt)
    traj = sim.run((q, v), n * dt, log_rate=1.0 / dt)
    k = np.arange(len(traj))
    exact = np.zeros((k.size, 3))
    exact[:, 2] = z0 + vz0 * k * dt - G * dt**2 * k * (k + 1) / 2.0
    assert np.all(traj.penetration < -1.0)  # far from the ground
    return float(np.max(np.abs(traj.base_position - exact)))


ORIENTATIONS = [
    pytest.param(np.array([0.0, 0.0, 0.0, 1.0]), id="level"),
    pytest.param(
        np.array([0.1, -0.2, 0.3, 0.9]) / np.linalg.norm([0.1, -0.2, 0.3, 0.9]), id="tilted"
    ),
]


@pytest.mark.parametrize("quaternion", ORIENTATIONS)
def test_free_flight_is_the_exact_discrete_free_fall(
    paper_vehicle: Vehicle, quaternion: np.ndarray
) -> None:
    # Zero joint velocities, joints at the servo targets (servo torque 0, servo damping on).
    # Without absorber preload the nominal pose is an equilibrium of every internal force, so
    # the vehicle falls as a rigid body.
    physics = Physics(absorber=AbsorberParams(preload=0.0))
    assert _free_fall(paper_vehicle, physics, quaternion) < FREE_FLIGHT_TOL_M


def test_free_flight_with_default_physics_is_the_exact_discrete_free_fall(
    paper_vehicle: Vehicle,
) -> None:
    assert _free_fall(paper_vehicle, Physics(), ORIENTATIONS[0].values[0]) < FREE_FLIGHT_TOL_M


def _momentum_drift(vehicle: Vehicle, dt: float) -> tuple[float, float, Trajectory]:
    physics = Physics(gravity=0.0)  # absorbers and servos active
    sim = _quiet_sim(vehicle, Flat(), physics, dt)
    q = vehicle.nominal_configuration()
    q[2] = 5.0
    v = np.random.default_rng(RNG_SEED).normal(size=vehicle.nv) * 0.5
    traj = sim.run((q, v), 0.2, log_rate=1000.0)
    model = sim.model
    data = model.createData()
    h = []
    for qi, vi in zip(traj.q, traj.v, strict=True):
        pin.computeCentroidalMomentum(model, data, qi, vi)  # about the CoM, world axes
        h.append(np.concatenate([data.hg.linear, data.hg.angular]))
    h = np.array(h)
    drift = np.abs(h - h[0])
    linear = float(drift[:, :3].max() / np.linalg.norm(h[0, :3]))
    angular = float(drift[:, 3:].max() / np.linalg.norm(h[0, 3:]))
    # the linear momentum is m times the velocity of the centre of mass
    pin.centerOfMass(model, data, traj.q[-1], traj.v[-1])
    com_velocity = np.asarray(data.vcom[0])
    np.testing.assert_allclose(h[-1, :3], vehicle.total_mass * com_velocity, rtol=1e-12)
    return linear, angular, traj


def test_momentum_is_conserved_in_flight(paper_vehicle: Vehicle) -> None:
    linear, angular, traj = _momentum_drift(paper_vehicle, DEFAULT_DT)
    assert linear < MOMENTUM_REL_TOL
    assert angular < MOMENTUM_REL_TOL
    # the internal forces really act
    assert abs(traj.servo_work[-1]) > 1e-3
    assert np.ptp(traj.stroke) > 1e-6
    # and the drift is the integrator's: first order in dt
    linear_half, angular_half, _ = _momentum_drift(paper_vehicle, DEFAULT_DT / 2)
    lo, hi = MOMENTUM_ORDER_RANGE
    assert lo < linear / linear_half < hi
    assert lo < angular / angular_half < hi


# ---------------------------------------------------------------------------- energy
def _undamped_bounces(ball: Vehicle, dt: float) -> Trajectory:
    """Ten bounces of the ball dropped from 5 cm, no damping (hundreds of steps a contact)."""
    drop = 0.05  # [m]
    stiffness = 1.0e6  # [N/m^1.5]: soft, so each contact spans hundreds of steps
    physics = Physics(contact=ContactParams(stiffness=stiffness, damping=0.0))
    sim = _quiet_sim(ball, Flat(), physics, dt)
    impact = math.sqrt(2 * G * drop)
    period = 2 * impact / G + hertz_impact(ball.total_mass, impact, stiffness)["duration"]
    return sim.run(_ball_state(BALL_RADIUS + drop), 10.5 * period, log_rate=1.0 / dt)


@pytest.mark.parametrize("dt", [DEFAULT_DT, DEFAULT_DT / 2])
def test_undamped_bounces_lose_only_the_flights_first_order_energy(
    ball: Vehicle, dt: float
) -> None:
    traj = _undamped_bounces(ball, dt)
    mass = ball.total_mass
    energy = traj.total_energy
    vz = traj.v[:, 2]
    apex = np.nonzero((vz[:-1] > 0.0) & (vz[1:] <= 0.0))[0]
    assert apex.size >= 10  # ten bounces
    apex_energy = np.concatenate([[energy[0]], energy[apex]])
    # each bounce: dt m g v, v the impact speed from the apex before it
    impact = np.sqrt(2.0 * (apex_energy[:-1] - mass * G * BALL_RADIUS) / mass)
    loss = -np.diff(apex_energy)
    np.testing.assert_allclose(loss, dt * mass * G * impact, rtol=BOUNCE_LOSS_REL_TOL)
    # in each flight the shadow energy E - (dt / 2) m g v_z is constant
    flight = traj.normal_force[:, 0] == 0.0
    shadow = energy - 0.5 * dt * mass * G * vz
    starts = np.nonzero(flight[1:] & ~flight[:-1])[0] + 2  # a step inside each later flight
    for a in starts:
        b = a
        while b + 1 < flight.size and flight[b + 1]:
            b += 1
        segment = shadow[a : b + 1]
        assert np.ptp(segment) <= SHADOW_REL_TOL * energy[0]
    # no dissipation is booked
    assert np.all(traj.dissipated_energy == 0.0)


SERVO_MODES = [pytest.param("servo", id="servos"), pytest.param("locked", id="locked")]


def _paper_drop(
    vehicle: Vehicle, mode: str, dt: float, log_rate: float | None = None
) -> Trajectory:
    """The paper's vehicle dropped from 2 cm at 1 m/s onto flat ground, damping on, 0.6 s."""
    q, targets = _touchdown(vehicle)
    q[2] += 0.02
    v = np.zeros(vehicle.nv)
    v[2] = -1.0
    physics = Physics(servo=ServoParams(mode=mode))  # type: ignore[arg-type]
    with warnings.catch_warnings():
        warnings.simplefilter("error", StableStepWarning)
        sim = Simulation(vehicle, Flat(), physics, dt=dt, targets=targets)
    return sim.run((q, v), 0.6, log_rate=log_rate)


@pytest.mark.parametrize("mode", SERVO_MODES)
def test_damped_landing_never_gains_energy(paper_vehicle: Vehicle, mode: str) -> None:
    traj = _paper_drop(paper_vehicle, mode, DEFAULT_DT, log_rate=1.0 / DEFAULT_DT)
    assert traj.dissipated_energy[-1] > 10.0  # [J]: the landing really dissipates
    # every step's dissipation is a loss
    assert np.min(np.diff(traj.dissipated_energy)) >= -ENERGY_RISE_REL_TOL * traj.total_energy[0]
    # The servos are PD springs whose stored energy is not in total_energy: with them, the
    # mechanical energy minus the servos' work is what may not grow.
    budget = traj.total_energy - traj.servo_work
    assert np.max(np.diff(budget)) <= ENERGY_RISE_REL_TOL * budget[0]
    if mode == "locked":
        assert np.all(traj.servo_work == 0.0)


@pytest.mark.parametrize("mode", SERVO_MODES)
def test_energy_balance_error_is_small_and_first_order(paper_vehicle: Vehicle, mode: str) -> None:
    coarse = _paper_drop(paper_vehicle, mode, DEFAULT_DT)
    fine = _paper_drop(paper_vehicle, mode, DEFAULT_DT / 2)
    e0 = coarse.total_energy[0]
    err_coarse = np.max(np.abs(coarse.energy_balance_error))
    err_fine = np.max(np.abs(fine.energy_balance_error))
    assert err_coarse <= ENERGY_BALANCE_REL_TOL * e0
    assert err_fine < 0.75 * err_coarse  # shrinks with dt
    assert coarse.energy_balance_error[0] == 0.0


# ---------------------------------------------------------------------------- convergence
def _ball_position(
    ball: Vehicle, physics: Physics, z0: float, vx: float, duration: float
) -> Callable[[float], np.ndarray]:
    def run(dt: float) -> np.ndarray:
        sim = _quiet_sim(ball, Flat(), physics, dt)
        traj = sim.run(_ball_state(z0, (vx, 0, 0, 0, 0, 0)), duration, log_rate=10.0)
        assert traj.time[-1] == pytest.approx(duration, abs=1e-12)
        return traj.base_position[-1]

    return run


CONVERGENCE = [
    # free fall far above the ground: compared with the exact continuous solution
    pytest.param("free-fall", id="free-fall"),
    # a bounce (5 cm drop, sliding at 2 m/s, fast enough to slide through the whole contact),
    # position after the rebound at 0.16 s
    pytest.param("hertz-undamped", id="hertz-undamped-bounce"),
    pytest.param("hunt-crossley", id="hunt-crossley-bounce"),
]
BOUNCE_CONTACTS = {
    "hertz-undamped": ContactParams(stiffness=1.0e6, damping=0.0),
    "hunt-crossley": ContactParams(stiffness=1.0e6, law="hunt-crossley", hc_damping=0.5),
}


@pytest.mark.parametrize("scenario", CONVERGENCE)
def test_first_order_convergence_in_dt(ball: Vehicle, scenario: str) -> None:
    duration = 0.16  # [s]
    dts = [2e-4, 1e-4, 5e-5]
    if scenario == "free-fall":
        z0 = 10.0
        run = _ball_position(ball, Physics(), z0, 0.0, duration)
        reference = np.array([0.0, 0.0, z0 - 0.5 * G * duration**2])
    else:
        physics = Physics(contact=BOUNCE_CONTACTS[scenario])
        run = _ball_position(ball, physics, BALL_RADIUS + 0.05, 2.0, duration)
        reference = run(dts[0] / 64)
    errors = np.array([np.linalg.norm(run(dt) - reference) for dt in dts])
    orders = np.log2(errors[:-1] / errors[1:])
    lo, hi = ORDER_RANGE
    assert np.all((orders > lo) & (orders < hi)), f"errors {errors}, orders {orders}"


# A bounce whose friction sticks (sliding at 0.3 m/s, stopped within the contact): where the
# stick-slip transitions fall within a step makes the horizontal error erratic (x errors of
# -8.7e-7 and +3.6e-6 m at dt = 1e-4 and 5e-5 with Hertz's law, -4.2e-6 and +7.6e-7 m with
# Hunt-Crossley's: both signs), so the order is not asserted; the whole error, mostly the
# bounce's first-order vertical one (1.9e-5 and 2.1e-5 m at 1e-4, halving at 5e-5), is below
# 3e-5 m (0.1 % of the 3 cm travelled) at the default step and its half, against dt / 32.
STICKING_BOUNCE_TOL_M = 3e-5


@pytest.mark.parametrize("scenario", ["hertz-undamped", "hunt-crossley"])
def test_a_sticking_bounce_converges(ball: Vehicle, scenario: str) -> None:
    physics = Physics(contact=BOUNCE_CONTACTS[scenario])
    run = _ball_position(ball, physics, BALL_RADIUS + 0.05, 0.3, 0.16)
    reference = run(DEFAULT_DT / 32)
    for dt in (DEFAULT_DT, DEFAULT_DT / 2):
        assert np.linalg.norm(run(dt) - reference) < STICKING_BOUNCE_TOL_M


# A footpad that starts to slide inside a sub-step slides from where its tangential force
# reaches the limit (contact_step.SPLIT_MIN: the sub-step is taken in two), not from the next
# sub-step's start. Then the settled steps' sub-step length no longer decides the friction:
# the step drop's largest roll and rebound speed at the default dt with settled sub-steps 8
# times finer move by 8.6e-6 deg and 6e-7 m/s (without the split: 4.5e-3 deg and 2.5e-4 m/s,
# a first-order error in the sub-step). 1e-4 deg and 1e-5 m/s leave a margin of ten over the
# first and sit 25 to 45 times below the second.
SETTLED_ROLL_TOL_DEG = 1e-4
SETTLED_SPEED_TOL_MPS = 1e-5


def test_the_settled_sub_steps_do_not_decide_the_friction(
    paper_vehicle: Vehicle, monkeypatch: pytest.MonkeyPatch
) -> None:
    from uavland import contact_step
    from uavland.scenarios import drop_test

    def step_drop() -> tuple[float, float]:
        result = drop_test(
            paper_vehicle, Step(step_height=0.05), vz=1.5, duration=0.6, log_rate=2500.0
        )
        roll = float(np.max(np.abs(result.trajectory.roll_deg)))
        return roll, float(result.metrics["min_vertical_velocity_mps"])

    roll, speed = step_drop()
    monkeypatch.setattr(
        contact_step, "SETTLED_SUBSTEP_RATE", contact_step.SETTLED_SUBSTEP_RATE / 8.0
    )
    roll_fine, speed_fine = step_drop()
    assert roll > 0.2  # [deg]: the landing rolls (its largest roll comes at 0.32 s)
    assert abs(roll - roll_fine) < SETTLED_ROLL_TOL_DEG, (roll, roll_fine)
    assert abs(speed - speed_fine) < SETTLED_SPEED_TOL_MPS, (speed, speed_fine)


# ---------------------------------------------------------------------------- quadruped
SOLO_FEET = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
SOLO_FOOT_RADIUS = 0.016  # [m], about solo's foot
# example-robot-data's solo.srdf "straight_standing" pose
SOLO_STANDING = {"HFE": (0.8, 0.8, -0.8, -0.8), "KFE": (-1.6, -1.6, 1.6, 1.6)}


def _example_robot_data_urdf(relative: str) -> Path:
    """A URDF of example-robot-data, which installs no Python module (cmeel prefix only)."""
    roots = [sysconfig.get_paths()["purelib"], *site.getsitepackages()]
    for root in roots:
        path = Path(root) / "cmeel.prefix/share/example-robot-data/robots" / relative
        if path.is_file():
            return path
    pytest.skip(f"example-robot-data is not installed ({relative} not found)")


@pytest.fixture(scope="module")
def solo12_locked() -> Vehicle:
    """Solo12 with its 12 motor joints locked at the standing pose.

    A rigid robot with a free base and only its feet in contact: the joints are removed
    with pin.buildReducedModel (not held by servos, which from_urdf now gives them: see
    tests/integration/test_robots.py), so the test sees the contacts alone.
    """
    path = _example_robot_data_urdf("solo_description/robots/solo12.urdf")
    full = Vehicle.from_urdf(path, SOLO_FEET, SOLO_FOOT_RADIUS)
    model = full.model
    q = pin.neutral(model)
    for joint, angles in SOLO_STANDING.items():
        for leg, angle in zip(("FL", "FR", "HL", "HR"), angles, strict=True):
            q[model.joints[model.getJointId(f"{leg}_{joint}")].idx_q] = angle
    locked = [model.getJointId(name) for name in full.joint_names]
    reduced = pin.buildReducedModel(model, locked, q)
    footpads = [
        Footpad(name, int(reduced.getFrameId(name)), SOLO_FOOT_RADIUS, i + 1)
        for i, name in enumerate(SOLO_FEET)
    ]
    return Vehicle(reduced, name="solo12_locked", footpads=footpads)


def _drop_solo(vehicle: Vehicle, dt: float) -> Trajectory:
    q = rest_on_terrain(vehicle, Flat())
    q[2] += 0.02  # [m] drop
    sim = _quiet_sim(vehicle, Flat(), Physics(), dt)
    return sim.run((q, np.zeros(vehicle.nv)), 1.0, settle=True)


def test_quadruped_settles_on_its_weight(solo12_locked: Vehicle) -> None:
    traj = _drop_solo(solo12_locked, 5e-5)
    assert traj.meta["stop_reason"] == "settled"
    weight = solo12_locked.total_mass * G
    assert traj.normal_force[-1].sum() == pytest.approx(weight, rel=QUADRUPED_WEIGHT_REL_TOL)
    assert np.all(traj.normal_force[-1] > 0.2 * weight)  # on all four feet


def test_quadruped_settles_at_the_default_step(solo12_locked: Vehicle) -> None:
    traj = _drop_solo(solo12_locked, DEFAULT_DT)
    assert traj.meta["stop_reason"] == "settled"


# ---------------------------------------------------------------------------- chatter
def _chatter(traj: Trajectory, footpad: int = 0, last: int = 100) -> float:
    """Fraction of the last steps where the footpad's friction force reverses."""
    force = traj.friction_force[-last - 1 :, footpad]
    loaded = np.linalg.norm(force, axis=1) > FORCE_ROUNDOFF_N
    reversed_ = np.einsum("ij,ij->i", force[1:], force[:-1]) < 0.0
    both = loaded[1:] & loaded[:-1]
    return float(np.mean(reversed_ & both))


def _spinning_box(box4: Vehicle, dt: float) -> Trajectory:
    q = rest_on_terrain(box4, Flat())
    v = np.array([0.5, 0.3, 0.0, 0.0, 0.0, 1.0])  # sliding and spinning [m/s, rad/s]
    sim = _quiet_sim(box4, Flat(), Physics(), dt)
    return sim.run((q, v), 0.8, log_rate=1.0 / dt)


def _locked_paper(vehicle: Vehicle, dt: float) -> Trajectory:
    q, targets = _touchdown(vehicle)
    q[2] += 0.01
    physics = Physics(servo=ServoParams(mode="locked"))
    sim = Simulation(vehicle, Flat(), physics, dt=dt, targets=targets)
    return sim.run((q, np.zeros(vehicle.nv)), 1.5, log_rate=1.0 / dt)


CHATTER_CASES = [
    pytest.param("box4", _spinning_box, id="box4-spinning"),
    pytest.param("paper_vehicle", _locked_paper, id="paper-locked"),
]


@pytest.mark.parametrize(("fixture", "scenario"), CHATTER_CASES)
def test_resting_footpads_do_not_chatter_at_a_fine_step(
    request: pytest.FixtureRequest, fixture: str, scenario: Callable[..., Trajectory]
) -> None:
    traj = scenario(request.getfixturevalue(fixture), 1e-4)
    assert _chatter(traj) < CHATTER_FRACTION_MAX


@pytest.mark.parametrize(("fixture", "scenario"), CHATTER_CASES)
def test_resting_footpads_do_not_chatter_at_the_default_step(
    request: pytest.FixtureRequest, fixture: str, scenario: Callable[..., Trajectory]
) -> None:
    traj = scenario(request.getfixturevalue(fixture), DEFAULT_DT)
    assert _chatter(traj) < CHATTER_FRACTION_MAX


def test_spinning_box_comes_to_rest_at_a_fine_step(box4: Vehicle) -> None:
    traj = _spinning_box(box4, 1e-4)
    assert np.max(np.abs(traj.v[-100:])) < 1e-9


# ---------------------------------------------------------------------------- guards
NAN_COORDINATES = [
    pytest.param("q", 2, "q[2] (base z)", id="q-base-z"),
    pytest.param("q", 9, "q[9] (leg1_knee)", id="q-leg1-knee"),
    pytest.param("v", 4, "v[4] (base wy)", id="v-base-wy"),
    pytest.param("v", 8, "v[8] (leg1_knee)", id="v-leg1-knee"),
]


@pytest.fixture(scope="module")
def paper_sim(paper_vehicle: Vehicle) -> tuple[Simulation, np.ndarray]:
    q, targets = _touchdown(paper_vehicle)
    q[2] += 0.01
    return Simulation(paper_vehicle, Flat(), Physics(), targets=targets), q


def _nan_state(vehicle: Vehicle, q: np.ndarray, which: str, index: int) -> tuple:
    q = q.copy()
    v = np.zeros(vehicle.nv)
    (q if which == "q" else v)[index] = np.nan
    return q, v


@pytest.mark.parametrize(("which", "index", "name"), NAN_COORDINATES)
def test_nan_in_the_initial_state_is_refused_as_bad_input(
    paper_sim: tuple[Simulation, np.ndarray], which: str, index: int, name: str
) -> None:
    sim, q = paper_sim
    with pytest.raises(ParameterError, match=r"must be finite, got nan") as info:
        sim.run(_nan_state(sim.vehicle, q, which, index), 0.01)
    assert info.value.field == f"state.{which}"


@pytest.mark.parametrize(("which", "index", "name"), NAN_COORDINATES)
def test_nan_in_the_state_is_named(
    paper_sim: tuple[Simulation, np.ndarray], which: str, index: int, name: str
) -> None:
    sim, q = paper_sim
    with pytest.raises(ParameterError) as info:
        sim.run(_nan_state(sim.vehicle, q, which, index), 0.01)
    assert name in str(info.value)


def test_stop_callbacks_cannot_change_the_state(paper_sim: tuple[Simulation, np.ndarray]) -> None:
    sim, q = paper_sim
    state = (q, np.zeros(sim.vehicle.nv))

    def meddle(t: float, q: np.ndarray, v: np.ndarray) -> bool:
        try:
            v[2] = -5.0  # [m/s]
        except ValueError:  # read-only: fine
            pass
        return False

    plain = sim.run(state, 0.01)
    meddled = sim.run(state, 0.01, stop=meddle)
    np.testing.assert_array_equal(meddled.q, plain.q)


def test_a_contact_beyond_the_sub_steps_warns(paper_vehicle: Vehicle) -> None:
    _, targets = _touchdown(paper_vehicle)
    base = Physics().contact.stiffness
    # 1e4 times the default stiffness: the sub-steps still resolve it, no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error", StableStepWarning)
        Simulation(
            paper_vehicle,
            Flat(),
            Physics(contact=ContactParams(stiffness=base * 1e4)),
            targets=targets,
        )
    # 1e6 times: MAX_SUBSTEPS sub-steps would not, and the warning names the cause
    stiff = Physics(contact=ContactParams(stiffness=base * 1e6))
    with pytest.warns(StableStepWarning, match=r"\(contact \(sub-steps\)\)") as record:
        Simulation(paper_vehicle, Flat(), stiff, targets=targets)
    assert f"dt = {DEFAULT_DT:g} s exceeds" in str(record[0].message)


def test_a_stiff_absorber_stop_warns_then_diverges(paper_vehicle: Vehicle) -> None:
    q, targets = _touchdown(paper_vehicle)
    q[2] += 0.01
    base = Physics().absorber
    stiff = Physics(absorber=dataclasses.replace(base, stop_stiffness=base.stop_stiffness * 1e4))
    with pytest.warns(StableStepWarning, match="absorber end stop") as record:
        sim = Simulation(paper_vehicle, Flat(), stiff, targets=targets)
    assert f"dt = {DEFAULT_DT:g} s exceeds" in str(record[0].message)
    v = np.zeros(paper_vehicle.nv)
    v[2] = -1.0
    with pytest.raises(SimulationDiverged, match="runaway velocity|non-finite") as info:
        sim.run((q, v), 0.2)
    assert "diverged" in str(info.value)


def test_ten_times_the_step_warns(paper_vehicle: Vehicle) -> None:
    _, targets = _touchdown(paper_vehicle)
    coarse = 10 * DEFAULT_DT
    with pytest.warns(StableStepWarning, match=rf"dt = {coarse:g} s exceeds the estimated stable"):
        Simulation(paper_vehicle, Flat(), Physics(), dt=coarse, targets=targets)
    with warnings.catch_warnings():
        warnings.simplefilter("error", StableStepWarning)
        Simulation(paper_vehicle, Flat(), Physics(), dt=DEFAULT_DT, targets=targets)


TILTS = [(0.05, -0.05), (0.05, 0.05), (-0.05, 0.05), (-0.05, -0.05)]  # roll, pitch [rad]


@pytest.mark.parametrize(("roll", "pitch"), TILTS)
def test_footpad_inside_the_ground_is_named(
    paper_sim: tuple[Simulation, np.ndarray], roll: float, pitch: float
) -> None:
    sim, q = paper_sim
    q = q.copy()
    q[2] -= 0.01 + 0.005  # 5 mm below touchdown
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(roll, pitch, 0.0)).coeffs()
    depths = sim.contact_depths(q)
    deepest = sim.vehicle.footpads[int(np.argmax(depths))].name
    with pytest.raises(InitialPenetrationError) as info:
        sim.run((q, np.zeros(sim.vehicle.nv)), 0.01)
    message = str(info.value)
    assert isinstance(info.value, ParameterError) and info.value.field == "state"
    assert f"footpad {deepest} starts" in message and "inside the terrain" in message
    others = [f.name for f in sim.vehicle.footpads if f.name != deepest]
    assert not any(name in message for name in others)


# ---------------------------------------------------------------------------- trajectory
@pytest.fixture(scope="module")
def short_drop(paper_sim: tuple[Simulation, np.ndarray]) -> Trajectory:
    sim, q = paper_sim
    v = np.zeros(sim.vehicle.nv)
    v[2] = -0.5
    return sim.run((q, v), 0.05, log_rate=500.0)


def test_trajectory_npz_round_trip(short_drop: Trajectory, tmp_path: Path) -> None:
    path = short_drop.save(tmp_path / "sub" / "drop.npz")
    loaded = Trajectory.load(path)
    assert loaded.meta == short_drop.meta
    assert set(loaded._a) == set(short_drop._a)
    for key, array in short_drop._a.items():
        np.testing.assert_array_equal(getattr(loaded, key), array)
        assert getattr(loaded, key).dtype == array.dtype
    for derived in ("normal_force", "penetration", "stroke", "roll_deg", "energy_balance_error"):
        np.testing.assert_array_equal(getattr(loaded, derived), getattr(short_drop, derived))
    assert not loaded.q.flags.writeable
    with pytest.raises(ParameterError) as info:
        short_drop.save(tmp_path / "drop.txt")
    assert info.value.field == "path"
    with pytest.raises(ParameterError):
        Trajectory.load(tmp_path / "missing.npz")


def test_a_saved_trajectory_names_its_layout_version(
    short_drop: Trajectory, tmp_path: Path
) -> None:
    path = short_drop.save(tmp_path / "drop.npz")
    with np.load(path) as data:
        assert int(data["layout_version"]) == LAYOUT_VERSION
    assert "layout_version" not in Trajectory.load(path)._a  # not a logged array


def test_a_file_written_before_layout_versions_loads(
    short_drop: Trajectory, tmp_path: Path
) -> None:
    # What Trajectory.save wrote before the layout had a version: the arrays and the meta.
    path = tmp_path / "unversioned.npz"
    np.savez_compressed(path, meta=np.array(json.dumps(short_drop.meta)), **short_drop._a)
    loaded = Trajectory.load(path)
    assert loaded.meta == short_drop.meta
    for key, array in short_drop._a.items():
        np.testing.assert_array_equal(getattr(loaded, key), array)
    np.testing.assert_array_equal(loaded.normal_force, short_drop.normal_force)


@pytest.mark.parametrize("version", [LAYOUT_VERSION + 1, 0])
def test_a_file_of_an_unknown_layout_version_is_refused(
    short_drop: Trajectory, tmp_path: Path, version: int
) -> None:
    path = tmp_path / "future.npz"
    meta = np.array(json.dumps(short_drop.meta))
    np.savez_compressed(path, meta=meta, layout_version=np.array(version), **short_drop._a)
    with pytest.raises(ParameterError) as info:
        Trajectory.load(path)
    message = str(info.value)
    assert str(path) in message
    assert f"layout version {version}" in message
    assert f"reads layout version {LAYOUT_VERSION}" in message


def test_a_state_holds_read_only_copies(paper_sim: tuple[Simulation, np.ndarray]) -> None:
    sim, q = paper_sim
    q_list = [float(x) for x in q]
    v = np.zeros(sim.vehicle.nv, dtype=np.float32)
    state = State(0.0, q_list, v)  # type: ignore[arg-type]
    v[0] = 1.0
    assert state.v[0] == 0.0 and state.v.dtype == np.float64
    assert isinstance(state.q, np.ndarray) and state.q.tolist() == q_list
    for array in (state.q, state.v):
        assert not array.flags.writeable
    assert State(0.0, q, v).contact is None


def test_engine_arrays_are_the_callers_copies(paper_sim: tuple[Simulation, np.ndarray]) -> None:
    sim, _ = paper_sim
    engine = sim.engine_arrays()
    engine.work[:] = np.nan
    engine.reals[:] = np.nan
    again = sim.engine_arrays()
    assert not np.any(np.isnan(again.reals))
    assert not np.shares_memory(engine.work, again.work)
    assert again.contact_out.shape == (sim.n_contacts, CONTACT_OUT_WIDTH)


def test_trajectory_csv(short_drop: Trajectory, tmp_path: Path) -> None:
    path = short_drop.to_csv(tmp_path / "drop.csv")
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    nf, na = short_drop.normal_force.shape[1], short_drop.stroke.shape[1]
    assert header[:4] == ["time_s", "x_m", "y_m", "z_m"]
    assert len(header) == 6 + nf + na + 4
    assert [h for h in header if h.startswith("normal_force_")] == [
        f"normal_force_{i + 1}_n" for i in range(nf)
    ]
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    assert rows.shape == (len(short_drop), len(header))
    np.testing.assert_allclose(rows[:, 0], short_drop.time, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(rows[:, 3], short_drop.base_position[:, 2], rtol=1e-8)


# ---------------------------------------------------------------------- stops of the run
def _sideways_landing(vy: float, physics: Physics | None = None) -> tuple[Simulation, object]:
    """The paper's UAV from touchdown on flat ground at 1.5 m/s descent and vy [m/s]."""
    from uavland.landing import touchdown_state

    vehicle = Vehicle.paper()
    state, targets = touchdown_state(vehicle, Flat(), vz=1.5, vy=vy, start="touchdown")
    physics = physics if physics is not None else Physics.paper()
    return Simulation(vehicle, Flat(), physics, targets=targets), state


def test_stop_on_overturn_is_the_probe_at_every_sample() -> None:
    """The compiled overturn check sees what the probe sees at every logged sample: the same
    least distance, and the stop at the first sample below zero (mu_s = 5: the footpads grip
    and the UAV tips over at 4 m/s)."""
    from dataclasses import replace

    from uavland.landing import OverturnProbe

    gripping = replace(Physics.paper(), friction=FrictionParams(mu_s=5.0, mu_m=5.0))
    sim, state = _sideways_landing(4.0, gripping)
    full = sim.run(state, 2.0)
    probe = OverturnProbe.of(sim)
    d = np.array([probe.distance(full.q[i]) for i in range(len(full))])
    first = int(np.argmax(d < 0.0))
    assert d[first] < 0.0  # it does overturn
    stopped = sim.run(state, 2.0, stop_on_overturn=True)
    assert stopped.meta["stop_reason"] == "overturned"
    assert stopped.meta["overturn_time_s"] == full.time[first]
    assert len(stopped) == first + 1
    least = d[: first + 1].min()
    assert stopped.meta["min_stability_distance_m"] == pytest.approx(least, abs=1e-15)
    # a landing that stays up: the least distance over every sample, no overturn
    sim2, state2 = _sideways_landing(0.5)
    up = sim2.run(state2, 0.3, stop_on_overturn=True)
    probe2 = OverturnProbe.of(sim2)
    d2 = [probe2.distance(up.q[i]) for i in range(len(up))]
    assert up.meta["overturn_time_s"] is None and up.meta["stop_reason"] == "duration"
    assert up.meta["min_stability_distance_m"] == pytest.approx(min(d2), abs=1e-15)


def test_stop_every_asks_the_nth_samples(paper_sim: tuple[Simulation, np.ndarray]) -> None:
    sim, q = paper_sim
    asked: list[float] = []

    def stop(t: float, q_: np.ndarray, v_: np.ndarray) -> bool:
        asked.append(t)
        return False

    traj = sim.run((q, np.zeros(sim.model.nv)), 0.02, log_rate=1000.0, stop=stop, stop_every=5)
    assert asked == pytest.approx(list(traj.time[4:-1:5]), abs=1e-12)
    with pytest.raises(ParameterError, match="stop_every"):
        sim.run((q, np.zeros(sim.model.nv)), 0.01, stop=stop, stop_every=0)


def test_stop_on_overturn_needs_a_polygon(ball: Vehicle) -> None:
    sim = _quiet_sim(ball, Flat(), Physics(), DEFAULT_DT)
    with pytest.raises(ParameterError, match="three footpads"):
        sim.run(_ball_state(0.2), 0.01, stop_on_overturn=True)


def test_the_delassus_test_is_the_angle_rule() -> None:
    """kernel.moved: a joint or the base turned by more than the tolerance [rad]."""
    from uavland import kernel as engine

    r = np.random.default_rng(55)
    tol = 1e-3
    for _ in range(500):
        q = np.zeros(10)
        quat = r.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        ref = q.copy()
        ref[7:] += r.uniform(-2e-3, 2e-3, 3)
        axis = r.normal(size=3)
        half = 0.5 * r.uniform(0.0, 2e-3)
        turn = np.array([*(np.sin(half) * axis / np.linalg.norm(axis)), np.cos(half)])
        x1, y1, z1, w1 = turn
        x2, y2, z2, w2 = q[3:7]
        ref[3:7] = (  # turn * q (x y z w)
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        )
        expected = bool(np.max(np.abs(q[7:] - ref[7:])) > tol) or 2.0 * half > tol + 1e-9
        if abs(2.0 * half - tol) > 1e-9:  # away from the threshold's round-off
            assert engine.moved(q, ref, tol) == expected


def test_the_energies_and_the_centre_of_mass_are_derived_on_first_use(
    short_drop: Trajectory, paper_vehicle: Vehicle, tmp_path: Path
) -> None:
    """A trajectory derives its energies and centre of mass when first asked for; they are
    Pinocchio's, and pickling or saving one carries them."""
    import pickle

    model, data = paper_vehicle.model, paper_vehicle.model.createData()
    assert "com" in dir(short_drop)
    copy = pickle.loads(pickle.dumps(short_drop))
    for i in (0, len(short_drop) // 2, len(short_drop) - 1):
        q = short_drop.q[i]
        np.testing.assert_allclose(
            short_drop.com[i], pin.centerOfMass(model, data, q, False), rtol=0, atol=1e-15
        )
    np.testing.assert_array_equal(copy.com, short_drop.com)
    np.testing.assert_array_equal(copy.kinetic_energy, short_drop.kinetic_energy)
    loaded = Trajectory.load(short_drop.save(tmp_path / "drop.npz"))
    np.testing.assert_array_equal(loaded.potential_energy, short_drop.potential_energy)


@pytest.mark.parametrize("vy", [1.0, 4.5])  # stays up; overturns at 0.15 s (at 10 deg)
def test_periods_logged_compiled_equal_the_sample_by_sample_loop(vy: float) -> None:
    """Between a run's Python stops the compiled loop logs several samples in one call: the
    trajectory is the one a stop asked at every sample (which keeps the Python loop) gives,
    bit for bit, its overturn stop included."""
    from uavland.landing import touchdown_state

    vehicle = Vehicle.paper()
    terrain = Slope(angle_deg=10.0)
    state, targets = touchdown_state(vehicle, terrain, vz=1.5, vy=vy, start="touchdown")
    sim = Simulation(vehicle, terrain, Physics.paper(), targets=targets)
    every = sim.run(state, 0.6, stop=lambda t, q, v: False, stop_on_overturn=True)
    fast = sim.run(state, 0.6, stop_on_overturn=True)
    for name in ("time", "q", "v", "contact", "absorber", "energy", "contact_state"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(every, name), err_msg=name)
    for key in ("stop_reason", "min_stability_distance_m", "overturn_time_s", "steps"):
        assert fast.meta[key] == every.meta[key], key
