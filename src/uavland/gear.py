"""The adaptive landing-gear strategy of the paper (section 3.1), and resting any gear on terrain.

The paper's strategy keeps the fuselage level and the footpads' horizontal positions at
(+-W, +-L) and changes only their depths to H +- Delta H, so that all four footpads touch the
terrain at once. uavland computes this for any terrain: each footpad's contact sphere must
touch the surface below its hinge, which fixes each hinge's height; the fuselage height is
then chosen so that the depths average H (the paper's symmetric H +- Delta H on a step or a
slope), and each leg's inverse kinematics gives its motor targets. On a step or a slope this
is exactly the paper's (+-W, +-L, H +- Delta H); on any other terrain every leg gets its own
depth (beyond the paper).

Limits. The paper states two: ``|Delta H| <= 0.1 m`` and ``|alpha| <= 20 deg``. They disagree at
20 deg: with L = 0.3 m a 20 deg slope needs Delta H = L tan 20 = 0.109 m. uavland applies each
where the paper does: the slope limit to the terrain's slope under the footpads, the height
limit to the height difference of steps (a :class:`~uavland.terrain.Step`, or the step parts
of a :class:`~uavland.terrain.Compound`); on every terrain a leg's depth change may not exceed
the larger of the two (0.109 m), which is what the legs are built to reach. Beyond a limit
:func:`adapt` raises :class:`~uavland.errors.AdaptationError` naming the leg, what it needs and
the limit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavland.errors import AdaptationError, KinematicsError, ParameterError
from uavland.terrain import Compound, Step, Terrain
from uavland.vehicle.model import Vehicle

#: A footpad counts as touching when its clearance is within this [m]: far below any contact
#: penetration of interest (0.1-1 mm) and far above the round-off of the geometry (1e-12 m).
TOUCH_TOLERANCE_M = 1e-9


@dataclass(frozen=True, slots=True)
class Adaptation:
    """The legs' adjustment for one touchdown.

    Attributes:
        touchdown_xy: World (x, y) of the body origin at touchdown [m].
        base_height: World height of the body origin with all footpads touching [m].
        depth_changes: Delta H of each leg [m]: its footpad's depth is H + Delta H (positive
            extends the leg downwards, as on the low side of a step).
        hinge_targets_body: Hinge (contact-sphere centre) of each leg in the body frame [m].
        joint_targets: Motor angles (hip1, hip2, knee) of each leg [rad], shape (4, 3).
        slope_deg: Largest terrain slope under a footpad [deg].
    """

    touchdown_xy: tuple[float, float]
    base_height: float
    depth_changes: NDArray[np.float64]
    hinge_targets_body: NDArray[np.float64]
    joint_targets: NDArray[np.float64]
    slope_deg: float

    def configuration(
        self, vehicle: Vehicle, base_height: float | None = None
    ) -> NDArray[np.float64]:
        """Full configuration: base level above the touchdown point, legs at their targets.

        Args:
            vehicle: The adaptive vehicle the adaptation was made for.
            base_height: Override of the base's world height [m] (e.g. a drop height above
                :attr:`base_height`); default the touchdown height.
        """
        q = vehicle.nominal_configuration()
        q[0:2] = self.touchdown_xy
        q[2] = self.base_height if base_height is None else base_height
        q[3:7] = (0.0, 0.0, 0.0, 1.0)
        for leg in vehicle.legs:
            q[list(leg.motor_idx_q)] = self.joint_targets[leg.number - 1]
        return q

    def motor_targets(self, vehicle: Vehicle) -> NDArray[np.float64]:
        """The targets as a vector over the vehicle's joints (ankles at rest), shape (nq - 7,)."""
        return self.configuration(vehicle)[7:]


def _touchdown(touchdown_point: ArrayLike) -> tuple[float, float]:
    point = np.asarray(touchdown_point, dtype=float).ravel()
    if point.size not in (2, 3) or not np.all(np.isfinite(point)):
        raise ParameterError(
            "touchdown_point", f"must be finite (x, y) [m], got {np.asarray(touchdown_point)!r}"
        )
    return float(point[0]), float(point[1])


