"""uavland: landing dynamics of multirotor UAVs with legged, adaptive landing gear.

The public API is re-exported here::

    import uavland as ul
    vehicle = ul.Vehicle.paper()
    adaptation = ul.adapt(vehicle, ul.Step(step_height=0.05))
"""

from uavland._version import __version__
from uavland.axes import from_paper_axes, paper_roll, to_paper_axes
from uavland.errors import (
    AdaptationError,
    KinematicsError,
    ModelError,
    ParameterError,
    SimulationDiverged,
    TerrainError,
    UavlandError,
)
from uavland.gear import Adaptation, adapt, footpad_clearances, rest_on_terrain
from uavland.terrain import Compound, Flat, Heightfield, Slope, Step, Terrain, parse_terrain
from uavland.vehicle import LegGeometry, Vehicle, VehicleParams, save_urdf, write_urdf

__all__ = [
    "Adaptation",
    "AdaptationError",
    "Compound",
    "Flat",
    "Heightfield",
    "KinematicsError",
    "LegGeometry",
    "ModelError",
    "ParameterError",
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
]
