"""Sweep tasks: pure, picklable descriptions of one simulation, keyed by their content.

A task is a small frozen dataclass of plain values. Its **content key** is the SHA-256 of
its canonical JSON (sorted keys, no blanks, ``repr`` floats): the vehicle's parameters, the
physics, the gear, the point (slope, vy), the descent speed, the time step, the early-stop
rule, uavland's version and the engine's numerics revision
(:data:`uavland.constants.ENGINE_REVISION`). Two tasks with the same key are the same
computation, so a results store can hand back a result instead of running it again; a new
uavland version or engine revision gives new keys, so results of an older engine are never
mixed in.

A task's **family** is the same hash without the point: all the points of one map share it.

Workers run :func:`execute`, which never raises: whatever happens becomes a :class:`Result`
with an outcome (:data:`~uavland.landing.OUTCOMES`), a message and the wall time.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import logging
import math
import os
import signal
import socket
import threading
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from uavland._version import __version__
from uavland.constants import ENGINE_REVISION
from uavland.errors import (
    AdaptationError,
    ParameterError,
    SimulationDiverged,
    StableStepWarning,
    TaskTimeout,
)
from uavland.landing import (
    BEYOND_LIMIT,
    DIVERGED,
    DURATION_S,
    ERROR,
    OUTCOMES,
    SETTLE_SPEED,
    SETTLE_TIME_S,
    TIMEOUT,
    LandingSpec,
    check_landing_settings,
    classify,
)
from uavland.physics import Physics
from uavland.simulation import DEFAULT_DT
from uavland.vehicle.model import Vehicle
from uavland.vehicle.params import VehicleParams, check_gear

log = logging.getLogger("uavland.sweep")

#: VehicleParams fields that are not physics (left out of the content key).
_NOT_PHYSICS = ("provenance",)
#: Vehicles and physics a worker keeps built, by their canonical JSON (a map uses one or a
#: few; Monte Carlo uses one per sample).
_CACHE_SIZE = 64


def _plain(value: Any) -> Any:
    """Tuples to lists, -0.0 to 0.0, numpy scalars to Python: a canonical JSON value."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float) or hasattr(value, "__float__"):
        x = float(value)
        if not math.isfinite(x):
            raise ParameterError("task", f"inputs must be finite numbers, got {x!r}")
        return 0.0 if x == 0.0 else x
    raise ParameterError("task", f"inputs must be plain values, got {type(value).__name__}")


