"""The compiled articulated-body algorithm (uavland.aba) against ``pin.aba``, which it replaces.

Checked on every model kind the simulation takes: the paper's UAV with its servos (armature
carries the implicit servo damping), with its motors locked (a reduced model), the conventional
gear, the test assets, example-robot-data's quadrupeds, and a synthetic tree holding every joint
type the kernel accepts (revolute and prismatic, about coordinate axes and unaligned ones, with
rotated joint placements). Then whole runs of both dynamics paths are compared.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from uavland import aba as compiled
from uavland import kernel
from uavland.actuators import ServoParams
from uavland.errors import ModelError, ParameterError, SimulationDiverged
from uavland.gear import adapt
from uavland.layout import ContactOut
from uavland.physics import Physics
from uavland.robots import quadruped_urdf
from uavland.scenarios import touchdown_state
from uavland.simulation import Simulation
from uavland.terrain import Flat, Slope, Step
from uavland.vehicle.model import Vehicle

N_STATES = 30
RNG_SEED = 7
# The two ABAs do the same O(n) passes in different frames (Pinocchio's local joint frames,
# uavland's world frame), so they differ by the roundoff of composing a dozen 6x6 operations
# on O(10) inertias and O(1) lever arms: 2e-13 of max |a| is seen; 1e-10 leaves a margin of
# several hundred and still catches any wrong term (a missing bias or armature term is O(1)).
ABA_REL_TOL = 1e-10
# Whole runs: the per-step difference above is amplified by the stiff contacts over thousands
# of steps; 1.5e-11 m/s is seen after a second of landing; 1e-8 bounds it with that margin.
# Both dynamics paths over a few steps from the same state: the same arithmetic in another
# order (Pinocchio's ABA against the compiled one, 2e-13 apart, and the Delassus matrix from
# computeMinverse against the compiled factorization's, 2e-14 apart), so round-off, which the
# stiff contact amplifies: 1.1e-9 m/s is seen on the slope; 1e-8 (m, rad, m/s, and relative
# for forces) leaves a margin of nine and stays four orders below what one changed decision
# of a step does (up to 1e-4: the test's docstring).
PATH_TOL = 1e-8
PATH_STATES = 40  # states along the landing
PATH_STEPS = 3  # steps from each


def _cases(name: str, request: pytest.FixtureRequest, assets: Path) -> Simulation:
    paper = request.getfixturevalue("paper_vehicle")
    if name == "paper_servo":
        return Simulation(paper, Flat(), Physics.paper())
    if name == "paper_locked":
        return Simulation(paper, Flat(), Physics(servo=ServoParams(mode="locked")))
    if name == "conventional":
        return Simulation(Vehicle.conventional(), Flat(), Physics.paper())
    if name == "quad_box":
        feet = ["foot_fl", "foot_fr", "foot_hl", "foot_hr"]
        return Simulation(Vehicle.from_urdf(assets / "quad_box.urdf", feet, 0.01), Flat())
    if name == "synthetic":
        vehicle = request.getfixturevalue("every_joint_vehicle")
        return Simulation(vehicle, Flat(), warn_stable_step=False)
    if name == "synthetic_3_feet":
        vehicle = request.getfixturevalue("every_joint_three_feet_vehicle")
        return Simulation(vehicle, Flat(), warn_stable_step=False)
    try:
        path, feet = quadruped_urdf(name)
    except ModelError as exc:
        pytest.skip(str(exc))
    return Simulation(Vehicle.from_urdf(path, feet, 0.02), Flat(), warn_stable_step=False)


@pytest.mark.parametrize(
    "name",
    ["paper_servo", "paper_locked", "conventional", "quad_box", "synthetic", "solo12", "anymal"],
)
def test_compiled_aba_equals_pinocchio(
    name: str, request: pytest.FixtureRequest, assets: Path
) -> None:
    sim = _cases(name, request, assets)
    model, data = sim.model, sim.data
    engine = sim.engine_arrays()
    if name == "paper_servo":
        assert np.max(model.armature) > 0.0  # the implicit servo damping is exercised
    rng = np.random.default_rng(RNG_SEED)
    pin.seed(RNG_SEED)  # randomConfiguration draws from Pinocchio's own generator
    a = np.zeros(model.nv)
    worst = 0.0
    for _ in range(N_STATES):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        v = rng.normal(size=model.nv) * 2.0
        tau = rng.normal(size=model.nv) * 20.0
        kernel.kinematics(q, v, *engine.arrays)
        compiled.aba_world(q, v, tau, a, *engine.arrays)
        ref = pin.aba(model, data, q, v, tau)
        worst = max(worst, float(np.max(np.abs(a - ref)) / max(1.0, np.max(np.abs(ref)))))
    assert worst < ABA_REL_TOL, f"max relative difference {worst:.3g}"


# The Delassus matrix from the articulated-body factorization against J M^-1 J^T from
# Pinocchio's computeMinverse: the same matrix by two factorizations, so round-off of a few
# dozen 6-vector updates on O(1) entries (2e-14 of max |W| is seen); 1e-10 keeps that margin
# and catches a wrong term (a missing joint row, root term or lever arm is O(0.1) of W).
DELASSUS_REL_TOL = 1e-10


@pytest.mark.parametrize(
    "name",
    [
        "paper_servo",
        "paper_locked",
        "conventional",
        "quad_box",
        "synthetic_3_feet",
        "solo12",
        "anymal",
    ],
)
def test_compiled_delassus_equals_j_minverse_jt(
    name: str, request: pytest.FixtureRequest, assets: Path
) -> None:
    """aba.delassus (every step, compiled) is the reference path's J computeMinverse J^T."""
    sim = _cases(name, request, assets)
    model = sim.model
    engine = sim.engine_arrays()
    reference = sim.engine_arrays()
    assert sim.n_contacts >= 2  # off-diagonal blocks are exercised
    rng = np.random.default_rng(RNG_SEED)
    pin.seed(RNG_SEED)
    a = np.zeros(model.nv)
    worst = 0.0
    for _ in range(N_STATES):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        v = rng.normal(size=model.nv)
        tau = rng.normal(size=model.nv)
        for arrays in (engine, reference):
            kernel.kinematics(q, v, *arrays.arrays)
        compiled.aba_world(q, v, tau, a, *engine.arrays)
        compiled.delassus(*engine.arrays)
        sim.refresh_effective_masses(q, engine=reference)
        w, ref = engine.contact_inverse_mass, reference.contact_inverse_mass
        assert np.array_equal(w, w.T)
        worst = max(worst, float(np.max(np.abs(w - ref)) / np.max(np.abs(ref))))
    assert worst < DELASSUS_REL_TOL, f"max relative difference {worst:.3g}"


