"""The semi-implicit step against the RK4 reference integrator (uavland.integrators)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from uavland.actuators import ServoParams
from uavland.gear import adapt
from uavland.integrators import rk4_reference
from uavland.physics import Physics
from uavland.simulation import Simulation, State
from uavland.terrain import Flat
from uavland.vehicle.model import Vehicle

#: Observed orders: the reference must show clearly more than first order (its stages are
#: combined in the tangent space, so the rotation part may drop to order 2; 1.8 admits that),
#: and semi-implicit Euler first order (0.8 to 1.3 admits the pre-asymptotic wobble).
RK4_MIN_ORDER = 1.8
EULER_ORDER_RANGE = (0.8, 1.3)
DURATION_S = 0.05  # [s]: a few absorber oscillations, in flight (no contact)


def _flying_state(vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    adaptation = adapt(vehicle, Flat())
    q = adaptation.configuration(vehicle)
    q[2] += 2.0  # [m]: far above the ground
    rng = np.random.default_rng(7)
    v = rng.normal(scale=0.5, size=vehicle.nv)  # [m/s, rad/s]: the absorbers oscillate
    return q, v


@pytest.fixture(scope="module")
def setup(paper_vehicle: Vehicle) -> tuple[Simulation, np.ndarray, np.ndarray]:
    q, v = _flying_state(paper_vehicle)
    physics = Physics(servo=ServoParams(mode="locked"))
    targets = adapt(paper_vehicle, Flat()).motor_targets(paper_vehicle)
    sim = Simulation(paper_vehicle, Flat(), physics, dt=1e-4, targets=targets)
    return sim, sim.to_model_q(q), sim.to_model_v(v)


def _error(model: pin.Model, qa: np.ndarray, qb: np.ndarray) -> float:
    return float(np.linalg.norm(pin.difference(model, qa, qb)))


def test_rk4_reference_converges_at_high_order(
    setup: tuple[Simulation, np.ndarray, np.ndarray],
) -> None:
    sim, q0, v0 = setup
    ends = {dt: rk4_reference(sim, q0, v0, DURATION_S, dt)[1][-1] for dt in (4e-4, 2e-4, 1e-4)}
    e1 = _error(sim.model, ends[4e-4], ends[1e-4])
    e2 = _error(sim.model, ends[2e-4], ends[1e-4])
    assert e1 > 0.0
    order = np.log2(e1 / e2 - 1.0) if e1 > e2 else 0.0  # Richardson with ratio 2
    assert order >= RK4_MIN_ORDER or e1 < 1e-12


def test_semi_implicit_euler_converges_to_the_reference_at_first_order(
    paper_vehicle: Vehicle, setup: tuple[Simulation, np.ndarray, np.ndarray]
) -> None:
    sim, q0, v0 = setup
    reference = rk4_reference(sim, q0, v0, DURATION_S, 2.5e-5)[1][-1]
    physics = sim.physics
    targets = sim.targets[7:]
    errors = []
    for dt in (4e-4, 2e-4, 1e-4):
        s = Simulation(paper_vehicle, Flat(), physics, dt=dt, targets=targets)
        q_full = np.array(sim.vehicle.nominal_configuration())
        traj = s.run(
            State(0.0, _full(sim, q_full, q0), _full_v(sim, v0)),
            DURATION_S,
            log_rate=1.0 / DURATION_S,
        )
        errors.append(_error(sim.model, traj.q[-1], reference))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders >= EULER_ORDER_RANGE[0]) and np.all(orders <= EULER_ORDER_RANGE[1]), (
        errors,
        orders,
    )


def _full(sim: Simulation, q_full: np.ndarray, q_model: np.ndarray) -> np.ndarray:
    """The vehicle's full configuration with the model's coordinates put back."""
    out = q_full.copy()
    for fi, mi, n in sim._q_map:
        out[fi : fi + n] = q_model[mi : mi + n]
    return out


def _full_v(sim: Simulation, v_model: np.ndarray) -> np.ndarray:
    out = np.zeros(sim.vehicle.nv)
    for fi, mi, n in sim._v_map:
        out[fi : fi + n] = v_model[mi : mi + n]
    return out
