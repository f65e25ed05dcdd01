"""How the stability boundary at one slope depends on the physical parameters, one at a time.

A gear designer's question ("what does a stiffer absorber, or a higher centre of mass, do to
the speed at which the vehicle tips over?") and the calibration's diagnostic (which unknown
could bring the boundary to the paper's figure?). :func:`boundary_sensitivity` varies each
named parameter over its values, every other parameter at its baseline, and finds the first
stable-to-overturned transition from vy = 0 (as :func:`uavland.calibration.boundary_at_slope`:
a coarse scan, then a bisection) for each variation, all searched together on the sweep's
runner (worker processes or Dask, a results store, timeouts).

Parameters are named ``group.field``:

* ``vehicle.<field>``: a :class:`~uavland.vehicle.params.VehicleParams` field (the paper's
  UAV rebuilt with it, e.g. ``vehicle.fuselage_com_z``);
* ``contact.<field>``, ``friction.<field>``, ``absorber.<field>``, ``servo.<field>``: a field
  of that group of :class:`~uavland.physics.Physics`; ``gravity``.

Two couplings keep a variation valid, and are reported with it: varying ``friction.mu_s``
keeps the baseline's ratio mu_m / mu_s (the Stribeck drop scales with the level), and an
``absorber.stiffness`` at or above the end stops' rate raises ``absorber.stop_stiffness`` to
100 times the new rate. Any other invalid value raises :class:`~uavland.errors.ParameterError`
naming the parameter, before anything runs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from uavland.errors import ParameterError, UavlandError
from uavland.landing import SCAN_MPS, LandingSpec
from uavland.physics import Physics
from uavland.sweep.options import SweepOptions
from uavland.sweep.parameters import apply_parameters
from uavland.sweep.tasks import physics_dict, physics_from_dict
from uavland.sweep.transition import FirstTransition, check_search, first_transitions
from uavland.vehicle.params import VehicleParams, check_gear

#: Parameter groups of :class:`Physics` that a variation may name.
PHYSICS_GROUPS = ("contact", "friction", "absorber", "servo")
#: Default bisection resolution [m/s]: 1 cm/s, enough to rank parameters (the paper quotes
#: 1 mm/s; pass resolution=1e-3 for that, at about 3 more landings per variation).
RESOLUTION_MPS = 0.01
#: Default highest horizontal speed searched [m/s].
VY_MAX_MPS = 6.0
#: The end stops' rate set when a varied absorber rate reaches theirs (times the rate).
STOP_STIFFNESS_FACTOR = 100.0


@dataclass(frozen=True)
class Variation:
    """One parameter at one value (``parameter`` None: the baseline).

    Attributes:
        parameter: ``group.field`` name, or None for the baseline.
        value: The value given.
        adjusted: Other parameters changed with it to keep the set valid (name -> value).
        vehicle: The vehicle's parameters (a plain dict, :meth:`VehicleParams.to_dict`).
        physics: The physics (a plain dict, :meth:`Physics.to_dict`).
    """

    parameter: str | None
    value: float | None
    adjusted: Mapping[str, float]
    vehicle: Mapping[str, Any]
    physics: Mapping[str, Any]


@dataclass(frozen=True)
class SensitivityRow:
    """The boundary found for one variation.

    Attributes:
        parameter: ``group.field`` (None: the baseline).
        value: Its value.
        boundary_mps: The first stable-to-overturned transition [m/s] (signed), or None when
            every speed up to ``vy_max`` stays up.
        adjusted: Parameters changed with it (see the module docstring).
        wall_time_s: Wall time of its search [s].
    """

    parameter: str | None
    value: float | None
    boundary_mps: float | None
    adjusted: Mapping[str, float]
    wall_time_s: float

    def to_dict(self) -> dict[str, Any]:
        """Plain dictionary (JSON-ready)."""
        return {
            "parameter": self.parameter,
            "value": self.value,
            "boundary_mps": self.boundary_mps,
            "adjusted": dict(self.adjusted),
            "wall_time_s": self.wall_time_s,
        }


def parse_variation(text: str) -> tuple[str, list[float]]:
    """``"friction.mu_s=0.6,1,2"`` -> ``("friction.mu_s", [0.6, 1.0, 2.0])``.

    Raises:
        ParameterError: Not ``NAME=V1,V2,...`` with finite numbers.
    """
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep or not name or not values.strip():
        raise ParameterError("--vary", f"must be NAME=V1,V2,..., got {text!r}")
    out = []
    for item in values.split(","):
        try:
            value = float(item)
        except ValueError:
            raise ParameterError(name, f"values must be numbers, got {item.strip()!r}") from None
        if not math.isfinite(value):
            raise ParameterError(name, f"values must be finite, got {item.strip()!r}")
        out.append(value)
    return name, out


def make_variation(
    parameter: str | None,
    value: float | None,
    vehicle: VehicleParams,
    physics: Physics,
) -> Variation:
    """The vehicle and physics of one variation from the baseline (validated).

    Raises:
        ParameterError: An unknown parameter, or a value its class refuses.
    """
    if parameter is None or value is None:
        return Variation(None, None, {}, vehicle.to_dict(), physics.to_dict())
    vehicle, physics, adjusted = apply_parameter(parameter, value, vehicle, physics)
    return Variation(parameter, value, adjusted, vehicle.to_dict(), physics.to_dict())


def apply_parameter(
    parameter: str, value: float, vehicle: VehicleParams, physics: Physics
) -> tuple[VehicleParams, Physics, dict[str, float]]:
    """(vehicle, physics, adjusted) with one parameter set (see the module docstring).

    The parameter is checked here (an existing number field, named in the error); setting it
    is :func:`uavland.sweep.parameters.apply_parameters`, the Monte Carlo's, which also keeps the
    Stribeck ratio mu_m / mu_s. ``adjusted`` is whatever else changed.

    Raises:
        ParameterError: An unknown parameter, or a value its class refuses.
    """
    group, _, name = parameter.partition(".")
    if group == "vehicle" and name:
        _check_number_field(vehicle, parameter, name)
    elif group in PHYSICS_GROUPS and name:
        _check_number_field(getattr(physics, group), parameter, name)
    elif parameter != "gravity":
        raise ParameterError(
            parameter,
            "must be vehicle.<field>, contact.<field>, friction.<field>, absorber.<field>, "
            "servo.<field> or gravity",
        )
    values = {parameter: value}
    if parameter == "absorber.stiffness" and value >= physics.absorber.stop_stiffness:
        values["absorber.stop_stiffness"] = STOP_STIFFNESS_FACTOR * value
    before = _numbers({"vehicle": vehicle.to_dict(), **physics.to_dict()})
    try:
        ph, ve, _ = apply_parameters(physics.to_dict(), vehicle.to_dict(), 0.0, values)
    except ParameterError as exc:
        raise ParameterError(parameter, f"= {value:g} refused: {exc}") from exc
    after = _numbers({"vehicle": ve, **ph})
    adjusted = {k: v for k, v in after.items() if k != parameter and v != before.get(k)}
    return VehicleParams.from_dict(ve), Physics.from_dict(ph), adjusted


def _check_number_field(params: Any, parameter: str, name: str) -> None:
    """Raise unless ``name`` is a number field of the parameter dataclass."""
    fields = {f.name for f in dataclasses.fields(params)}
    if name not in fields:
        raise ParameterError(
            parameter, f"is not a field of {type(params).__name__} (known: {sorted(fields)})"
        )
    current = getattr(params, name)
    if isinstance(current, bool) or not isinstance(current, (int, float)):
        raise ParameterError(parameter, f"is not a number (it is {current!r})")


def _numbers(tree: Mapping[str, Any], prefix: str = "") -> dict[str, float]:
    """The number leaves of a nested dict, keyed ``group.field``."""
    out: dict[str, float] = {}
    for key, value in tree.items():
        if isinstance(value, Mapping):
            out.update(_numbers(value, f"{prefix}{key}."))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[f"{prefix}{key}"] = float(value)
    return out


def boundary_sensitivity(
    variations: Mapping[str, Sequence[float]],
    *,
    slope_deg: float = 0.0,
    sign: int = 1,
    gear: str = "adaptive",
    vehicle: VehicleParams | None = None,
    physics: Physics | None = None,
    baseline: Mapping[str, float] | None = None,
    vy_max: float = VY_MAX_MPS,
    resolution: float = RESOLUTION_MPS,
    scan: float = SCAN_MPS,
    workers: int | None = None,
    progress: Callable[[SensitivityRow], None] | None = None,
    options: SweepOptions | None = None,
) -> list[SensitivityRow]:
    """The boundary at one slope for the baseline and each parameter at each of its values.

    The searches (:func:`uavland.sweep.transition.first_transitions`: a coarse scan, then a
    bisection, as :func:`uavland.calibration.boundary_at_slope`) run together on the sweep's
    runner, each landing classified by :func:`uavland.landing.classify`.

    Args:
        variations: ``group.field`` -> values (see the module docstring).
        slope_deg: The slope [deg].
        sign: +1 for the boundary at positive vy, -1 for the negative one.
        gear: ``"adaptive"`` or ``"conventional"``.
        vehicle: Baseline vehicle parameters (default the paper's UAV).
        physics: Baseline physics (default :meth:`Physics.paper`).
        baseline: Parameters set on that baseline first (``group.field`` -> value), for the
            variations around another point (e.g. ``{"friction.mu_s": 1.2}``).
        vy_max: Highest speed searched, abs(vy) [m/s].
        resolution: Bisection resolution [m/s].
        scan: Coarse scan step [m/s].
        workers: Worker processes (default one per core; 1 runs in this process), when
            ``options`` is not given.
        progress: Called with each row as it is found (in completion order).
        options: How the landings run (:class:`~uavland.sweep.options.SweepOptions`:
            executor, workers, store, budget, progress bar); default processes, or this
            process for ``workers=1``, without a bar. With ``db=`` a rerun resumes.

    Returns:
        The rows, baseline first, then in the order of ``variations`` and their values.

    Raises:
        ParameterError: A bad parameter name or value, or bad settings; checked before any
            simulation runs. A search that meets a failed landing (``error``, ``timeout``) is
            reported as a ``UavlandError`` naming the variation after the others finished.
    """
    check_search(sign, vy_max, resolution, scan)
    gear = check_gear(gear)
    if not (math.isfinite(slope_deg) and 0.0 <= slope_deg < 90.0):
        raise ParameterError("slope_deg", f"must be in [0, 90) [deg], got {slope_deg!r}")
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise ParameterError("workers", f"must be an integer >= 1, got {workers!r}")
    base_vehicle = vehicle if vehicle is not None else VehicleParams()
    base_physics = physics if physics is not None else Physics.paper()
    for parameter, value in (baseline or {}).items():
        base_vehicle, base_physics, _ = apply_parameter(
            parameter, float(value), base_vehicle, base_physics
        )
    physics_dict(base_physics)  # validates
    todo = [make_variation(None, None, base_vehicle, base_physics)]
    for parameter, values in variations.items():
        if isinstance(values, (str, bytes)) or not len(values):
            raise ParameterError(parameter, f"needs a list of values, got {values!r}")
        for value in values:
            todo.append(make_variation(parameter, float(value), base_vehicle, base_physics))
    specs = [
        LandingSpec(
            vehicle=VehicleParams.from_dict(dict(v.vehicle)),
            physics=physics_from_dict(v.physics),
            gear=gear,
        )
        for v in todo
    ]
    rows: list[SensitivityRow | None] = [None] * len(todo)
    errors: list[str] = []

    def record(i: int, found: FirstTransition) -> None:
        v = todo[i]
        for vy, outcome, message in found.failures:
            errors.append(
                f"{v.parameter or 'baseline'} = {v.value}: vy = {vy:g} m/s gave "
                f"{outcome} ({message})"
            )
        row = SensitivityRow(
            v.parameter, v.value, found.boundary_mps, dict(v.adjusted), found.wall_time_s
        )
        rows[i] = row
        if progress is not None and not found.failures:
            progress(row)

    if options is None:
        n = None if workers is None else min(int(workers), len(todo))
        options = SweepOptions(
            executor="inline" if n == 1 else "processes", workers=n, progress=False
        )
    elif workers is not None:
        raise ParameterError("workers", "give either workers= or options=, not both")
    first_transitions(
        specs,
        float(slope_deg),
        sign=sign,
        vy_max=float(vy_max),
        resolution=float(resolution),
        scan=float(scan),
        options=options,
        on_result=record,
    )
    if errors:
        raise UavlandError("the boundary search failed for " + "; ".join(errors))
    return [row for row in rows if row is not None]


def format_sensitivity(
    rows: Sequence[SensitivityRow],
    vy_max: float = VY_MAX_MPS,
    baseline: Mapping[str, float] | None = None,
) -> str:
    """A plain-text table of the rows (``baseline``: the parameters set on it, if any)."""
    lines = []
    if baseline:
        lines.append("baseline: " + ", ".join(f"{k} = {v:g}" for k, v in baseline.items()))
    lines.append(f"{'parameter':<28}{'value':>12}{'boundary [m/s]':>18}  adjusted")
    for row in rows:
        name = row.parameter or "(baseline)"
        value = "" if row.value is None else f"{row.value:g}"
        found = (
            f"{row.boundary_mps:+.3f}" if row.boundary_mps is not None else f"none <= {vy_max:g}"
        )
        extra = ", ".join(f"{k} = {v:g}" for k, v in row.adjusted.items())
        lines.append(f"{name:<28}{value:>12}{found:>18}  {extra}".rstrip())
    return "\n".join(lines)


def sensitivity_dataframe(rows: Sequence[SensitivityRow]) -> Any:
    """The rows of :func:`boundary_sensitivity` as a :class:`pandas.DataFrame`.

    One row per variation, in the given order: ``parameter`` (None for the baseline),
    ``value``, ``boundary_mps`` (NaN when nothing overturned up to ``vy_max``),
    ``wall_time_s``, and one column ``adjusted_<group.field>`` per parameter that a
    variation changed with it (NaN in the rows that did not). ``pip install 'uavland[data]'``.

    Raises:
        ParameterError: pandas is not installed.
    """
    from uavland._optional import import_pandas

    pd = import_pandas("sensitivity_dataframe")
    adjusted = sorted({name for row in rows for name in row.adjusted})
    records = [
        {
            "parameter": row.parameter,
            "value": math.nan if row.value is None else float(row.value),
            "boundary_mps": math.nan if row.boundary_mps is None else float(row.boundary_mps),
            "wall_time_s": float(row.wall_time_s),
            **{f"adjusted_{name}": float(row.adjusted.get(name, math.nan)) for name in adjusted},
        }
        for row in rows
    ]
    columns = ["parameter", "value", "boundary_mps", "wall_time_s"]
    return pd.DataFrame(records, columns=columns + [f"adjusted_{n}" for n in adjusted])
