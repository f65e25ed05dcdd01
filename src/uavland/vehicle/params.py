"""Parameters of the paper's UAV and its four-legged adaptive landing gear.

The paper (Table 1, section 3.1) gives the masses, the footpad layout (W, L, H) and the limits
of the leg adjustment. It gives no lengths, shapes or inertias of the links, no shock-absorber
geometry and no footpad size. uavland chooses these once, here, with the reason for each value
in the field's comment; ``docs/model.rst`` repeats them as a table.

How the leg geometry was chosen: the footpad must reach (+-W, +-L, H) at the nominal pose and
H +- 0.11 m at the adjustment limit (a 20 degree slope needs L tan 20 = 0.109 m) while staying
below 90 % of the leg's full reach, so that the inverse kinematics stays far from its
singularity. A spider-like leg with the femur 20 degrees up, the tibia near vertical and the
metatarsus 45 degrees down and outwards does this with the lengths below, and gives the vertical
footpad load a lever of about 7 cm about the ankle, which the slant absorber balances with a
lever of about 6 cm (close to the human ankle's ratio that the paper imitates).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any, Literal, cast

from uavland.errors import ParameterError

#: A landing gear of the paper's UAV: ``"adaptive"`` (jointed legs, adapted to the terrain) or
#: ``"conventional"`` (the legs frozen at the nominal pose: four rigid fulcrums).
GearName = Literal["adaptive", "conventional"]
#: Every :data:`GearName`.
GEARS: tuple[GearName, ...] = ("adaptive", "conventional")


def check_gear(gear: object, name: str = "gear") -> GearName:
    """The gear name, checked: the one validation of a gear everywhere uavland takes one.

    Args:
        gear: ``"adaptive"`` or ``"conventional"``.
        name: The input's name in the error.

    Raises:
        ParameterError: Anything else.
    """
    if gear == "adaptive" or gear == "conventional":
        return cast(GearName, gear)
    raise ParameterError(name, f"must be 'adaptive' or 'conventional', got {gear!r}")


#: Number of legs of the paper's gear.
N_LEGS = 4

#: Corner of each leg in uavland's body axes (sign of x, sign of y), legs numbered 1 to 4.
#: Legs 1 and 2 are on the -y side (the low side of a slope rising towards +y), legs 3 and 4 on
#: the +y side; going 1-2-3-4 runs counter-clockwise seen from above, so that the paper's
#: stability distances (eq. 5) of a centre of mass inside the footprint are positive. In the
#: paper's axes (X_b = -x) leg 1 sits at (+W, -L), leg 2 at (-W, -L), leg 3 at (-W, +L) and
#: leg 4 at (+W, +L).
LEG_CORNERS: tuple[tuple[int, int], ...] = ((-1, -1), (1, -1), (1, 1), (-1, 1))


def _is_number(value: object) -> bool:
    """A real number, not a bool (True is not a 1 kg fuselage)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _positive(name: str, value: float) -> None:
    if not (_is_number(value) and math.isfinite(value) and value > 0.0):
        raise ParameterError(name, f"must be a finite number > 0, got {value!r}")


def _non_negative(name: str, value: float) -> None:
    if not (_is_number(value) and math.isfinite(value) and value >= 0.0):
        raise ParameterError(name, f"must be a finite number >= 0, got {value!r}")


def _finite(name: str, value: float) -> None:
    if not (_is_number(value) and math.isfinite(value)):
        raise ParameterError(name, f"must be a finite number, got {value!r}")


def _range_deg(name: str, value: tuple[float, float], lo: float, hi: float) -> None:
    if len(value) != 2 or not all(math.isfinite(v) for v in value):
        raise ParameterError(name, f"must be a pair (lower, upper) of finite angles, got {value!r}")
    if not (lo <= value[0] < value[1] <= hi):
        raise ParameterError(
            name, f"must satisfy {lo} <= lower < upper <= {hi} [deg], got {value!r}"
        )


