"""The reference integrator that the production step is checked against.

The production semi-implicit Euler lives in the step kernel (:mod:`uavland.kernel`).

:func:`rk4_reference` integrates the *continuous* dynamics of a simulation's vehicle
(its force laws evaluated explicitly at each stage by :func:`uavland.kernel.law_forces`: no
armature, no implicit damping, and the friction of a *sliding* footpad, which needs no
memory) with the classical fourth-order Runge-Kutta scheme on the configuration's Lie group:
each stage moves the configuration with ``pin.integrate`` from the step's start, and the step
combines the four stage velocities. It is slow (four ABA calls and four Python-level force
evaluations per step) and, being explicit, needs steps far below the contact's time scale: use
it for smooth cases
(free flight with the absorbers oscillating, Hunt-Crossley bounces, slow slides), at a step
small enough that the semi-implicit scheme's first-order error dominates the comparison.

Combining the stage velocities in the tangent space at the step's start makes the scheme
second-order for a rotating base (measured: order 2.0 on the paper's UAV in flight, with an
error of 6e-10 at dt = 2e-4 over 50 ms, against 5e-5 for semi-implicit Euler at the same step);
that is far more accurate than the production step at every step the tests use.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from uavland import kernel
from uavland.errors import ParameterError


def rk4_reference(
    sim: object,
    q0: ArrayLike,
    v0: ArrayLike,
    duration: float,
    dt: float,
    log_every: int = 1,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Integrate a simulation's continuous dynamics with RK4; return (time, q, v) samples.

    Args:
        sim: A :class:`~uavland.simulation.Simulation` (its model, force laws and targets).
        q0: Initial configuration of the simulation's model (see ``Simulation.to_model_q``).
        v0: Initial velocity of the simulation's model.
        duration: Simulated time [s].
        dt: Step [s].
        log_every: Keep every n-th step (the first and last are always kept).
    """
    from uavland.simulation import Simulation

    if not isinstance(sim, Simulation):
        raise ParameterError("sim", f"must be a Simulation, got {type(sim).__name__}")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ParameterError("dt", f"must be > 0 [s], got {dt!r}")
    if not (math.isfinite(duration) and duration > 0.0):
        raise ParameterError("duration", f"must be > 0 [s], got {duration!r}")
    model = sim.model.copy()
    model.armature[:] = 0.0  # the armature is the implicit servo damping, not physics
    data = model.createData()
    ints, reals, work = sim.engine_arrays().arrays
    work[:] = 0.0

    def accel(q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        tau = np.zeros(model.nv)
        status = kernel.law_forces(q.copy(), v.copy(), tau, ints, reals, work)
        if status != kernel.STATUS_OK:
            from uavland.errors import SimulationDiverged

            raise SimulationDiverged("the RK4 reference met a non-finite or runaway state")
        return np.array(pin.aba(model, data, q, v, tau))

    q = np.array(q0, dtype=float)
    v = np.array(v0, dtype=float)
    n = int(round(duration / dt))
    times, qs, vs = [0.0], [q.copy()], [v.copy()]
    for k in range(1, n + 1):
        a1 = accel(q, v)
        v1 = v
        q2 = pin.integrate(model, q, 0.5 * dt * v1)
        v2 = v + 0.5 * dt * a1
        a2 = accel(q2, v2)
        q3 = pin.integrate(model, q, 0.5 * dt * v2)
        v3 = v + 0.5 * dt * a2
        a3 = accel(q3, v3)
        q4 = pin.integrate(model, q, dt * v3)
        v4 = v + dt * a3
        a4 = accel(q4, v4)
        q = pin.integrate(model, q, dt / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4))
        v = v + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        if k % log_every == 0 or k == n:
            times.append(k * dt)
            qs.append(q.copy())
            vs.append(v.copy())
    return np.array(times), np.array(qs), np.array(vs)
