"""The vehicle: parameters, URDF writer, Pinocchio model and leg kinematics."""

from uavland.vehicle.kinematics import LegGeometry, leg_geometries
from uavland.vehicle.model import AbsorberMount, Footpad, Leg, Vehicle
from uavland.vehicle.params import LEG_CORNERS, N_LEGS, VehicleParams
from uavland.vehicle.urdf import save_urdf, write_urdf

__all__ = [
    "LEG_CORNERS",
    "N_LEGS",
    "AbsorberMount",
    "Footpad",
    "Leg",
    "LegGeometry",
    "Vehicle",
    "VehicleParams",
    "leg_geometries",
    "save_urdf",
    "write_urdf",
]