def test_the_delassus_matrix_follows_the_configuration(paper_vehicle: Vehicle) -> None:
    """A step recomputes it once a joint turned past the tolerance, and not at rest.

    From a landing's state, one step of the compiled path leaves a matrix; with that state
    recorded as the matrix's, a joint turned by twice the tolerance makes a recomputation
    due, by half of it not; forgetting the matrix makes one due.
    """
    from uavland.simulation import DELASSUS_ANGLE_TOLERANCE_RAD as TOL

    state, targets = touchdown_state(paper_vehicle, Flat(), vz=1.5, vy=0.0, start="touchdown")
    sim = Simulation(paper_vehicle, Flat(), Physics.paper(), targets=targets)
    sim.run(state, sim.dt)
    first = sim.engine_arrays().contact_inverse_mass.copy()
    assert np.max(np.abs(first)) > 1.0  # near contact: computed (1 / kg)
    q = sim.to_model_q(state.q).copy()
    engine = sim.engine_arrays()
    ints, reals, work = engine.arrays
    v, tau, a = np.zeros(sim.model.nv), np.zeros(sim.model.nv), np.zeros(sim.model.nv)
    compiled.delassus_computed(q, ints, work)
    knee = 7 + 2  # leg 1's knee in q
    for turn, expected in ((0.5 * TOL, False), (2.0 * TOL, True)):
        moved = q.copy()
        moved[knee] += turn
        kernel.kinematics(moved, v, ints, reals, work)
        compiled.aba_world(moved, v, tau, a, ints, reals, work)
        assert bool(compiled.delassus_due(moved, ints, reals, work)) is expected
    compiled.delassus_forget(ints, work)
    assert compiled.delassus_due(q, ints, reals, work)