@dataclass(frozen=True, kw_only=True, slots=True)
class VehicleParams:
    """Masses, layout and geometry of a four-legged adaptive-gear UAV.

    Lengths are in metres, masses in kilograms, angles in degrees (suffix ``_deg``). The
    defaults are the paper's UAV: the Table 1 masses and the section 3.1 layout exactly, and
    documented choices for what the paper leaves open.

    Attributes:
        fuselage_mass: Fuselage with controllers and batteries lumped in [kg] (Table 1: 16).
        hip_arm_mass: Each hip arm [kg] (Table 1: 0.2).
        femur_mass: Each femur arm [kg] (Table 1: 0.4).
        tibia_mass: Each tibia arm [kg] (Table 1: 0.4).
        metatarsus_mass: Each metatarsus arm [kg] (Table 1: 0.3).
        absorber_mass: Each shock absorber [kg] (Table 1: 0.1).
        footpad_mass: Each footpad [kg] (Table 1: 0.1).
        motor_mass: Each of the twelve joint motors [kg] (Table 1: 0.9).
        footpad_w: The paper's W, footpad offset along x at the nominal pose [m] (0.2).
        footpad_l: The paper's L, footpad offset along y at the nominal pose [m] (0.3).
        footpad_h: The paper's H, depth of the footpad's sole below the body origin at the
            nominal pose [m] (0.4).
        max_height_difference: Limit ``|Delta H|`` of the leg adjustment on a step [m] (0.1).
        max_slope_deg: Limit ``|alpha|`` of the leg adjustment on a slope [deg] (20).
        fuselage_size: Fuselage box (length x, width y, height z) [m]; chosen: a 0.36 m square
            frame of 0.16 m height, the size of a 30 kg-class multirotor's central body.
        fuselage_com_z: Height of the fuselage's centre of mass above the body origin [m];
            chosen: 0 (the box's centre). The paper lumps controllers and batteries "as a mass
            block inside the fuselage" without saying where; this sets the vehicle's centre of
            mass height, which decides how easily it tips.
        hip_attach_radius: Horizontal distance of each hip joint 1 from the body origin, along
            the leg's diagonal [m]; chosen so the nominal pose has the femur 20 deg up.
        hip_attach_z: Height of the hip joints in the body frame [m]; chosen: just below the
            fuselage box, where the motor mounts sit.
        hip_arm_length: Hip joint 1 to hip joint 2 [m]; chosen: one motor's width apart.
        femur_length: Hip joint 2 to the knee [m]; chosen (see the module docstring).
        tibia_length: Knee to the ankle [m]; chosen.
        metatarsus_length: Ankle to the footpad's ball hinge [m]; chosen.
        footpad_radius: Distance from the ball hinge to the footpad's sole, the radius of the
            equivalent contact sphere [m]; chosen: 3 cm, a typical pad thickness plus hinge.
        link_radius: Radius of the tubular arms (inertia and visuals) [m]; chosen: 12 mm.
        motor_radius: Radius of a joint motor, modelled as a cylinder on the joint axis [m];
            chosen: 35 mm, a 0.9 kg brushless servo.
        motor_length: Length of a joint motor along its axis [m]; chosen: 60 mm.
        ankle_rest_deg: Ankle angle with the absorber at full extension, where the unloaded leg
            rests on the absorber's extension stop [deg]; chosen: -50 (the metatarsus bent 50
            deg outwards from the tibia's line).
        absorber_tibia_attach: Absorber's upper attachment on the tibia: (distance from the
            ankle towards the knee, offset to the leg's outer side) [m]; chosen.
        absorber_metatarsus_attach: Absorber's lower attachment on the metatarsus: (distance
            from the ankle, offset to the upper side) [m]; chosen.
        absorber_max_stroke: Compression stroke at the absorber's inner end stop [m]; chosen:
            30 mm, about 30 deg of ankle travel.
        hip1_limits_deg: Range of hip joint 1 (leg yaw) [deg]; chosen.
        hip2_limits_deg: Range of hip joint 2 (femur pitch, positive lowers the femur) [deg].
        knee_limits_deg: Range of the knee [deg].
        ankle_limits_deg: Range of the passive ankle joint [deg]; must contain ankle_rest_deg.
            The absorber's end stops normally limit it first; these are the hard limits.
        motor_torque_limit: Peak torque of each joint motor [N m]; chosen: 60, a geared
            servo of 0.9 kg.
        motor_speed_limit: Peak speed of each joint motor [rad/s]; chosen.
    """

    # Table 1, exactly.
    fuselage_mass: float = 16.0
    hip_arm_mass: float = 0.2
    femur_mass: float = 0.4
    tibia_mass: float = 0.4
    metatarsus_mass: float = 0.3
    absorber_mass: float = 0.1
    footpad_mass: float = 0.1
    motor_mass: float = 0.9
    # Section 3.1, exactly.
    footpad_w: float = 0.2
    footpad_l: float = 0.3
    footpad_h: float = 0.4
    max_height_difference: float = 0.1
    max_slope_deg: float = 20.0
    # Not in the paper: chosen, see each attribute's description.
    fuselage_size: tuple[float, float, float] = (0.36, 0.36, 0.16)
    fuselage_com_z: float = 0.0
    hip_attach_radius: float = 0.112
    hip_attach_z: float = -0.095
    hip_arm_length: float = 0.05
    femur_length: float = 0.16
    tibia_length: float = 0.26
    metatarsus_length: float = 0.10
    footpad_radius: float = 0.03
    link_radius: float = 0.012
    motor_radius: float = 0.035
    motor_length: float = 0.06
    ankle_rest_deg: float = -50.0
    absorber_tibia_attach: tuple[float, float] = (0.10, 0.03)
    absorber_metatarsus_attach: tuple[float, float] = (0.06, 0.025)
    absorber_max_stroke: float = 0.03
    hip1_limits_deg: tuple[float, float] = (-45.0, 45.0)
    hip2_limits_deg: tuple[float, float] = (-90.0, 60.0)
    knee_limits_deg: tuple[float, float] = (0.0, 170.0)
    ankle_limits_deg: tuple[float, float] = (-95.0, -45.0)
    motor_torque_limit: float = 60.0
    motor_speed_limit: float = 6.0
    # Free text: where the values came from (shown by ``uavland info``).
    provenance: str = field(default="paper Table 1 and section 3.1; geometry chosen by uavland")

    def __post_init__(self) -> None:
        """Validate every field; tuples are normalised to tuples of floats."""
        for name in ("fuselage_size", "absorber_tibia_attach", "absorber_metatarsus_attach") + (
            "hip1_limits_deg",
            "hip2_limits_deg",
            "knee_limits_deg",
            "ankle_limits_deg",
        ):
            value = getattr(self, name)
            if isinstance(value, (str, bytes)):
                raise ParameterError(name, f"must be a sequence of numbers, got {value!r}")
            try:
                as_tuple = tuple(float(v) for v in value)
            except (TypeError, ValueError) as exc:
                raise ParameterError(name, f"must be a sequence of numbers, got {value!r}") from exc
            object.__setattr__(self, name, as_tuple)
        for name in (
            "fuselage_mass",
            "hip_arm_mass",
            "femur_mass",
            "tibia_mass",
            "metatarsus_mass",
            "absorber_mass",
            "footpad_mass",
            "motor_mass",
            "footpad_w",
            "footpad_l",
            "footpad_h",
            "hip_arm_length",
            "femur_length",
            "tibia_length",
            "metatarsus_length",
            "footpad_radius",
            "link_radius",
            "motor_radius",
            "motor_length",
            "absorber_max_stroke",
            "motor_torque_limit",
            "motor_speed_limit",
            "hip_attach_radius",
        ):
            _positive(name, getattr(self, name))
        _non_negative("max_height_difference", self.max_height_difference)
        _finite("hip_attach_z", self.hip_attach_z)
        _finite("fuselage_com_z", self.fuselage_com_z)
        _finite("ankle_rest_deg", self.ankle_rest_deg)
        _finite("max_slope_deg", self.max_slope_deg)
        if not (0.0 <= self.max_slope_deg < 60.0):
            raise ParameterError(
                "max_slope_deg", f"must be in [0, 60) [deg], got {self.max_slope_deg!r}"
            )
        if len(self.fuselage_size) != 3 or not all(
            math.isfinite(v) and v > 0.0 for v in self.fuselage_size
        ):
            raise ParameterError(
                "fuselage_size", f"must be three lengths > 0 [m], got {self.fuselage_size!r}"
            )
        for name in ("absorber_tibia_attach", "absorber_metatarsus_attach"):
            pair = getattr(self, name)
            along, offset = (*pair, math.nan, math.nan)[:2]
            if len(pair) != 2 or not (
                math.isfinite(along) and along > 0.0 and math.isfinite(offset)
            ):
                raise ParameterError(
                    name, f"must be (distance > 0, offset) [m], got {getattr(self, name)!r}"
                )
        if self.absorber_tibia_attach[0] >= self.tibia_length:
            raise ParameterError(
                "absorber_tibia_attach",
                f"distance {self.absorber_tibia_attach[0]} must be < tibia_length "
                f"{self.tibia_length} [m]",
            )
        if self.absorber_metatarsus_attach[0] >= self.metatarsus_length:
            raise ParameterError(
                "absorber_metatarsus_attach",
                f"distance {self.absorber_metatarsus_attach[0]} must be < metatarsus_length "
                f"{self.metatarsus_length} [m]",
            )
        if self.footpad_radius >= self.footpad_h:
            raise ParameterError(
                "footpad_radius",
                f"must be < footpad_h = {self.footpad_h} [m], got {self.footpad_radius!r}",
            )
        if self.link_radius >= 0.5 * min(self.femur_length, self.tibia_length):
            raise ParameterError(
                "link_radius", f"must be < half the shortest arm [m], got {self.link_radius!r}"
            )
        _range_deg("hip1_limits_deg", self.hip1_limits_deg, -180.0, 180.0)
        _range_deg("hip2_limits_deg", self.hip2_limits_deg, -180.0, 180.0)
        _range_deg("knee_limits_deg", self.knee_limits_deg, -180.0, 180.0)
        _range_deg("ankle_limits_deg", self.ankle_limits_deg, -180.0, 180.0)
        lo, hi = self.ankle_limits_deg
        if not (lo <= self.ankle_rest_deg <= hi):
            raise ParameterError(
                "ankle_rest_deg",
                f"must lie within ankle_limits_deg {self.ankle_limits_deg}, got "
                f"{self.ankle_rest_deg!r}",
            )
        if not isinstance(self.provenance, str):
            raise ParameterError("provenance", f"must be a string, got {self.provenance!r}")

    # ----------------------------------------------------------------------------- derived
    @property
    def leg_mass(self) -> float:
        """Mass of one leg with its three motors [kg]."""
        return (
            self.hip_arm_mass
            + self.femur_mass
            + self.tibia_mass
            + self.metatarsus_mass
            + self.absorber_mass
            + self.footpad_mass
            + 3.0 * self.motor_mass
        )

    @property
    def total_mass(self) -> float:
        """Mass of the whole vehicle [kg] (Table 1: 32.8)."""
        return self.fuselage_mass + N_LEGS * self.leg_mass

    def mass_table(self) -> list[tuple[str, int, float]]:
        """Rows (component, number, mass each [kg]) in the order of the paper's Table 1."""
        return [
            ("Fuselage", 1, self.fuselage_mass),
            ("Hip arm", N_LEGS, self.hip_arm_mass),
            ("Femur arm", N_LEGS, self.femur_mass),
            ("Tibia arm", N_LEGS, self.tibia_mass),
            ("Metatarsus arm", N_LEGS, self.metatarsus_mass),
            ("Shock absorber", N_LEGS, self.absorber_mass),
            ("Footpad", N_LEGS, self.footpad_mass),
            ("Motor", 3 * N_LEGS, self.motor_mass),
        ]

    def footpad_sole_nominal(self, leg: int) -> tuple[float, float, float]:
        """Nominal position of a leg's footpad sole in uavland body axes [m].

        Args:
            leg: Leg number, 1 to 4.
        """
        sx, sy = LEG_CORNERS[check_leg(leg) - 1]
        return (sx * self.footpad_w, sy * self.footpad_l, -self.footpad_h)

    def leg_azimuth(self, leg: int) -> float:
        """Direction of a leg's vertical plane at hip1 = 0, from +x towards +y [rad]."""
        sx, sy = LEG_CORNERS[check_leg(leg) - 1]
        return math.atan2(sy * self.footpad_l, sx * self.footpad_w)

    def hip_attach_point(self, leg: int) -> tuple[float, float, float]:
        """Position of a leg's hip joint 1 in the body frame [m]."""
        psi = self.leg_azimuth(leg)
        return (
            self.hip_attach_radius * math.cos(psi),
            self.hip_attach_radius * math.sin(psi),
            self.hip_attach_z,
        )

    # ----------------------------------------------------------------------------- helpers
    def replace(self, **changes: Any) -> VehicleParams:
        """Return a copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dictionary (tuples kept)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> VehicleParams:
        """Build from a dictionary, rejecting unknown keys by name."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ParameterError(
                unknown[0], f"is not a VehicleParams field (known: {sorted(known)})"
            )
        return cls(**data)


def check_leg(leg: int) -> int:
    """Validate a leg number (1 to 4) and return it."""
    if isinstance(leg, bool) or not isinstance(leg, numbers.Integral) or not (1 <= leg <= N_LEGS):
        raise ParameterError("leg", f"must be an integer 1 to {N_LEGS}, got {leg!r}")
    return int(leg)
