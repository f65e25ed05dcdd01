"""How a sweep runs (:class:`SweepOptions`), and the one place the old keywords are read.

A sweep's entry points (:func:`~uavland.sweep.boundary.stability_boundary`,
:func:`~uavland.sweep.grid.stability_grid`,
:func:`~uavland.sweep.montecarlo.stability_probability`) take *what* is landed as a
:class:`~uavland.landing.LandingSpec` and *how* the landings run as a :class:`SweepOptions`:

.. code-block:: python

    from uavland.landing import LandingSpec
    from uavland.sweep import SweepOptions, stability_boundary

    result = stability_boundary(
        LandingSpec(gear="conventional", vz=1.2),  # descent at 1.2 m/s
        [0.0, 10.0],  # slopes [deg]
        options=SweepOptions(workers=2, db="boundary.sqlite"),
    )

The twenty keywords they took before (``vehicle``, ``gear``, ``vz``, ``physics``, ``dt``,
``duration``, ``settle_speed``, ``settle_time``; ``executor``, ``workers``, ``scheduler``,
``db``, ``retry_failed``, ``timeout``, ``progress``) still work for one release: they give a
:class:`DeprecationWarning` naming the replacement, and the same results (the same content
keys, so an existing store is reused).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from uavland.errors import ParameterError
from uavland.landing import LandingSpec, vehicle_params
from uavland.physics import Physics
from uavland.sweep.executors import EXECUTORS, SweepExecutor
from uavland.sweep.progress import Progress
from uavland.sweep.runner import DEFAULT_TIMEOUT_S
from uavland.sweep.store import ResultStore
from uavland.sweep.tasks import physics_from_dict
from uavland.vehicle.model import Vehicle
from uavland.vehicle.params import VehicleParams


@dataclass(frozen=True, kw_only=True, slots=True)
class SweepOptions:
    """How a sweep's landings run: where, on how many workers, with which store and budget.

    Attributes:
        executor: ``"processes"`` (default), ``"dask"``, ``"inline"`` or a
            :class:`~uavland.sweep.executors.SweepExecutor`.
        workers: Worker count (default one per core).
        scheduler: Dask scheduler address (``executor="dask"``; None: a local cluster).
        db: Results store (a path or an open :class:`~uavland.sweep.store.ResultStore`);
            rerunning resumes from it.
        retry_failed: Run the store's failed results (error, timeout) once more.
        timeout: Wall-clock budget of one simulation [s] (None: no budget).
        progress: Show a progress bar (None: on an interactive terminal outside CI), or a
            :class:`~uavland.sweep.progress.Progress`.
        speculate: Let a worker that would wait for a search's slowest landing run a landing
            the search will likely ask next (:mod:`uavland.sweep.runner`; the answers are the
            same either way; off spends no work on landings the search never asks).

    Raises:
        ParameterError: An unknown executor, a worker count below 1 or a budget <= 0.
    """

    executor: str | SweepExecutor = "processes"
    workers: int | None = None
    scheduler: str | None = None
    db: str | Path | ResultStore | None = None
    retry_failed: bool = False
    timeout: float | None = DEFAULT_TIMEOUT_S
    progress: bool | Progress | None = None
    speculate: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.executor, SweepExecutor) and self.executor not in EXECUTORS:
            raise ParameterError(
                "executor",
                f"must be one of {', '.join(EXECUTORS)} or a SweepExecutor, got {self.executor!r}",
            )
        if self.workers is not None and (
            isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1
        ):
            raise ParameterError(
                "workers", f"must be an integer >= 1 or None, got {self.workers!r}"
            )
        if self.timeout is not None and (
            isinstance(self.timeout, bool)
            or not isinstance(self.timeout, (int, float))
            or not math.isfinite(self.timeout)
            or self.timeout <= 0.0
        ):
            raise ParameterError("timeout", f"must be > 0 [s] or None, got {self.timeout!r}")
        if not isinstance(self.retry_failed, bool):
            raise ParameterError(
                "retry_failed", f"must be True or False, got {self.retry_failed!r}"
            )
        if not isinstance(self.speculate, bool):
            raise ParameterError("speculate", f"must be True or False, got {self.speculate!r}")


#: The old keywords of a landing, now :class:`~uavland.landing.LandingSpec`'s fields.
SPEC_KEYWORDS = (
    "vehicle",
    "gear",
    "vz",
    "physics",
    "dt",
    "duration",
    "settle_speed",
    "settle_time",
)
#: The old keywords of the run, now :class:`SweepOptions`' fields (``speculate`` came after
#: them: it has no keyword form).
OPTION_KEYWORDS = tuple(f.name for f in fields(SweepOptions) if f.name != "speculate")


def spec_of(
    vehicle: Vehicle | VehicleParams | Mapping[str, Any] | None = None,
    physics: Physics | Mapping[str, Any] | None = None,
    **fields_: Any,
) -> LandingSpec:
    """A :class:`~uavland.landing.LandingSpec` from the objects the old keywords took.

    A paper-style :class:`~uavland.vehicle.model.Vehicle`, its parameters or their dict; a
    :class:`~uavland.physics.Physics` or its dict; the other fields as they are.

    Raises:
        ParameterError: ``gear="adaptive"`` for a vehicle built with another gear, or a bad
            field.
    """
    gear = fields_.get("gear", "adaptive")
    if isinstance(vehicle, Vehicle) and vehicle.gear != gear and gear == "adaptive":
        raise ParameterError("gear", f"'adaptive' was asked for a {vehicle.gear} vehicle")
    if isinstance(vehicle, Mapping):
        vehicle = VehicleParams.from_dict(dict(vehicle))
    if isinstance(physics, Mapping):
        physics = physics_from_dict(physics)
    return LandingSpec(vehicle=vehicle_params(vehicle), physics=physics, **fields_)


def resolve(
    caller: str,
    spec: LandingSpec | Vehicle | VehicleParams | Mapping[str, Any] | None,
    options: SweepOptions | None,
    legacy: Mapping[str, Any],
    *,
    allowed: tuple[str, ...] = (),
) -> tuple[LandingSpec, SweepOptions, dict[str, Any]]:
    """The spec and the options of a call, from the new arguments or the old keywords.

    Args:
        caller: The entry point's name (for the messages).
        spec: Its first argument: a LandingSpec, or (deprecated) the vehicle.
        options: Its ``options``.
        legacy: The other keywords it was given.
        allowed: Keywords of the caller's own, handed back untouched.

    Returns:
        ``(spec, options, rest)``, ``rest`` the ``allowed`` keywords given.

    Raises:
        TypeError: A keyword the caller does not take (as Python's own message).
        ParameterError: Both a spec (or options) and the old keywords it replaces.
    """
    rest = {k: v for k, v in legacy.items() if k in allowed}
    unknown = sorted(set(legacy) - set(SPEC_KEYWORDS) - set(OPTION_KEYWORDS) - set(allowed))
    if unknown:
        raise TypeError(f"{caller}() got an unexpected keyword argument {unknown[0]!r}")
    old_spec = {k: v for k, v in legacy.items() if k in SPEC_KEYWORDS}
    old_options = {k: v for k, v in legacy.items() if k in OPTION_KEYWORDS}
    if spec is not None and not isinstance(spec, LandingSpec):
        if "vehicle" in old_spec:
            raise TypeError(f"{caller}() got multiple values for argument 'vehicle'")
        old_spec["vehicle"] = spec
        spec = None
    if old_spec:
        if spec is not None:
            raise ParameterError(
                ", ".join(sorted(old_spec)), "give either spec= or these keywords, not both"
            )
        warnings.warn(
            f"{caller}(): the keywords {', '.join(sorted(old_spec))} are deprecated; pass "
            "uavland.landing.LandingSpec(...) as the first argument instead",
            DeprecationWarning,
            stacklevel=3,
        )
        spec = spec_of(**old_spec)
    if old_options:
        if options is not None:
            raise ParameterError(
                ", ".join(sorted(old_options)),
                "give either options= or these keywords, not both",
            )
        warnings.warn(
            f"{caller}(): the keywords {', '.join(sorted(old_options))} are deprecated; pass "
            "options=uavland.sweep.SweepOptions(...) instead",
            DeprecationWarning,
            stacklevel=3,
        )
        options = SweepOptions(**old_options)
    if spec is None:
        spec = LandingSpec()
    if not isinstance(spec, LandingSpec):
        raise ParameterError("spec", f"must be a LandingSpec, got {type(spec).__name__}")
    if options is None:
        options = SweepOptions()
    if not isinstance(options, SweepOptions):
        raise ParameterError("options", f"must be a SweepOptions, got {type(options).__name__}")
    return spec, options, rest


__all__ = ["OPTION_KEYWORDS", "SPEC_KEYWORDS", "SweepOptions", "resolve", "spec_of"]