@pytest.mark.parametrize(
    ("terrain", "vy"),
    [(Step(step_height=0.05), 0.0), (Slope(angle_deg=10.0), -0.2), (Flat(), 1.5)],
)
def test_both_dynamics_paths_take_the_same_steps(
    paper_vehicle: Vehicle, terrain: Step | Slope | Flat, vy: float
) -> None:
    """From states all along a landing, a few steps of each path agree to round-off.

    Whole runs are not compared: a landing takes thousands of discrete decisions (a footpad
    sticks or slips, a sub-step count), and where round-off (1e-13) flips one, the runs part
    by the size of that decision's effect (up to 1e-4 seen) and the comparison measures
    nothing about the paths. From each state, each path takes the same decisions.
    """
    state, targets = touchdown_state(paper_vehicle, terrain, vz=1.5, vy=vy, start="drop")
    sims = {
        dynamics: Simulation(
            paper_vehicle, terrain, Physics.paper(), targets=targets, dynamics=dynamics
        )
        for dynamics in ("compiled", "pinocchio")
    }
    landing = sims["compiled"].run(state, 0.6)
    dt = sims["compiled"].dt
    worst_q = worst_v = worst_f = 0.0
    force_scale = 0.0
    for index in np.linspace(0, len(landing) - 2, PATH_STATES).astype(int):
        start = landing.state(int(index))
        a, b = (sims[d].run(start, PATH_STEPS * dt, log_rate=1.0 / dt) for d in sims)
        assert a.time.shape == b.time.shape
        worst_q = max(worst_q, float(np.max(np.abs(a.q - b.q))))
        worst_v = max(worst_v, float(np.max(np.abs(a.v - b.v))))
        fa, fb = (
            a.contact[:, :, ContactOut.APPLIED_NORMAL_FORCE],
            b.contact[:, :, ContactOut.APPLIED_NORMAL_FORCE],
        )
        worst_f = max(worst_f, float(np.max(np.abs(fa - fb))))
        force_scale = max(force_scale, float(np.max(np.abs(fb))))
    assert worst_q < PATH_TOL and worst_v < PATH_TOL, (worst_q, worst_v)
    assert worst_f < PATH_TOL * force_scale, (worst_f, force_scale)
    assert force_scale > 500.0  # states in contact were compared [N]


def test_both_paths_report_a_divergence_alike(paper_vehicle: Vehicle) -> None:
    adaptation = adapt(paper_vehicle, Flat())
    q = adaptation.configuration(paper_vehicle)
    q[2] += 0.01
    v = np.zeros(paper_vehicle.nv)
    v[2] = -1.0
    base = Physics().absorber  # a stop 1e4 times stiffer: the explicit stop diverges
    stiff = Physics(absorber=dataclasses.replace(base, stop_stiffness=base.stop_stiffness * 1e4))
    messages = []
    for dynamics in ("compiled", "pinocchio"):
        with pytest.warns(Warning):
            sim = Simulation(
                paper_vehicle,
                Flat(),
                stiff,
                targets=adaptation.motor_targets(paper_vehicle),
                dynamics=dynamics,
            )
        with pytest.raises(SimulationDiverged) as info:
            sim.run((q, v), 0.2)
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    assert "step" in messages[0] and "t = " in messages[0]


def test_unknown_dynamics_is_refused(paper_vehicle: Vehicle) -> None:
    with pytest.raises(ParameterError, match="dynamics"):
        Simulation(paper_vehicle, Flat(), dynamics="mujoco")
