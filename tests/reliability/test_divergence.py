"""Divergence: both forward-dynamics paths give the same verdict on the same fault.

A fault is a landing that cannot go well (an absurd speed, a step far beyond the stable one, a
contact too soft for the impact) or an input that is no state (a zero quaternion, NaN). The
compiled path (``dynamics="compiled"``, numba) and the reference path
(``dynamics="pinocchio"``) must agree on it: the same exception type, and for a divergence the
same step within :data:`DIVERGENCE_STEP_TOLERANCE`, with the time, the step and the coordinate
as fields of :class:`~uavland.errors.SimulationDiverged` (which a sweep's worker process
pickles). Bad input is a :class:`~uavland.errors.ParameterError` naming the field, refused
before the first step. The command line reports a divergence in one line, and a sweep records
it as the outcome ``diverged``.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import pickle
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np
import pytest

from uavland import _jitcache, contact_step, kernel
from uavland import aba as compiled
from uavland.cli import main
from uavland.constants import DEFAULT_DT
from uavland.errors import (
    ContactError,
    ParameterError,
    SimulationDiverged,
    StableStepWarning,
)
from uavland.layout import FRICTION_STATE_WIDTH, Energy
from uavland.physics import Physics
from uavland.scenarios import Start, touchdown_state
from uavland.simulation import INPUT_QUATERNION_NORM2_TOLERANCE, Simulation, State
from uavland.sweep.executors import InlineExecutor
from uavland.sweep.landing import DIVERGED, FAILED
from uavland.sweep.progress import Progress
from uavland.sweep.runner import Runner
from uavland.sweep.tasks import LandingTask, execute
from uavland.terrain import Step
from uavland.vehicle.model import Vehicle

#: The two paths may report a divergence this many steps apart. Their accelerations agree to
#: round-off (``pin.aba`` against the compiled ABA, about 1e-12 relative, tests/unit/test_aba.py)
#: and everything else is the same compiled code, so they can only disagree on a state that
#: lands within round-off of a guard's bound: one path crosses it at step k, the other at k + 1.
#: A runaway grows by orders of magnitude a step, so a second step apart would take two
#: trajectories that differ macroscopically: a bug, not round-off.
DIVERGENCE_STEP_TOLERANCE = 1
#: The terrain of ``uavland drop`` (its default ``--terrain step:0.05``).
TERRAIN = Step(step_height=0.05)
#: A runaway bound that never acts [m/s or rad/s]: the state then runs on until it is
#: non-finite or a footpad tunnels, the guards behind the runaway bound.
NO_SPEED_BOUND = 1e300
#: The runaway bound of the paper's physics [m/s or rad/s].
MAX_SPEED = Physics.paper().max_speed


@dataclass(frozen=True)
class Fault:
    """A landing that goes wrong, and what both paths must say about it.

    Attributes:
        vz: Descent speed [m/s] (``touchdown_state``).
        vy: Horizontal speed [m/s].
        start: ``"drop"`` or ``"touchdown"``.
        dt: Time step [s].
        duration: Simulated time [s].
        physics: Builds the physics (a NaN parameter fails here, on both paths alike).
        state: Turns the scenario's initial state into the faulty one.
        targets: Turns the scenario's motor targets [rad] into the faulty ones.
        expected: The exception both paths raise.
        step: The step of the divergence, where it is pinned (the first guard to fail).
        where: The coordinate of a divergence, or the field of a ParameterError.
    """

    expected: type[Exception]
    vz: float = 1.5
    vy: float = 0.0
    start: Start = "drop"
    dt: float = DEFAULT_DT
    duration: float = 0.05
    physics: Callable[[], Physics] = Physics.paper
    state: Callable[[State], State | tuple[np.ndarray, np.ndarray]] | None = None
    targets: Callable[[np.ndarray], np.ndarray] | None = None
    step: int | None = None
    where: str | None = None


def _with_q(change: Callable[[np.ndarray], None]) -> Callable[[State], State]:
    def fault(state: State) -> State:
        q = state.q.copy()
        change(q)
        return State(state.t, q, state.v)

    return fault


def _with_v(index: int, value: float) -> Callable[[State], State]:
    def fault(state: State) -> State:
        v = state.v.copy()
        v[index] = value
        return State(state.t, state.q, v)

    return fault


def _zero_quaternion(q: np.ndarray) -> None:
    q[3:7] = 0.0


def _nan_quaternion(q: np.ndarray) -> None:
    q[6] = math.nan


def _long_quaternion(q: np.ndarray) -> None:
    q[3:7] *= 2.0


def _nan_time(state: State) -> State:
    return State(math.nan, state.q, state.v)


def _nan_contact_state(state: State) -> State:
    n_pads = len(Vehicle.paper().footpads)
    contact = np.full((n_pads, FRICTION_STATE_WIDTH), float(contact_step.MODE_NONE))
    contact[0, 1] = math.nan  # the first footpad's anchor x
    return State(state.t, state.q, state.v, contact)


def _nan_target(targets: np.ndarray) -> np.ndarray:
    out = targets.copy()
    out[2] = math.nan
    return out


def _stiff_absorber_stop() -> Physics:
    base = Physics.paper()
    stop = base.absorber.stop_stiffness * 1e4  # [N/m]: the explicit end stop cannot hold it
    return dataclasses.replace(
        base, absorber=dataclasses.replace(base.absorber, stop_stiffness=stop)
    )


def _nan_gravity() -> Physics:
    return dataclasses.replace(Physics.paper(), gravity=math.nan)


def _unbounded() -> Physics:
    return dataclasses.replace(Physics.paper(), max_speed=NO_SPEED_BOUND)


FAULTS = [
    # the two commands: the initial velocity is beyond the runaway bound
    pytest.param(
        Fault(SimulationDiverged, vy=1e4, step=0, where="v[1] (base vy)"), id="vy-1e4-drop"
    ),
    pytest.param(
        Fault(SimulationDiverged, vz=1e6, start="touchdown", step=0, where="v[2] (base vz)"),
        id="vz-1e6-touchdown",
    ),
    # runaways that take some steps: an impact too fast for the gear, the largest dt allowed
    pytest.param(Fault(SimulationDiverged, vz=50.0, start="touchdown"), id="vz-50-touchdown"),
    pytest.param(Fault(SimulationDiverged, dt=0.01, duration=1.0), id="dt-0.01"),
    pytest.param(
        Fault(SimulationDiverged, physics=_stiff_absorber_stop, vz=1.0, duration=0.3),
        id="stiff-absorber-stop",
    ),
    # without the runaway bound: the state goes non-finite, or a footpad tunnels
    pytest.param(
        Fault(SimulationDiverged, vz=1e6, start="touchdown", physics=_unbounded),
        id="vz-1e6-non-finite",
    ),
    pytest.param(
        Fault(ContactError, vz=1e3, start="touchdown", physics=_unbounded), id="tunnelling"
    ),
    # bad input: refused before the first step
    pytest.param(Fault(ParameterError, dt=0.02, where="dt"), id="dt-beyond-0.01"),
    pytest.param(Fault(ParameterError, physics=_nan_gravity, where="gravity"), id="nan-gravity"),
    pytest.param(Fault(ParameterError, targets=_nan_target, where="targets"), id="nan-target"),
    pytest.param(
        Fault(ParameterError, state=_with_q(_zero_quaternion), where="state.q"),
        id="zero-quaternion",
    ),
    pytest.param(
        Fault(ParameterError, state=_with_q(_nan_quaternion), where="state.q"),
        id="nan-quaternion",
    ),
    pytest.param(
        Fault(ParameterError, state=_with_q(_long_quaternion), where="state.q"),
        id="quaternion-of-norm-2",
    ),
    pytest.param(
        Fault(ParameterError, state=_with_v(4, math.inf), where="state.v"), id="inf-velocity"
    ),
    pytest.param(Fault(ParameterError, state=_nan_time, where="state.t"), id="nan-time"),
    pytest.param(
        Fault(ParameterError, state=_nan_contact_state, where="state.contact"),
        id="nan-contact-state",
    ),
]


def _verdict(vehicle: Vehicle, fault: Fault, dynamics: str) -> Exception:
    """The exception one path raises on the fault (the test fails if it raises none)."""
    with pytest.raises(Exception) as info:  # noqa: PT011 - the type is what is compared
        physics = fault.physics()
        state, targets = touchdown_state(
            vehicle, TERRAIN, vz=fault.vz, vy=fault.vy, start=fault.start
        )
        assert targets is not None
        if fault.state is not None:
            state = fault.state(state)  # type: ignore[assignment]
        if fault.targets is not None:
            targets = fault.targets(targets)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StableStepWarning)
            sim = Simulation(
                vehicle, TERRAIN, physics, dt=fault.dt, targets=targets, dynamics=dynamics
            )
        sim.run(state, fault.duration)
    return info.value


def _check_fields(exc: SimulationDiverged, dt: float) -> None:
    """The fields of a divergence say what its message says."""
    assert exc.step is not None and exc.time is not None
    assert exc.time == pytest.approx(exc.step * dt, abs=1e-12)
    assert f"step {exc.step}" in str(exc)
    if isinstance(exc, ContactError):
        return  # a tunnelling footpad: the message names the footpad, no coordinate
    assert exc.coordinate is not None and exc.value is not None
    assert exc.coordinate.startswith(("q[", "v[")) and exc.coordinate in str(exc)
    if "runaway" in str(exc):
        assert abs(exc.value) > MAX_SPEED
    else:
        assert not math.isfinite(exc.value)


@pytest.mark.parametrize("fault", FAULTS)
def test_both_paths_give_the_same_verdict(paper_vehicle: Vehicle, fault: Fault) -> None:
    fast = _verdict(paper_vehicle, fault, "compiled")
    reference = _verdict(paper_vehicle, fault, "pinocchio")
    assert type(fast) is fault.expected, repr(fast)
    assert type(reference) is fault.expected, repr(reference)
    if isinstance(fast, ParameterError):
        assert isinstance(reference, ParameterError)
        assert fast.field == reference.field == fault.where
        assert str(fast) == str(reference)
        return
    assert isinstance(fast, SimulationDiverged) and isinstance(reference, SimulationDiverged)
    for exc in (fast, reference):
        _check_fields(exc, fault.dt)
    assert fast.step is not None and reference.step is not None
    tolerance = DIVERGENCE_STEP_TOLERANCE
    if isinstance(fast, ContactError):
        # tunnelling is checked at the logged samples (1 kHz): a step apart can be a sample apart
        tolerance += max(1, math.ceil(1e-3 / fault.dt - 1e-9))
    assert abs(fast.step - reference.step) <= tolerance
    if fault.step is not None:
        assert fast.step == reference.step == fault.step
    if fault.where is not None:
        assert fast.coordinate == reference.coordinate == fault.where


def test_the_zero_quaternion_is_named_with_its_value(paper_vehicle: Vehicle) -> None:
    state, targets = touchdown_state(paper_vehicle, TERRAIN)
    q = state.q.copy()
    q[3:7] = 0.0
    sim = Simulation(paper_vehicle, TERRAIN, targets=targets)
    with pytest.raises(ParameterError, match=r"q\[3:7\] \(base quaternion") as info:
        sim.run((q, state.v), 0.01)
    assert info.value.field == "state.q"
    assert "[0.0, 0.0, 0.0, 0.0]" in str(info.value) and "|q|^2 = 0" in str(info.value)


def test_a_non_finite_initial_coordinate_is_named(paper_vehicle: Vehicle) -> None:
    state, targets = touchdown_state(paper_vehicle, TERRAIN)
    v = state.v.copy()
    v[8] = -math.inf
    sim = Simulation(paper_vehicle, TERRAIN, targets=targets)
    with pytest.raises(ParameterError, match=r"state\.v: must be finite, got -inf in v\[8\]"):
        sim.run((state.q, v), 0.01)


@pytest.mark.parametrize("dynamics", ["compiled", "pinocchio"])
def test_the_fields_survive_pickling(paper_vehicle: Vehicle, dynamics: str) -> None:
    for fault in (
        Fault(SimulationDiverged, vy=1e4),
        Fault(SimulationDiverged, vz=1e6, start="touchdown", physics=_unbounded),
        Fault(ContactError, vz=1e3, start="touchdown", physics=_unbounded),
    ):
        exc = _verdict(paper_vehicle, fault, dynamics)
        assert isinstance(exc, SimulationDiverged)
        copy = pickle.loads(pickle.dumps(exc))
        assert type(copy) is type(exc) and str(copy) == str(exc)
        assert (copy.time, copy.step, copy.coordinate) == (exc.time, exc.step, exc.coordinate)
        if exc.value is None:  # a tunnelling footpad has no coordinate value
            assert copy.value is None
        else:
            assert copy.value is not None
            assert copy.value == exc.value or (math.isnan(copy.value) and math.isnan(exc.value))


def test_a_divergence_without_fields_still_pickles() -> None:
    copy = pickle.loads(pickle.dumps(SimulationDiverged("synthetic divergence")))
    assert str(copy) == "synthetic divergence"
    assert (copy.time, copy.step, copy.coordinate, copy.value) == (None, None, None, None)


def test_the_kernel_reports_a_lost_quaternion_with_a_status(paper_vehicle: Vehicle) -> None:
    # Past Simulation.run's check (which refuses it), the compiled step signals the state
    # with a status code and names q[3]; it never divides by the quaternion's zero norm.
    state, targets = touchdown_state(paper_vehicle, TERRAIN)
    sim = Simulation(paper_vehicle, TERRAIN, targets=targets)
    nq, nv = sim.model.nq, sim.model.nv
    packed = np.zeros(nq + 2 * nv)
    packed[:nq] = sim.to_model_q(state.q)
    packed[3:7] = 0.0
    a = np.zeros(nv)
    engine = sim.engine_arrays()
    status = compiled.compute(packed, a, *engine.arrays, False)
    assert status == kernel.STATUS_NONFINITE
    assert int(engine.energy[Energy.BAD_INDEX]) == 3
    # the step's renormalisation of a zero quaternion gives NaN (numpy's division), not an error
    q = np.zeros(7)
    kernel.integrate_freeflyer(q, np.zeros(6), DEFAULT_DT)
    assert np.isnan(q[3:7]).all()


#: Compiled functions exempt from the error-model check: the stability criterion is not part of
#: the step, and its only divisor, an edge length of a convex hull that drops duplicate and
#: collinear points, is never zero.
NOT_IN_THE_STEP = ("uavland.stability",)


def test_every_compiled_function_of_the_step_divides_as_numpy_does() -> None:
    # numba's default error model raises ZeroDivisionError on a float division by zero, where
    # numpy and pin.aba give inf or NaN that the guards turn into SimulationDiverged.
    checked = 0
    for name in _jitcache.COMPILED_MODULES:
        if name in NOT_IN_THE_STEP:
            continue
        module = importlib.import_module(name)
        for value in vars(module).values():
            if isinstance(value, numba.core.registry.CPUDispatcher) and (
                value.py_func.__module__ == name
            ):
                assert value.targetoptions.get("error_model") == "numpy", value.py_func.__qualname__
                checked += 1
    assert checked > 30  # every module's functions were found


@pytest.mark.parametrize(
    ("argv", "coordinate"),
    [
        (["drop", "--vy", "1e4"], "v[1] (base vy)"),
        (["drop", "--vz", "1e6", "--start", "touchdown"], "v[2] (base vz)"),
    ],
    ids=["vy-1e4", "vz-1e6-touchdown"],
)
def test_the_cli_reports_a_divergence_in_one_line(
    argv: list[str],
    coordinate: str,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(_jitcache, "_announced", True)  # no "compiling the engine" line
    assert main(argv) == 1
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(
        "uavland: failed: SimulationDiverged: simulation diverged at t = 0 s"
    )
    assert f"(step 0, dt = {DEFAULT_DT:g} s)" in lines[0] and coordinate in lines[0]
    assert "Traceback" not in err and out == ""


def test_a_sweep_records_a_divergence_as_diverged() -> None:
    tasks = [
        LandingTask.create(0.0, 1e4, duration=0.05),
        LandingTask.create(0.0, 0.0, vz=1e6, duration=0.05),
        LandingTask.create(0.0, 0.0, vz=300.0, duration=0.05, physics=_unbounded()),
    ]
    runner = Runner(InlineExecutor(), progress=Progress(False))
    results = runner.map(tasks)
    assert [results[t.key].outcome for t in tasks] == [DIVERGED] * 3
    assert runner.stats.ran == {DIVERGED: 3}
    assert DIVERGED not in FAILED  # a physical outcome: never retried as a failed computation
    messages = [results[t.key].message or "" for t in tasks]
    assert messages[0].startswith("SimulationDiverged: simulation diverged at t = 0 s (step 0")
    assert "v[1] (base vy)" in messages[0] and "v[2] (base vz)" in messages[1]
    assert messages[2].startswith("ContactError: footpad")
    # execute(), the worker's entry point, gives the same outcome outside a runner
    assert execute(tasks[0]).outcome == DIVERGED


def test_a_rounded_unit_quaternion_is_accepted_and_normalised(paper_vehicle: Vehicle) -> None:
    # A user's quaternion written to four decimals (|q|^2 off by 2e-5) is an orientation: taken,
    # and normalised before the first step (the kernel's own guard is 1e-6).
    state, targets = touchdown_state(paper_vehicle, TERRAIN)
    q = state.q.copy()
    q[3:7] = [0.0, 0.0, 0.7071, 0.7071]
    norm2 = float(q[3:7] @ q[3:7])
    assert 1e-6 < abs(norm2 - 1.0) < INPUT_QUATERNION_NORM2_TOLERANCE
    sim = Simulation(paper_vehicle, TERRAIN, targets=targets)
    trajectory = sim.run((q, state.v), 0.002)
    assert np.linalg.norm(trajectory.q[0, 3:7]) == pytest.approx(1.0, abs=1e-12)
