"""Calibration of the parameters the paper does not give, against a fitting set of its figures.

The paper publishes no contact stiffness or damping, friction coefficients or absorber rates.
uavland starts from physically plausible values (:mod:`uavland.physics`) and fits the two
unknowns that its fitting set constrains, keeping every other published figure held out:

* **Fitting set** (the only figures the fit sees): the leg-1 peak normal force of the drop on
  the 0.05 m step, 2644 N (section 3.2), and the stability boundary on flat ground, +-1.728 m/s
  (section 4.3; on flat ground the two signs mirror each other, so one side is fitted).
* **Fitted unknowns**: the contact damping D (the touchdown peak of the Kelvin-Voigt law is
  K delta^1.5 + D delta_dot, dominated by D times the touchdown speed) and the friction level
  (mu_s, with mu_m = mu_s - 0.2 keeping the Stribeck drop of the defaults), which decides
  whether the footpads stop at touchdown and trip the vehicle or slide.

The two are nearly decoupled (the peak comes in the first step of contact, the overturn from
the friction impulse), so the fit alternates two one-dimensional root searches (Brent's
method) until both residuals are below their tolerances. Every held-out figure is then only
*predicted*; see :mod:`uavland.validation`.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field, replace
from typing import Any

from scipy.optimize import brentq

from uavland.errors import ParameterError, StableStepWarning, UavlandError
from uavland.landing import DURATION_S, SCAN_MPS, STABLE, LandingSpec, classify
from uavland.paper import target
from uavland.physics import Physics
from uavland.scenarios import drop_test
from uavland.simulation import DEFAULT_DT
from uavland.sweep.options import SweepOptions
from uavland.sweep.transition import first_transitions
from uavland.terrain import Step
from uavland.vehicle.model import Vehicle
from uavland.vehicle.params import check_gear

#: The fitting set: name -> published value (from :mod:`uavland.paper`).
FITTING_SET = {
    "leg1_peak_normal_force_step_n": target(
        "drop_test.step_0_05m.leg1_peak_normal_force_simulink_n"
    ),
    "stability_boundary_flat_mps": target("stability_boundary.vy_boundary_at_0deg_mps")[1],
}
#: Speed resolution of the boundary bisection [m/s] (the paper quotes 1 mm/s).
BOUNDARY_RESOLUTION_MPS = 1e-3
#: Coarse scan step of the boundary search [m/s]: :data:`uavland.landing.SCAN_MPS`.
BOUNDARY_SCAN_MPS = SCAN_MPS
#: Simulated time of one boundary landing [s]: :data:`uavland.landing.DURATION_S`.
BOUNDARY_DURATION_S = DURATION_S
#: Stribeck drop kept by the friction fit: mu_m = mu_s - this.
FRICTION_DROP = 0.2
#: How :func:`boundary_at_slope` runs by default: in this process (a fit calls it many
#: times), without a progress bar.
SEARCH_OPTIONS = SweepOptions(executor="inline", progress=False)


def _quiet(fn: Any, *args: Any, **kwargs: Any) -> Any:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StableStepWarning)
        return fn(*args, **kwargs)


def _spec(
    vehicle: Vehicle | None, physics: Physics, gear: str, dt: float, duration: float
) -> LandingSpec:
    """The landing of the calibration: the sweep's (from touchdown, 1.5 m/s descent)."""
    gear = check_gear(gear)
    if vehicle is not None and vehicle.gear == "conventional" and gear == "adaptive":
        raise ParameterError(
            "gear", "'adaptive' was asked for a conventional vehicle; pass Vehicle.paper()"
        )
    return LandingSpec.of(vehicle, physics=physics, gear=gear, dt=dt, duration=duration)


def landing_is_stable(
    vehicle: Vehicle | None,
    slope_deg: float,
    vy: float,
    physics: Physics,
    *,
    gear: str = "adaptive",
    duration: float = BOUNDARY_DURATION_S,
    dt: float = DEFAULT_DT,
) -> bool:
    """Whether a landing from touchdown at 1.5 m/s descent and ``vy`` stays up.

    The verdict of :func:`uavland.landing.classify`, the sweep's (``stable``).
    """
    outcome, _ = _quiet(classify, _spec(vehicle, physics, gear, dt, duration), slope_deg, vy)
    return bool(outcome == STABLE)


