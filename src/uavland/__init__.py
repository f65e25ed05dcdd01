"""uavland: landing dynamics of multirotor UAVs with legged, adaptive landing gear.

The public API is re-exported here::

    import uavland as ul
    vehicle = ul.Vehicle.paper()
    adaptation = ul.adapt(vehicle, ul.Step(step_height=0.05))
    result = ul.drop_test(vehicle, ul.Step(step_height=0.05), vz=1.5)
    result.metrics["peak_normal_force_n"]
"""

import sys as _sys

from uavland import _jitcache
from uavland._version import __version__
from uavland.absorber import AbsorberParams
from uavland.actuators import ServoParams
from uavland.axes import from_paper_axes, paper_roll, to_paper_axes
from uavland.contact import ContactParams, FrictionParams
from uavland.controllers import StandingController
from uavland.errors import (
    AdaptationError,
    KinematicsError,
    ModelError,
    ParameterError,
    PhysicsMismatchWarning,
    SimulationDiverged,
    TerrainError,
    UavlandError,
)
from uavland.gear import Adaptation, adapt, footpad_clearances, rest_on_terrain
from uavland.landing import LandingSpec, classify
from uavland.physics import Physics
from uavland.scenarios import LandingResult, drop_test, land, landing_case
from uavland.simulation import ServoCommand, Simulation, State
from uavland.stability import stability_distance, stability_history
from uavland.terrain import Compound, Flat, Heightfield, Slope, Step, Terrain, parse_terrain
from uavland.trajectory import Trajectory
from uavland.vehicle import LegGeometry, Vehicle, VehicleParams, save_urdf, write_urdf

# Before any compiled function runs: drop numba's cached copies if a compiled module changed.
_jitcache.refresh(
    [_sys.modules[name] for name in _jitcache.COMPILED_MODULES + _jitcache.LAYOUT_MODULES]
)

#: Names served by uavland.sweep, imported on first use (the sweep machinery: executors,
#: the SQLite store, Dask glue) so that ``import uavland`` stays light.
_SWEEP_NAMES = (
    "BoundaryResult",
    "GridResult",
    "LandingEnvelope",
    "ProbabilityMap",
    "ResultStore",
    "SweepOptions",
    "stability_boundary",
    "stability_grid",
    "stability_probability",
)


def __getattr__(name: str) -> object:
    if name in _SWEEP_NAMES:
        from uavland import sweep

        value = getattr(sweep, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'uavland' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_SWEEP_NAMES))


__all__ = [
    "AbsorberParams",
    "ContactParams",
    "FrictionParams",
    "LandingResult",
    "Physics",
    "ServoParams",
    "ServoCommand",
    "StandingController",
    "Simulation",
    "State",
    "Trajectory",
    "drop_test",
    "land",
    "LandingSpec",
    "classify",
    "landing_case",
    "stability_distance",
    "stability_history",
    "Adaptation",
    "AdaptationError",
    "Compound",
    "Flat",
    "Heightfield",
    "KinematicsError",
    "LegGeometry",
    "ModelError",
    "ParameterError",
    "PhysicsMismatchWarning",
    "SimulationDiverged",
    "Slope",
    "Step",
    "Terrain",
    "TerrainError",
    "UavlandError",
    "Vehicle",
    "VehicleParams",
    "__version__",
    "adapt",
    "footpad_clearances",
    "from_paper_axes",
    "paper_roll",
    "parse_terrain",
    "rest_on_terrain",
    "save_urdf",
    "to_paper_axes",
    "write_urdf",
    *_SWEEP_NAMES,
]