def _sphere_rest_height(
    terrain: Terrain, x: NDArray[np.float64], y: NDArray[np.float64], radius: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World height of sphere centres at (x, y) that just touch the terrain, and the normals.

    The contact module measures penetration against the tangent plane at the point below the
    centre, so the same rule is used here: the centre sits r / n_z above the surface (exact on
    planes).
    """
    height, normal = terrain.height_and_normal(x, y)
    return np.asarray(height) + radius / np.asarray(normal)[..., 2], np.asarray(normal)


def _declared_height_difference(terrain: Terrain) -> float | None:
    """Delta H of the step parts of a terrain [m], or None if it has none."""
    if isinstance(terrain, Step):
        return 0.5 * abs(terrain.step_height)
    if isinstance(terrain, Compound):
        steps = [_declared_height_difference(p) for p in terrain.terrains]
        found = [s for s in steps if s is not None]
        return sum(found) if found else None
    return None


def adapt(
    vehicle: Vehicle, terrain: Terrain, touchdown_point: ArrayLike = (0.0, 0.0)
) -> Adaptation:
    """Motor targets that put all four footpads on the terrain at once, fuselage level.

    Args:
        vehicle: The paper's adaptive vehicle (any :class:`Vehicle` with legs and parameters).
        terrain: The landing terrain.
        touchdown_point: World (x, y) of the body origin at touchdown [m].

    Raises:
        AdaptationError: The vehicle has no adjustable legs, or the terrain needs more than
            the gear's limits (message names the leg, the need and the limit).
    """
    params = vehicle.params
    if not vehicle.legs or params is None:
        raise AdaptationError(
            f"vehicle {vehicle.name!r} ({vehicle.gear} gear) has no adjustable legs: the "
            "conventional gear does not adapt; use uavland.gear.rest_on_terrain instead"
        )
    x0, y0 = _touchdown(touchdown_point)
    radius = np.array([f.radius for f in vehicle.footpads])
    soles = np.array([params.footpad_sole_nominal(leg.number) for leg in vehicle.legs])
    hinge_xy = soles[:, :2]
    centre_z, normal = _sphere_rest_height(
        terrain, x0 + hinge_xy[:, 0], y0 + hinge_xy[:, 1], radius
    )

    slopes = np.degrees(np.arccos(np.clip(normal[:, 2], -1.0, 1.0)))
    worst = int(np.argmax(slopes))
    if slopes[worst] > params.max_slope_deg + 1e-9:
        raise AdaptationError(
            f"leg {worst + 1}: the terrain under its footpad slopes {slopes[worst]:.3f} deg; the "
            f"gear adapts to slopes up to {params.max_slope_deg:g} deg",
            leg=worst + 1,
        )
    nominal_centre_body = -params.footpad_h + radius
    base_height = float(np.mean(centre_z - nominal_centre_body))
    depth_changes = nominal_centre_body - (centre_z - base_height)

    step_dh = _declared_height_difference(terrain)
    # The step limit binds only if the footpads straddle the step (some leg must move).
    needed = float(np.max(np.abs(depth_changes)))
    if step_dh is not None and min(step_dh, needed) > params.max_height_difference + 1e-12:
        leg = int(np.argmax(np.abs(depth_changes))) + 1
        raise AdaptationError(
            f"leg {leg}: the step needs a height difference Delta H = {step_dh:.4f} m; the gear "
            f"adapts to |Delta H| <= {params.max_height_difference:g} m",
            leg=leg,
        )
    reach = max(
        params.max_height_difference,
        params.footpad_l * math.tan(math.radians(params.max_slope_deg)),
    )
    for i in np.argsort(-np.abs(depth_changes)):
        if abs(depth_changes[i]) > reach + 1e-12:
            raise AdaptationError(
                f"leg {i + 1}: needs Delta H = {depth_changes[i]:+.4f} m; the legs reach "
                f"|Delta H| <= {reach:.4f} m (the larger of the paper's 0.1 m and L tan 20 deg)",
                leg=int(i) + 1,
            )
    targets = np.column_stack([hinge_xy, centre_z - base_height])
    joints = np.empty((len(vehicle.legs), 3))
    for chain in vehicle.legs:
        try:
            joints[chain.number - 1] = chain.geometry.inverse(targets[chain.number - 1])
        except KinematicsError as exc:
            raise AdaptationError(str(exc), leg=chain.number) from exc
    for arr in (depth_changes, targets, joints):
        arr.setflags(write=False)
    return Adaptation(
        touchdown_xy=(x0, y0),
        base_height=base_height,
        depth_changes=depth_changes,
        hinge_targets_body=targets,
        joint_targets=joints,
        slope_deg=float(slopes.max()),
    )


def footpad_clearances(vehicle: Vehicle, terrain: Terrain, q: ArrayLike) -> NDArray[np.float64]:
    """Distance of each contact sphere above the terrain's tangent plane [m] (negative inside).

    The engine's rule, :meth:`Terrain.sphere_contact <uavland.terrain.Terrain.sphere_contact>`:
    the sphere's centre against the tangent plane at the point of the terrain directly below
    it (or against a step's riser and edge where they are nearer).
    """
    centres = vehicle.footpad_positions(q)
    radius = np.array([f.radius for f in vehicle.footpads])
    depth, _ = terrain.sphere_contact(centres[:, 0], centres[:, 1], centres[:, 2], radius)
    return -np.asarray(depth)


def rest_on_terrain(
    vehicle: Vehicle,
    terrain: Terrain,
    touchdown_point: ArrayLike = (0.0, 0.0),
    q: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Lower a level vehicle onto the terrain until its first footpad touches; return q.

    Works for any gear (the conventional gear lands on whatever footpad reaches the ground
    first, the paper's '1-2-1' or '2-2' forms).

    Args:
        vehicle: Any vehicle.
        terrain: The terrain.
        touchdown_point: World (x, y) of the body origin [m].
        q: Configuration whose joint angles are kept; default the nominal pose.
    """
    x0, y0 = _touchdown(touchdown_point)
    q = vehicle.nominal_configuration() if q is None else np.array(q, dtype=float)
    q[0:3] = (x0, y0, 0.0)
    q[3:7] = (0.0, 0.0, 0.0, 1.0)
    # Clearance is affine in the base height for a level base: (z + c) n_z - r, so one
    # evaluation gives the exact height for planes; iterate for heightfields.
    for _ in range(20):
        clear = footpad_clearances(vehicle, terrain, q)
        centres = vehicle.footpad_positions(q)
        _, normal = terrain.height_and_normal(centres[:, 0], centres[:, 1])
        shift = -(clear / np.asarray(normal)[:, 2])
        q[2] += float(np.max(shift))
        if abs(float(np.min(footpad_clearances(vehicle, terrain, q)))) < TOUCH_TOLERANCE_M:
            break
    return q


def adapted_or_rested(
    vehicle: Vehicle, terrain: Terrain, touchdown_point: Sequence[float] = (0.0, 0.0)
) -> NDArray[np.float64]:
    """The touchdown configuration: adapted legs for the adaptive gear, else rested as it is."""
    if vehicle.legs and vehicle.params is not None:
        return adapt(vehicle, terrain, touchdown_point).configuration(vehicle)
    return rest_on_terrain(vehicle, terrain, touchdown_point)


__all__ = ["Adaptation", "adapt", "adapted_or_rested", "footpad_clearances", "rest_on_terrain"]