def boundary_at_slope(
    vehicle: Vehicle | None,
    slope_deg: float,
    physics: Physics,
    *,
    sign: int = 1,
    vy_max: float = 15.0,
    resolution: float = BOUNDARY_RESOLUTION_MPS,
    scan: float = BOUNDARY_SCAN_MPS,
    gear: str = "adaptive",
    dt: float = DEFAULT_DT,
    duration: float = BOUNDARY_DURATION_S,
    options: SweepOptions | None = None,
) -> float | None:
    """The first stable-to-overturned transition from vy = 0 towards ``sign`` [m/s].

    A coarse scan brackets the transition, a bisection on the sweep's lattice of speeds
    refines it to ``resolution`` (:func:`uavland.sweep.transition.first_transition_search`,
    run by the sweep's runner; every landing classified by :func:`uavland.landing.classify`).
    Returns None when every speed up to ``vy_max`` is stable.

    Args:
        vehicle: The vehicle (a paper-style one; default the paper's UAV).
        slope_deg: Slope [deg].
        physics: The physics.
        sign: +1 for the boundary at positive vy, -1 for the negative one.
        vy_max: Highest speed searched, abs(vy) [m/s].
        resolution: Bisection resolution [m/s].
        scan: Coarse scan step [m/s].
        gear: ``"adaptive"`` or ``"conventional"``.
        dt: Time step [s].
        duration: Longest simulated time of one landing [s].
        options: How the landings run (:class:`~uavland.sweep.options.SweepOptions`; default
            :data:`SEARCH_OPTIONS`, this process without a bar, as a fit calls it many times);
            with ``db=`` the landings already in the store are reused.

    Raises:
        ParameterError: Bad settings.
        UavlandError: A landing of the search failed (``error`` or ``timeout``).
    """
    spec = _spec(vehicle, physics, gear, dt, duration)
    [found], _ = first_transitions(
        [spec],
        slope_deg,
        sign=sign,
        vy_max=vy_max,
        resolution=resolution,
        scan=scan,
        options=options if options is not None else SEARCH_OPTIONS,
    )
    if found.failures:
        vy, outcome, message = found.failures[0]
        raise UavlandError(
            f"the boundary search at {slope_deg:g} deg failed: vy = {vy:g} m/s gave "
            f"{outcome} ({message})"
        )
    return found.boundary_mps


def leg1_step_peak(vehicle: Vehicle | None, physics: Physics, dt: float = DEFAULT_DT) -> float:
    """Leg-1 peak normal force of the paper's drop on the 0.05 m step [N]."""
    result = _quiet(
        drop_test, vehicle, Step(step_height=0.05), duration=0.4, dt=dt, physics=physics
    )
    return float(result.metrics["peak_normal_force_n"][0])


def with_friction(physics: Physics, mu_s: float) -> Physics:
    """The physics with the friction level mu_s (mu_m = mu_s - FRICTION_DROP)."""
    f = physics.friction
    return physics.replace(friction=replace(f, mu_s=mu_s, mu_m=max(mu_s - FRICTION_DROP, 0.0)))


def with_damping(physics: Physics, damping: float) -> Physics:
    """The physics with the contact damping D [N s/m]."""
    return physics.replace(contact=replace(physics.contact, damping=damping))


