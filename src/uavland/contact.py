"""Footpad-terrain contact: Hertz normal force (paper eq. 2) and Stribeck friction (eq. 3).

The laws are pure functions. Each has a scalar kernel (compiled with numba, called by the
footpad integrator of the step, :mod:`uavland.contact_step`) and a vectorised wrapper for
arrays; both run the same code, so the engine and the Python API cannot disagree.

Normal force, with penetration depth delta [m] (>= 0 in contact) and its rate delta_dot [m/s]
(> 0 while penetrating):

* Kelvin-Voigt, the paper's law: F_n = K delta^1.5 + D delta_dot;
* Hunt-Crossley: F_n = K delta^1.5 (1 + c delta_dot), which has no force jump at touchdown.

Both are clamped at zero (the ground never pulls).

Friction is elasto-plastic (a spring-slider): the pad's tangential compliance is a spring of
stiffness k_t (and damping c_t) between the footpad and an anchor point on the ground, in
series with a slider. While the pad's force stays within the friction limit mu F_n the
footpad *sticks*: the anchor is fixed, and a footpad under a steady load does not move at all
(the regularised Coulomb laws creep). When the pad's force would exceed the limit, the slider
*slides*: the anchor moves so that the spring holds exactly the limit, and the friction force
is the Stribeck law of the slider's speed v,

    mu(v) = mu_s - k1 v + k2 v^3,   k1 = 3 (mu_s - mu_m) / (2 v_m),   k2 = (mu_s - mu_m) / (2 v_m^3)

(the paper's eq. 3 for v > 0: it falls from the static mu_s at v = 0 to its minimum mu_m at
v = v_m, with mu(v_m) = mu_m and mu'(v_m) = 0). Above v_m the cubic would grow without bound
(mu = 3.1 already at 0.32 m/s for mu_s = 0.8, mu_m = 0.6, v_m = 0.1, and 1e5 at 10 m/s), which
is unphysical at the sliding speeds of a fast landing, so uavland holds mu = mu_m beyond v_m.
Sliding ends, and sticking resumes, as soon as the pad's force falls back within the limit
(the slider cannot push). The stored energy of the spring is conserved, and what the slider
does is dissipated, so the energy budget closes. The model is the spring-dashpot-slider of
Cundall and Strack (Geotechnique 29(1), 1979) that discrete-element codes use, with the
slider's limit a Stribeck function of its speed: an elasto-plastic friction model in the
sense of Dupont, Hayward, Armstrong and Altpeter (IEEE Trans. Automatic Control 47(5), 2002),
with no pre-sliding creep below the limit. As k_t grows it tends to rigid Coulomb-Stribeck
friction. ``|F_t| <= mu_s F_n`` always.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavland.errors import ParameterError

KELVIN_VOIGT = 0
HUNT_CROSSLEY = 1
_LAWS = {"kelvin-voigt": KELVIN_VOIGT, "hunt-crossley": HUNT_CROSSLEY}


def _check(name: str, value: float, *, positive: bool = False, allow_zero: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(name, f"must be a finite number, got {value!r}")
    if positive and (value < 0.0 or (value == 0.0 and not allow_zero)):
        bound = "> 0" if not allow_zero else ">= 0"
        raise ParameterError(name, f"must be {bound}, got {value!r}")
    return float(value)


@dataclass(frozen=True, kw_only=True, slots=True)
class ContactParams:
    """Normal contact law of a footpad sphere against the terrain.

    Attributes:
        stiffness: Hertz coefficient K [N/m^1.5].
        damping: Kelvin-Voigt damping D [N s/m] (used by ``law="kelvin-voigt"``).
        hc_damping: Hunt-Crossley coefficient c [s/m] (used by ``law="hunt-crossley"``).
        law: ``"kelvin-voigt"`` (the paper's eq. 2) or ``"hunt-crossley"``.
    """

    stiffness: float = 2.0e7
    damping: float = 1500.0
    hc_damping: float = 1.0
    law: Literal["kelvin-voigt", "hunt-crossley"] = "kelvin-voigt"

    def __post_init__(self) -> None:
        _check("stiffness", self.stiffness, positive=True, allow_zero=False)
        _check("damping", self.damping, positive=True)
        _check("hc_damping", self.hc_damping, positive=True)
        if self.law not in _LAWS:
            raise ParameterError("law", f"must be one of {sorted(_LAWS)}, got {self.law!r}")

    @property
    def law_code(self) -> int:
        """Integer code of the law for the compiled kernel."""
        return _LAWS[self.law]

    @classmethod
    def from_static_penetration(
        cls, load: float, penetration: float, **kwargs: float | str
    ) -> ContactParams:
        """Stiffness giving a chosen static penetration under a load.

        Args:
            load: Static normal load on one contact [N] (e.g. m g / 4).
            penetration: Wanted static penetration [m].
            **kwargs: Other fields.
        """
        _check("load", load, positive=True, allow_zero=False)
        _check("penetration", penetration, positive=True, allow_zero=False)
        return cls(stiffness=load / penetration**1.5, **kwargs)  # type: ignore[arg-type]


@dataclass(frozen=True, kw_only=True, slots=True)
class FrictionParams:
    """Elasto-plastic Stribeck friction (paper eq. 3, see the module docstring).

    Attributes:
        mu_s: Static coefficient mu_s [-] (the breakaway limit, and mu at zero slip speed).
        mu_m: Kinetic coefficient mu_m at the speed of minimum friction [-], <= mu_s.
        v_m: Speed of minimum friction v_m [m/s].
        stiffness: Tangential stiffness k_t of the pad, between footpad and anchor [N/m].
        damping: Tangential damping c_t of the pad while it sticks [N s/m].
    """

    mu_s: float = 0.8
    mu_m: float = 0.6
    v_m: float = 0.1
    stiffness: float = 1.0e6
    damping: float = 1.0e3

    def __post_init__(self) -> None:
        _check("mu_s", self.mu_s, positive=True)
        _check("mu_m", self.mu_m, positive=True)
        _check("v_m", self.v_m, positive=True, allow_zero=False)
        _check("stiffness", self.stiffness, positive=True, allow_zero=False)
        _check("damping", self.damping, positive=True)
        if self.mu_m > self.mu_s:
            raise ParameterError("mu_m", f"must be <= mu_s = {self.mu_s}, got {self.mu_m!r}")

    @property
    def k1(self) -> float:
        """k1 = 3 (mu_s - mu_m) / (2 v_m) [s/m]."""
        return 1.5 * (self.mu_s - self.mu_m) / self.v_m

    @property
    def k2(self) -> float:
        """k2 = (mu_s - mu_m) / (2 v_m^3) [s^3/m^3]."""
        return 0.5 * (self.mu_s - self.mu_m) / self.v_m**3


# --------------------------------------------------------------------------- scalar kernels
@nb.njit(cache=True, fastmath=False, error_model="numpy")
def normal_force_slopes_scalar(
    depth: float, depth_rate: float, stiffness: float, damping: float, hc: float, law: int
) -> tuple[float, float, float]:
    """Normal force [N] of one contact and its slopes dF/d delta [N/m], dF/d delta_dot [N s/m].

    Zero force and slopes out of contact and where the clamp at zero acts.
    """
    if depth <= 0.0:
        return 0.0, 0.0, 0.0
    root = math.sqrt(depth)
    elastic = stiffness * depth * root
    if law == HUNT_CROSSLEY:
        force = elastic * (1.0 + hc * depth_rate)
        slope_depth = 1.5 * stiffness * root * (1.0 + hc * depth_rate)
        slope_rate = hc * elastic
    else:
        force = elastic + damping * depth_rate
        slope_depth = 1.5 * stiffness * root
        slope_rate = damping
    if force <= 0.0:
        return 0.0, 0.0, 0.0
    return force, slope_depth, slope_rate


@nb.njit(cache=True, fastmath=False, error_model="numpy")
def normal_force_scalar(
    depth: float, depth_rate: float, stiffness: float, damping: float, hc: float, law: int
) -> float:
    """Normal force [N] of one contact (0 out of contact, never negative)."""
    return normal_force_slopes_scalar(depth, depth_rate, stiffness, damping, hc, law)[0]


@nb.njit(cache=True, fastmath=False, error_model="numpy")
def stribeck_scalar(speed: float, mu_s: float, mu_m: float, v_m: float) -> float:
    """Sliding friction coefficient ``mu(|v|)`` at a slip speed [m/s]: mu_s at 0, mu_m >= v_m."""
    v = abs(speed)
    if v >= v_m:
        return mu_m
    k1 = 1.5 * (mu_s - mu_m) / v_m
    k2 = 0.5 * (mu_s - mu_m) / (v_m * v_m * v_m)
    mu = mu_s - k1 * v + k2 * v * v * v
    return mu if mu > 0.0 else 0.0


# --------------------------------------------------------------------------- vectorised API
def normal_force(
    depth: ArrayLike, depth_rate: ArrayLike, params: ContactParams
) -> NDArray[np.float64]:
    """Normal force [N] for penetration depths [m] and rates [m/s] (broadcast)."""
    d, r = np.broadcast_arrays(np.asarray(depth, float), np.asarray(depth_rate, float))
    out = np.empty(d.shape)
    flat_d, flat_r, flat_o = d.ravel(), r.ravel(), out.reshape(-1)
    for i in range(flat_d.size):
        flat_o[i] = normal_force_scalar(
            flat_d[i],
            flat_r[i],
            params.stiffness,
            params.damping,
            params.hc_damping,
            params.law_code,
        )
    return out


def stribeck_coefficient(speed: ArrayLike, params: FrictionParams) -> NDArray[np.float64]:
    """Sliding friction coefficient ``mu(|v|)`` for slip speeds [m/s] (held at mu_m beyond v_m)."""
    v = np.asarray(speed, float)
    out = np.empty(v.shape)
    flat_v, flat_o = v.ravel(), out.reshape(-1)
    for i in range(flat_v.size):
        flat_o[i] = stribeck_scalar(flat_v[i], params.mu_s, params.mu_m, params.v_m)
    return out


def friction_force(
    slip_velocity: ArrayLike,
    normal: ArrayLike,
    params: FrictionParams,
    surface_normal: ArrayLike = (0.0, 0.0, 1.0),
) -> NDArray[np.float64]:
    """Sliding friction force [N], opposite the tangential slip velocity, shape (..., 3).

    The force of a footpad that slides at the given velocity: ``-mu(|v|) F_n`` along the slip
    direction (zero where the slip is zero: a sticking footpad's friction is whatever its
    pad's spring holds, see the module docstring and :mod:`uavland.contact_step`).

    Args:
        slip_velocity: Velocity of the contact point relative to the ground, (..., 3) [m/s];
            its component along ``surface_normal`` is removed first.
        normal: Normal force magnitudes F_n, broadcast to (...) [N].
        params: Friction parameters.
        surface_normal: Unit normal of the ground, (3,) or (..., 3); default flat ground (+z).
    """
    v = np.asarray(slip_velocity, float)
    n = np.asarray(surface_normal, float)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    v = v - np.sum(v * n, axis=-1, keepdims=True) * n
    fn = np.asarray(normal, float)
    speed = np.linalg.norm(v, axis=-1)
    mu = stribeck_coefficient(speed, params)
    with np.errstate(invalid="ignore", divide="ignore"):
        direction = np.where(speed[..., None] > 0.0, v / speed[..., None], 0.0)
    return -(mu * fn)[..., None] * direction


def hertz_impact(mass: float, speed: float, stiffness: float) -> dict[str, float]:
    """Analytic undamped Hertz impact of a mass on a half-space (the checks' reference).

    Returns the peak penetration (5 m v0^2 / (4 K))^(2/5) [m], the peak force K d^1.5 [N] and
    the contact duration 3.2181 (m^2 / (K^2 v0))^(1/5) [s].
    """
    peak = (5.0 * mass * speed**2 / (4.0 * stiffness)) ** 0.4
    return {
        "peak_penetration": peak,
        "peak_force": stiffness * peak**1.5,
        "duration": 3.2181 * (mass**2 / (stiffness**2 * speed)) ** 0.2,
    }