def canonical_json(value: Any) -> str:
    """The canonical JSON text of plain values (the text a content key hashes)."""
    return json.dumps(_plain(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def content_key(value: Any) -> str:
    """SHA-256 (hex) of the canonical JSON of ``value``."""
    return hashlib.sha256(canonical_json(value).encode()).hexdigest()


# ----------------------------------------------------------------------------- parameters
def physics_from_dict(data: Mapping[str, Any]) -> Physics:
    """Rebuild a :class:`Physics` from :meth:`Physics.to_dict` (:meth:`Physics.from_dict`)."""
    return Physics.from_dict(data)


def vehicle_params_dict(vehicle: Vehicle | VehicleParams | Mapping[str, Any] | None) -> dict:
    """The physical parameters of a vehicle as a plain dict (None: the paper's UAV)."""
    if vehicle is None:
        params = VehicleParams()
    elif isinstance(vehicle, VehicleParams):
        params = vehicle
    elif isinstance(vehicle, Vehicle):
        if vehicle.params is None:
            raise ParameterError(
                "vehicle",
                f"{vehicle.name!r} has no VehicleParams: a sweep rebuilds the vehicle in each "
                "worker from its parameters (use Vehicle.paper(params=...))",
            )
        params = vehicle.params
    elif isinstance(vehicle, Mapping):
        params = VehicleParams.from_dict(dict(vehicle))
    else:
        raise ParameterError("vehicle", f"must be a Vehicle or VehicleParams, got {vehicle!r}")
    data = params.to_dict()
    for name in _NOT_PHYSICS:
        data.pop(name, None)
    return _plain(data)


def physics_dict(physics: Physics | Mapping[str, Any] | None) -> dict:
    """The physics as a plain dict (None: :meth:`Physics.paper`)."""
    if physics is None:
        physics = Physics.paper()
    elif isinstance(physics, Mapping):
        physics = physics_from_dict(physics)
    if not isinstance(physics, Physics):
        raise ParameterError("physics", f"must be a Physics, got {physics!r}")
    return _plain(physics.to_dict())


class _Lru:
    """A tiny least-recently-used cache of built objects, per worker process."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.items: dict[str, Any] = {}
        self.lock = threading.Lock()

    def get(self, key: str, build: Callable[[], Any]) -> Any:
        with self.lock:
            if key in self.items:
                value = self.items.pop(key)
                self.items[key] = value
                return value
        value = build()
        with self.lock:
            self.items[key] = value
            while len(self.items) > self.size:
                self.items.pop(next(iter(self.items)))
        return value


_PARAMS = _Lru(_CACHE_SIZE)
_PHYSICS = _Lru(_CACHE_SIZE)


# ----------------------------------------------------------------------------------- tasks
@runtime_checkable
class Task(Protocol):
    """What the runner needs of a task."""

    @property
    def key(self) -> str:
        """Content key (SHA-256 hex)."""
        ...

    @property
    def family(self) -> str:
        """Key of the inputs without the point (slope, vy)."""
        ...

    @property
    def slope_deg(self) -> float:
        """Slope of the point [deg]."""
        ...

    @property
    def vy(self) -> float:
        """Horizontal speed of the point [m/s]."""
        ...

    def inputs(self) -> dict[str, Any]:
        """Everything the key hashes, as plain values."""
        ...

    def run(self, deadline: float | None = None) -> tuple[str, dict[str, Any]]:
        """Compute the outcome and metrics (in a worker)."""
        ...


def _point_free(inputs: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in inputs.items() if k not in ("slope_deg", "vy_mps")}


class _Keyed:
    """What both task kinds share: the content key and the family, from ``inputs()``."""

    __slots__ = ()
    _key: str
    _family: str

    def inputs(self) -> dict[str, Any]:  # pragma: no cover - every task defines it
        raise NotImplementedError

    def _set_keys(self) -> None:
        """Hash the inputs once (in ``__post_init__``, the task being frozen)."""
        inputs = self.inputs()
        object.__setattr__(self, "_key", content_key(inputs))
        object.__setattr__(self, "_family", content_key(_point_free(inputs)))

    @property
    def key(self) -> str:
        """Content key (SHA-256 hex of :meth:`inputs`)."""
        return self._key

    @property
    def family(self) -> str:
        """Key of the inputs without the point."""
        return self._family


@dataclass(frozen=True, kw_only=True, slots=True)
class LandingTask(_Keyed):
    """One landing from touchdown (see :func:`~uavland.landing.classify`).

    Build it with :meth:`create`; the vehicle and the physics are held as canonical JSON so
    the task stays small, hashable and the same in every process.

    Attributes:
        slope_deg: Slope angle [deg], rising towards +y.
        vy: Horizontal speed along +y [m/s].
        vz: Descent speed at touchdown [m/s], positive down.
        gear: ``"adaptive"`` or ``"conventional"``.
        vehicle_json: Canonical JSON of the vehicle's parameters.
        physics_json: Canonical JSON of the physics.
        dt: Time step [s].
        duration: Longest simulated time [s].
        settle_speed: Early-stop settling speed [m/s or rad/s].
        settle_time: Early-stop settling time [s].
        certify: Stop as stable as soon as the energy certificate holds (docs/boundary.rst).
        version: uavland's version (part of the key).
    """

    slope_deg: float
    vy: float
    vz: float = 1.5
    gear: str = "adaptive"
    vehicle_json: str = ""
    physics_json: str = ""
    dt: float = DEFAULT_DT
    duration: float = DURATION_S
    settle_speed: float = SETTLE_SPEED
    settle_time: float = SETTLE_TIME_S
    certify: bool = True
    version: str = __version__
    _key: str = field(default="", init=False, repr=False, compare=False)
    _family: str = field(default="", init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("slope_deg", "vy"):
            value = getattr(self, name)
            if isinstance(value, bool) or not math.isfinite(float(value)):
                raise ParameterError(name, f"must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value) + 0.0)
        # the validation of LandingSpec: a task is a spec at a point
        numbers = check_landing_settings(
            vz=self.vz,
            dt=self.dt,
            duration=self.duration,
            settle_speed=self.settle_speed,
            settle_time=self.settle_time,
            certify=self.certify,
        )
        for name, value in numbers.items():
            object.__setattr__(self, name, value)
        check_gear(self.gear)
        if not self.vehicle_json:
            object.__setattr__(self, "vehicle_json", canonical_json(vehicle_params_dict(None)))
        if not self.physics_json:
            object.__setattr__(self, "physics_json", canonical_json(physics_dict(None)))
        self._set_keys()

    @classmethod
    def create(
        cls,
        slope_deg: float,
        vy: float,
        *,
        vehicle: Vehicle | VehicleParams | Mapping[str, Any] | None = None,
        physics: Physics | Mapping[str, Any] | None = None,
        **kwargs: Any,
    ) -> LandingTask:
        """A task from objects (vehicle and physics default to the paper's)."""
        return cls(
            slope_deg=slope_deg,
            vy=vy,
            vehicle_json=canonical_json(vehicle_params_dict(vehicle)),
            physics_json=canonical_json(physics_dict(physics)),
            **kwargs,
        )

    @classmethod
    def from_spec(cls, spec: LandingSpec, slope_deg: float, vy: float) -> LandingTask:
        """The task of a landing spec at a point (the key :meth:`create` gives it)."""
        return cls.create(
            slope_deg,
            vy,
            vehicle=spec.vehicle,
            physics=spec.physics,
            gear=spec.gear,
            vz=spec.vz,
            dt=spec.dt,
            duration=spec.duration,
            settle_speed=spec.settle_speed,
            settle_time=spec.settle_time,
            certify=spec.certify,
        )

    @property
    def spec(self) -> LandingSpec:
        """The landing without its point (its vehicle and physics built once per process)."""
        return LandingSpec(
            vehicle=_PARAMS.get(
                self.vehicle_json, lambda: VehicleParams.from_dict(json.loads(self.vehicle_json))
            ),
            physics=self.physics(),
            gear=check_gear(self.gear),
            vz=self.vz,
            dt=self.dt,
            duration=self.duration,
            settle_speed=self.settle_speed,
            settle_time=self.settle_time,
            certify=self.certify,
        )

    def inputs(self) -> dict[str, Any]:
        """Everything the key hashes."""
        return {
            "kind": "landing",
            "slope_deg": self.slope_deg,
            "vy_mps": self.vy,
            "vz_mps": self.vz,
            "gear": self.gear,
            "vehicle": json.loads(self.vehicle_json),
            "physics": json.loads(self.physics_json),
            "dt_s": self.dt,
            "duration_s": self.duration,
            "settle_speed": self.settle_speed,
            "settle_time_s": self.settle_time,
            "version": self.version,
            "engine_revision": ENGINE_REVISION,
            # only when on: a landing without the certificate keeps the key it always had
            **({"certify": True} if self.certify else {}),
        }

    def with_point(self, slope_deg: float, vy: float) -> LandingTask:
        """The same landing at another point."""
        return LandingTask(
            slope_deg=slope_deg,
            vy=vy,
            vz=self.vz,
            gear=self.gear,
            vehicle_json=self.vehicle_json,
            physics_json=self.physics_json,
            dt=self.dt,
            duration=self.duration,
            settle_speed=self.settle_speed,
            settle_time=self.settle_time,
            certify=self.certify,
            version=self.version,
        )

    def vehicle(self) -> Vehicle:
        """The vehicle (built once per worker process)."""
        return self.spec.built_vehicle()

    def physics(self) -> Physics:
        """The physics (built once per worker process)."""
        return _PHYSICS.get(
            self.physics_json, lambda: physics_from_dict(json.loads(self.physics_json))
        )

    def run(self, deadline: float | None = None) -> tuple[str, dict[str, Any]]:
        """Simulate the landing; the outcome and its metrics."""
        timeout = None if deadline is None else max(deadline - time.perf_counter(), 0.0)
        return classify(self.spec, self.slope_deg, self.vy, timeout=timeout)


@dataclass(frozen=True, kw_only=True, slots=True)
class FunctionTask(_Keyed):
    """A point evaluated by any importable function: ``f(slope_deg, vy, **params)``.

    The function returns an outcome (one of :data:`~uavland.landing.OUTCOMES`), a bool
    (True: stable) or a pair (outcome, metrics dict). It is named by its import path
    (``"package.module:function"``) so that the task stays plain and workers import it. The
    analytic maps of :mod:`uavland.sweep.synthetic` exercise the search and the machinery.

    Attributes:
        function: Import path ``"module:qualname"``.
        slope_deg: Slope [deg].
        vy: Horizontal speed [m/s].
        params_json: Canonical JSON of the keyword arguments.
        version: uavland's version (part of the key).
    """

    function: str
    slope_deg: float
    vy: float
    params_json: str = "{}"
    version: str = __version__
    _key: str = field(default="", init=False, repr=False, compare=False)
    _family: str = field(default="", init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if ":" not in self.function:
            raise ParameterError(
                "function", f"must be an import path 'module:name', got {self.function!r}"
            )
        object.__setattr__(self, "slope_deg", float(self.slope_deg) + 0.0)
        object.__setattr__(self, "vy", float(self.vy) + 0.0)
        self._set_keys()

    @classmethod
    def create(cls, function: str, slope_deg: float, vy: float, **params: Any) -> FunctionTask:
        """A task calling ``function(slope_deg, vy, **params)``."""
        return cls(
            function=function, slope_deg=slope_deg, vy=vy, params_json=canonical_json(params)
        )

    def inputs(self) -> dict[str, Any]:
        """Everything the key hashes."""
        return {
            "kind": "function",
            "function": self.function,
            "slope_deg": self.slope_deg,
            "vy_mps": self.vy,
            "params": json.loads(self.params_json),
            "version": self.version,
        }

    def with_point(self, slope_deg: float, vy: float) -> FunctionTask:
        """The same function at another point."""
        return FunctionTask(
            function=self.function,
            slope_deg=slope_deg,
            vy=vy,
            params_json=self.params_json,
            version=self.version,
        )

    def run(self, deadline: float | None = None) -> tuple[str, dict[str, Any]]:
        """Call the function and normalise what it returns."""
        module, _, name = self.function.partition(":")
        fn: Any = importlib.import_module(module)
        for part in name.split("."):
            fn = getattr(fn, part)
        value = fn(self.slope_deg, self.vy, **json.loads(self.params_json))
        metrics: dict[str, Any] = {}
        if isinstance(value, tuple):
            value, metrics = value
        if isinstance(value, bool):
            value = "stable" if value else "overturned"
        if value not in OUTCOMES:
            raise ParameterError("outcome", f"must be one of {OUTCOMES}, got {value!r}")
        return str(value), dict(metrics)


# ---------------------------------------------------------------------------------- results
@dataclass(frozen=True, slots=True)
class Result:
    """What one task gave.

    Attributes:
        key: The task's content key.
        outcome: One of :data:`~uavland.landing.OUTCOMES`.
        metrics: Plain values (see :func:`~uavland.landing.classify`).
        message: Why, for ``error``, ``timeout``, ``diverged`` and ``beyond adaptation limit``.
        wall_time_s: Wall time of the task in its worker [s].
        worker: ``host:pid`` of the worker.
        attempts: How many times it was run (a failed task retried counts twice).
        reused: Taken from the results store, not run in this sweep.
    """

    key: str
    outcome: str
    metrics: dict[str, Any] = field(default_factory=dict)
    message: str | None = None
    wall_time_s: float = 0.0
    worker: str = ""
    attempts: int = 1
    reused: bool = False

    @property
    def stable(self) -> bool:
        """Whether the landing was stable."""
        return self.outcome == "stable"


def _worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


class _Alarm:
    """SIGALRM after ``seconds`` of wall time, raised as TaskTimeout (main thread only)."""

    def __init__(self, seconds: float | None, nominal: float | None = None) -> None:
        self.seconds = seconds
        self.nominal = seconds if nominal is None else nominal
        self.active = (
            seconds is not None
            and seconds > 0.0
            and hasattr(signal, "setitimer")
            and threading.current_thread() is threading.main_thread()
        )
        self.previous: Any = None

    def _fire(self, signum: int, frame: Any) -> None:
        raise TaskTimeout(f"the task ran past its wall-clock budget of {self.nominal:g} s")

    def __enter__(self) -> _Alarm:
        if self.active:
            self.previous = signal.signal(signal.SIGALRM, self._fire)
            signal.setitimer(signal.ITIMER_REAL, float(self.seconds))  # type: ignore[arg-type]
        return self

    def __exit__(self, *exc: object) -> None:
        if self.active:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, self.previous)


def execute(task: Task, timeout: float | None = None) -> Result:
    """Run one task and never raise: the worker's entry point.

    Args:
        task: The task.
        timeout: Wall-clock budget [s]: the simulation checks it at every logged sample, and
            in a process's main thread a SIGALRM also cuts code that does not check (a hang).
    """
    start = time.perf_counter()
    deadline = None if timeout is None else start + timeout
    message: str | None = None
    metrics: dict[str, Any] = {}
    try:
        # The simulation checks the deadline itself; the alarm, a little later, cuts the rest.
        alarm = _Alarm(None if timeout is None else timeout + 0.5, timeout)
        with alarm, warnings.catch_warnings():
            warnings.simplefilter("ignore", StableStepWarning)
            outcome, metrics = task.run(deadline)
        message = metrics.pop("message", None)
    except TaskTimeout as exc:
        outcome, message = TIMEOUT, str(exc)
    except AdaptationError as exc:
        outcome, message = BEYOND_LIMIT, str(exc)
    except SimulationDiverged as exc:
        outcome, message = DIVERGED, f"{type(exc).__name__}: {exc}"
    except Exception as exc:  # noqa: BLE001 - a failed task is recorded, never raised
        outcome, message = ERROR, f"{type(exc).__name__}: {exc}"
    return Result(
        key=task.key,
        outcome=outcome,
        metrics=_plain(metrics),
        message=message,
        wall_time_s=time.perf_counter() - start,
        worker=_worker_name(),
    )


def warm_up() -> str:
    """Load the compiled kernel and build the paper's vehicle in this process (a worker).

    The numba kernel compiles, or loads from its cache, once per process (a few seconds
    the first time); a sweep warms every worker before it starts its clock.
    """
    execute(LandingTask.create(0.0, 0.0, duration=0.01))
    return _worker_name()


__all__ = [
    "FunctionTask",
    "LandingTask",
    "Result",
    "Task",
    "canonical_json",
    "content_key",
    "execute",
    "physics_dict",
    "physics_from_dict",
    "vehicle_params_dict",
    "warm_up",
]