@dataclass(frozen=True, slots=True)
class CalibrationResult:
    """Fitted values, their residuals and the record of the fit.

    Attributes:
        physics: The calibrated physics.
        fitted: Fitted parameter values (name -> value).
        figures: Model figures of the fitting set after the fit (name -> value).
        residuals: Model minus published, per fitting figure.
        history: One entry per evaluation (parameters, figure, value).
        wall_time_s: Time the fit took [s].
        converged: Whether both residuals are within their tolerances.
        notes: What went wrong, if anything (a bracket without a root, residuals).
    """

    physics: Physics
    fitted: dict[str, float]
    figures: dict[str, float]
    residuals: dict[str, float]
    history: list[dict[str, Any]] = field(default_factory=list)
    wall_time_s: float = 0.0
    converged: bool = False
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary (``uavland calibrate --json``)."""
        return {
            "fitted": self.fitted,
            "figures": self.figures,
            "targets": dict(FITTING_SET),
            "residuals": self.residuals,
            "converged": self.converged,
            "notes": self.notes,
            "evaluations": len(self.history),
            "wall_time_s": self.wall_time_s,
        }


def calibrate(
    vehicle: Vehicle | None = None,
    physics: Physics | None = None,
    *,
    rounds: int = 2,
    damping_bounds: tuple[float, float] = (200.0, 4000.0),
    mu_bounds: tuple[float, float] = (0.4, 1.2),
    peak_tolerance_n: float = 1.0,
    boundary_tolerance_mps: float = 2 * BOUNDARY_RESOLUTION_MPS,
    progress: Any = None,
) -> CalibrationResult:
    """Fit the contact damping and the friction level to the fitting set.

    Args:
        vehicle: The vehicle (default the paper's UAV).
        physics: Starting physics (default :meth:`Physics.paper`).
        rounds: Alternations of the two one-dimensional fits.
        damping_bounds: Search interval of D [N s/m].
        mu_bounds: Search interval of mu_s [-].
        peak_tolerance_n: Accepted residual of the step peak [N].
        boundary_tolerance_mps: Accepted residual of the flat boundary [m/s].
        progress: Optional callable(str) told about each evaluation.
    """
    start = time.perf_counter()
    current: Physics = physics or Physics.paper()
    say = progress or (lambda _msg: None)
    history: list[dict[str, Any]] = []
    target_peak = FITTING_SET["leg1_peak_normal_force_step_n"]
    target_vy = FITTING_SET["stability_boundary_flat_mps"]

    def peak_residual(d: float) -> float:
        value = leg1_step_peak(vehicle, with_damping(current, d))
        history.append({"damping": d, "mu_s": current.friction.mu_s, "peak_n": value})
        say(f"D = {d:8.2f} N s/m: leg-1 peak {value:8.2f} N (target {target_peak:g})")
        return value - target_peak

    def boundary_residual(mu: float) -> float:
        value = boundary_at_slope(vehicle, 0.0, with_friction(current, mu))
        vy = 15.0 if value is None else value
        history.append({"damping": current.contact.damping, "mu_s": mu, "boundary_mps": vy})
        say(f"mu_s = {mu:.4f}: flat boundary {vy:+.3f} m/s (target {target_vy:g})")
        return vy - target_vy

    notes: list[str] = []
    for _ in range(max(1, rounds)):
        d = _root_or_keep(
            peak_residual, damping_bounds, 0.5, "contact.damping", notes, current.contact.damping
        )
        current = with_damping(current, d)
        mu = _root_or_keep(
            boundary_residual, mu_bounds, 1e-3, "friction.mu_s", notes, current.friction.mu_s
        )
        if mu != current.friction.mu_s:
            current = with_friction(current, mu)
    peak = leg1_step_peak(vehicle, current)
    boundary = boundary_at_slope(vehicle, 0.0, current)
    figures = {
        "leg1_peak_normal_force_step_n": peak,
        "stability_boundary_flat_mps": math.nan if boundary is None else boundary,
    }
    residuals = {k: figures[k] - FITTING_SET[k] for k in FITTING_SET}
    converged = abs(residuals["leg1_peak_normal_force_step_n"]) <= peak_tolerance_n and (
        abs(residuals["stability_boundary_flat_mps"]) <= boundary_tolerance_mps
    )
    if not converged:
        notes.append(f"residuals {residuals} exceed the tolerances")
        say(f"warning: residuals {residuals} exceed the tolerances")
    return CalibrationResult(
        physics=current,
        fitted={
            "contact.damping": current.contact.damping,
            "friction.mu_s": current.friction.mu_s,
            "friction.mu_m": current.friction.mu_m,
        },
        figures=figures,
        residuals=residuals,
        history=history,
        wall_time_s=time.perf_counter() - start,
        converged=converged,
        notes=notes,
    )


def _root_or_keep(
    fn: Any,
    bounds: tuple[float, float],
    xtol: float,
    name: str,
    notes: list[str],
    keep: float,
) -> float:
    """Brent's root of fn on bounds; without a sign change, ``keep`` (the starting value).

    An end of the interval is no better a value when the figure cannot be reached inside it:
    the residual at the end is only the nearest miss of an unreachable target, and a bound
    is a choice of the search, not of the physics. So the starting value stays, and the note
    says why.
    """
    lo, hi = bounds
    f_lo, f_hi = fn(lo), fn(hi)
    if f_lo == 0.0:
        return float(lo)
    if f_hi == 0.0:
        return float(hi)
    if f_lo * f_hi > 0.0:
        notes.append(
            f"{name}: no root in [{lo:g}, {hi:g}] (residuals {f_lo:+.4g}, {f_hi:+.4g}); "
            f"kept the starting value, {keep:g}"
        )
        return float(keep)
    return float(brentq(fn, lo, hi, xtol=xtol, rtol=1e-6))


__all__ = [
    "FITTING_SET",
    "CalibrationResult",
    "boundary_at_slope",
    "calibrate",
    "landing_is_stable",
    "leg1_step_peak",
]
