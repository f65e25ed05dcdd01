"""Unit tests of uavland.contact and uavland.absorber: the force laws against their formulas."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from uavland.absorber import AbsorberParams, absorber_energy_scalar, absorber_force
from uavland.contact import (
    ContactParams,
    FrictionParams,
    friction_force,
    hertz_impact,
    normal_force,
    stribeck_coefficient,
)
from uavland.errors import ParameterError

RNG_SEED = 20240611
N_SAMPLES = 400

# Force laws against their closed forms, relative to the size of the terms that are summed
# (|elastic| + |damping|): the code evaluates d * sqrt(d) where the test writes d**1.5, and
# the two differ by a few ulp; a sum of two terms then carries eps * (sum of magnitudes).
# 1e-12 is ~5000 ulp, far below any wrong exponent or factor (an O(1) relative change).
LAW_REL_TOL = 1e-12
# One-sided finite-difference step for mu'(v_m), relative to v_m. Truncation error is
# mu''(v_m) h / 2 = 1.5 (mu_s - mu_m) / v_m * (h / v_m) = 1.5e-6 k1 at this step, rounding
# error eps * mu_s / h ~ 2e-9 k1 at the sampled parameters.
FD_REL_STEP = 1e-6
# |mu'(v_m)| from that difference, relative to the slope scale k1 = 3 (mu_s - mu_m) / (2 v_m):
# ~7x the truncation error above; a wrong k2 (say 10 % off) gives a slope of ~0.1 k1.
SLOPE_REL_TOL = 1e-5
# Stribeck coefficient against its closed form: a cubic of numbers below 1 evaluated in a
# different order, a few ulp of mu_s (< 1e-15); 1e-13 leaves a wide margin.
MU_ABS_TOL = 1e-13
# Friction force against mu F_n times the unit slip, and its direction checks (parallel,
# tangential, within the cone): products and one division of correctly rounded numbers, a
# few ulp (< 1e-15 relative); 1e-12 relative is far below a wrong direction or factor.
FRICTION_REL_TOL = 1e-12
# Hertz reference: the textbook coefficient 3.2181 is 2 (5/4)^(2/5) B(2/5, 1/2) / (5/2)
# = 3.2180655 rounded to five significant figures, a relative rounding of 1.1e-5.
HERTZ_COEFFICIENT_TOL = 2e-5
# Absorber finite difference of the stored energy (a piecewise quadratic): central
# differences are exact for quadratics up to rounding eps * E / h ~ 1e-9 N at h = 1e-7 m
# and E ~ 10 J; 1e-6 N is a thousand times that and far below the preload (60 N).
ABSORBER_FD_STEP_M = 1e-7
ABSORBER_FD_TOL_N = 1e-6

KV = ContactParams(stiffness=2.0e7, damping=1500.0)
HC = ContactParams(stiffness=2.0e7, hc_damping=1.2, law="hunt-crossley")
STRIBECK = [
    pytest.param(FrictionParams(), id="default"),
    pytest.param(FrictionParams(mu_s=1.0, mu_m=0.3, v_m=0.05), id="steep"),
    pytest.param(FrictionParams(mu_s=0.5, mu_m=0.45, v_m=0.5), id="shallow"),
    pytest.param(FrictionParams(mu_s=0.6, mu_m=0.6), id="no-hump"),
]


def rng(offset: int = 0) -> np.random.Generator:
    return np.random.default_rng(RNG_SEED + offset)


def _random_contact(offset: int) -> tuple[np.ndarray, np.ndarray]:
    """Depths in (0, 5 mm] (log-uniform, down to 1e-9 m) and rates in [-2, 2] m/s."""
    r = rng(offset)
    depth = 10.0 ** r.uniform(-9.0, math.log10(5e-3), N_SAMPLES)
    rate = r.uniform(-2.0, 2.0, N_SAMPLES)
    return depth, rate


def _mu_formula(v: np.ndarray, p: FrictionParams) -> np.ndarray:
    """The Stribeck law of sliding (the module docstring), with uavland's hold beyond v_m."""
    v = np.abs(v)
    mu = p.mu_s - p.k1 * v + p.k2 * v**3
    return np.where(v >= p.v_m, p.mu_m, np.maximum(mu, 0.0))


# ----------------------------------------------------------------------------- normal force
def test_kelvin_voigt_matches_its_formula() -> None:
    depth, rate = _random_contact(1)
    elastic = KV.stiffness * depth**1.5
    damping = KV.damping * rate
    expected = np.maximum(elastic + damping, 0.0)
    got = normal_force(depth, rate, KV)
    assert np.all(np.abs(got - expected) <= LAW_REL_TOL * (np.abs(elastic) + np.abs(damping)))
    # the damping sign: positive rate (penetrating) adds force
    assert np.all(normal_force(depth, np.abs(rate), KV) >= KV.stiffness * depth**1.5 * (1 - 1e-12))


def test_hunt_crossley_matches_its_formula() -> None:
    depth, rate = _random_contact(2)
    elastic = HC.stiffness * depth**1.5
    expected = np.maximum(elastic * (1.0 + HC.hc_damping * rate), 0.0)
    got = normal_force(depth, rate, HC)
    bound = LAW_REL_TOL * elastic * (1.0 + abs(HC.hc_damping) * np.abs(rate))
    assert np.all(np.abs(got - expected) <= bound)


def test_hunt_crossley_has_no_force_jump_at_touchdown() -> None:
    # K d^1.5 (1 + c r) -> 0 as d -> 0 at any rate, unlike Kelvin-Voigt's D r.
    rate = 2.0  # [m/s]
    assert normal_force(1e-12, rate, HC)[()] < 1e-9
    assert normal_force(1e-12, rate, KV)[()] == pytest.approx(KV.damping * rate, rel=1e-6)


@pytest.mark.parametrize("params", [KV, HC], ids=["kelvin-voigt", "hunt-crossley"])
def test_normal_force_is_zero_out_of_contact(params: ContactParams) -> None:
    r = rng(3)
    depth = np.concatenate([[0.0, -0.0, -1e-300], -(10.0 ** r.uniform(-12, 0, N_SAMPLES))])
    rate = r.uniform(-5.0, 5.0, depth.size)
    assert np.all(normal_force(depth, rate, params) == 0.0)


@pytest.mark.parametrize("params", [KV, HC], ids=["kelvin-voigt", "hunt-crossley"])
def test_normal_force_is_never_negative(params: ContactParams) -> None:
    r = rng(4)
    depth = r.uniform(-1e-3, 5e-3, N_SAMPLES)
    rate = r.uniform(-50.0, 50.0, N_SAMPLES)  # fast separations make the raw law negative
    force = normal_force(depth, rate, params)
    assert np.all(force >= 0.0)
    # ...and the clamp is really exercised
    assert np.any((force == 0.0) & (depth > 0.0))


def test_normal_force_broadcasts() -> None:
    depth = np.linspace(0.0, 1e-3, 6).reshape(2, 3)
    assert normal_force(depth, 0.0, KV).shape == (2, 3)
    assert normal_force(1e-3, np.zeros((4, 1)), KV).shape == (4, 1)


# ----------------------------------------------------------------------------- Stribeck
@pytest.mark.parametrize("p", STRIBECK)
def test_stribeck_coefficients(p: FrictionParams) -> None:
    assert p.k1 == pytest.approx(3.0 * (p.mu_s - p.mu_m) / (2.0 * p.v_m), rel=1e-15)
    assert p.k2 == pytest.approx((p.mu_s - p.mu_m) / (2.0 * p.v_m**3), rel=1e-15)


@pytest.mark.parametrize("p", STRIBECK)
def test_stribeck_minimum_at_v_m(p: FrictionParams) -> None:
    mu = lambda v: float(stribeck_coefficient(v, p))  # noqa: E731
    assert mu(p.v_m) == p.mu_m
    # the cubic itself reaches mu_m at v_m (continuity from below)
    below = p.v_m * (1.0 - 1e-12)
    assert mu(below) == pytest.approx(p.mu_m, abs=1e-10)
    # zero slope at v_m, from below (the cubic) and from above (the hold)
    h = FD_REL_STEP * p.v_m
    scale = max(p.k1, 1e-12)
    assert abs((mu(p.v_m) - mu(p.v_m - h)) / h) <= SLOPE_REL_TOL * scale
    assert (mu(p.v_m + h) - mu(p.v_m)) / h == 0.0
    if p.mu_s > p.mu_m:
        # the test is sensitive: halfway down, the slope is far from zero
        mid = 0.5 * p.v_m
        slope_mid = (mu(mid + h) - mu(mid - h)) / (2 * h)
        assert abs(slope_mid) > 0.1 * scale


@pytest.mark.parametrize("p", STRIBECK)
def test_stribeck_holds_mu_m_beyond_v_m(p: FrictionParams) -> None:
    v = p.v_m * 10.0 ** rng(5).uniform(0.0, 3.0, N_SAMPLES)
    assert np.all(stribeck_coefficient(v, p) == p.mu_m)
    assert np.all(stribeck_coefficient(-v, p) == p.mu_m)


@pytest.mark.parametrize("p", STRIBECK)
def test_stribeck_matches_its_formula_and_never_exceeds_mu_s(p: FrictionParams) -> None:
    r = rng(6)
    v = np.concatenate(
        [
            np.linspace(0.0, 2.0 * p.v_m, 2001),
            r.uniform(0.0, 1e-3 * p.v_m, N_SAMPLES),
            r.uniform(0.0, p.v_m, N_SAMPLES),
        ]
    )
    v = np.concatenate([v, -v])
    mu = stribeck_coefficient(v, p)
    np.testing.assert_allclose(mu, _mu_formula(v, p), rtol=0.0, atol=MU_ABS_TOL)
    assert np.all(mu <= p.mu_s + MU_ABS_TOL)
    assert np.all(mu >= 0.0)


@pytest.mark.parametrize("p", STRIBECK)
def test_stribeck_starts_at_the_static_coefficient(p: FrictionParams) -> None:
    # no regularisation: sliding from rest meets mu_s (sticking is the pad's spring's job)
    assert stribeck_coefficient(0.0, p)[()] == p.mu_s
    v = 10.0 ** rng(7).uniform(-9.0, -6.0, N_SAMPLES)
    np.testing.assert_allclose(stribeck_coefficient(v, p), p.mu_s - p.k1 * v, atol=1e-15)


# ----------------------------------------------------------------------------- friction force
def _tangential_slips(offset: int, n: int = N_SAMPLES) -> np.ndarray:
    """Slip velocities in the ground plane (z = 0), speeds log-uniform in [1e-6, 10] m/s."""
    r = rng(offset)
    angle = r.uniform(0.0, 2.0 * math.pi, n)
    speed = 10.0 ** r.uniform(-6.0, 1.0, n)
    return np.column_stack([speed * np.cos(angle), speed * np.sin(angle), np.zeros(n)])


@pytest.mark.parametrize("p", STRIBECK)
def test_friction_opposes_the_slip_within_the_cone(p: FrictionParams) -> None:
    slip = _tangential_slips(8)
    fn = rng(9).uniform(0.0, 500.0, slip.shape[0])
    force = friction_force(slip, fn, p)
    speed = np.linalg.norm(slip, axis=1)
    expected = -(stribeck_coefficient(speed, p) * fn / speed)[:, None] * slip
    np.testing.assert_allclose(force, expected, rtol=FRICTION_REL_TOL, atol=FRICTION_REL_TOL)
    assert np.all(np.einsum("ij,ij->i", force, slip) <= 0.0)  # opposite the slip
    cross = np.linalg.norm(np.cross(force, slip), axis=1)
    assert np.all(cross <= FRICTION_REL_TOL * np.linalg.norm(force, axis=1) * speed)
    assert np.all(force[:, 2] == 0.0)  # tangential
    assert np.all(np.linalg.norm(force, axis=1) <= p.mu_s * fn * (1 + FRICTION_REL_TOL))


def test_friction_is_zero_without_slip_or_load() -> None:
    p = FrictionParams()
    assert np.all(friction_force(np.zeros((3, 3)), 100.0, p) == 0.0)
    assert np.all(friction_force(_tangential_slips(10, 5), 0.0, p) == 0.0)
    assert friction_force(np.zeros((2, 4, 3)), np.ones((2, 4)), p).shape == (2, 4, 3)


def test_friction_ignores_the_normal_component_of_the_slip() -> None:
    p = FrictionParams()
    tangential = _tangential_slips(11, 50)
    slip = tangential + np.array([0.0, 0.0, 0.3])  # 0.3 m/s along the flat ground's normal
    force = friction_force(slip, 100.0, p)
    expected = friction_force(tangential, 100.0, p)
    np.testing.assert_allclose(force, expected, rtol=0, atol=FRICTION_REL_TOL * 100.0)


def test_friction_is_tangential_to_any_surface_normal() -> None:
    p = FrictionParams()
    r = rng(19)
    normal = r.normal(size=(N_SAMPLES, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    slip = r.normal(size=(N_SAMPLES, 3))
    fn = r.uniform(0.0, 500.0, N_SAMPLES)
    force = friction_force(slip, fn, p, surface_normal=normal)
    tangential = slip - np.einsum("ij,ij->i", slip, normal)[:, None] * normal
    speed = np.linalg.norm(tangential, axis=1)
    expected = -(stribeck_coefficient(speed, p) * fn / speed)[:, None] * tangential
    np.testing.assert_allclose(force, expected, rtol=FRICTION_REL_TOL, atol=FRICTION_REL_TOL)
    along_normal = np.abs(np.einsum("ij,ij->i", force, normal))
    assert np.all(along_normal <= FRICTION_REL_TOL * (1.0 + fn))
    assert np.all(np.linalg.norm(force, axis=1) <= p.mu_s * fn * (1 + FRICTION_REL_TOL))


# ----------------------------------------------------------------------------- validation
BAD_PARAMETERS = [
    (FrictionParams, {"mu_s": 0.5, "mu_m": 0.6}, "mu_m"),
    (FrictionParams, {"stiffness": 0.0}, "stiffness"),
    (FrictionParams, {"stiffness": -1.0}, "stiffness"),
    (FrictionParams, {"damping": -1.0}, "damping"),
    (FrictionParams, {"damping": math.nan}, "damping"),
    (FrictionParams, {"v_m": 0.0}, "v_m"),
    (FrictionParams, {"mu_s": -0.1}, "mu_s"),
    (FrictionParams, {"mu_s": math.nan}, "mu_s"),
    (FrictionParams, {"mu_m": math.nan}, "mu_m"),
    (FrictionParams, {"v_m": math.inf}, "v_m"),
    (ContactParams, {"stiffness": -1.0e6}, "stiffness"),
    (ContactParams, {"stiffness": 0.0}, "stiffness"),
    (ContactParams, {"stiffness": math.nan}, "stiffness"),
    (ContactParams, {"stiffness": True}, "stiffness"),
    (ContactParams, {"stiffness": "2e7"}, "stiffness"),
    (ContactParams, {"damping": -1.0}, "damping"),
    (ContactParams, {"damping": math.nan}, "damping"),
    (ContactParams, {"hc_damping": math.inf}, "hc_damping"),
    (ContactParams, {"law": "hertz"}, "law"),
    (AbsorberParams, {"stiffness": -1.0}, "stiffness"),
    (AbsorberParams, {"damping": math.nan}, "damping"),
    (AbsorberParams, {"preload": -1.0}, "preload"),
    (AbsorberParams, {"stop_stiffness": 0.0}, "stop_stiffness"),
    (AbsorberParams, {"stop_damping": -5.0}, "stop_damping"),
]


@pytest.mark.parametrize(
    ("cls", "kwargs", "field"),
    BAD_PARAMETERS,
    ids=[f"{c.__name__}-{f}-{next(iter(k.values()))!r}" for c, k, f in BAD_PARAMETERS],
)
def test_bad_parameter_raises_naming_the_field(
    cls: type, kwargs: dict[str, Any], field: str
) -> None:
    with pytest.raises(ParameterError) as info:
        cls(**kwargs)
    assert info.value.field == field
    assert str(info.value).startswith(f"{field}:")
    assert repr(next(iter(kwargs.values()))) in str(info.value)  # names the value


def test_mu_m_equal_to_mu_s_is_allowed() -> None:
    p = FrictionParams(mu_s=0.7, mu_m=0.7)
    assert p.k1 == 0.0 and p.k2 == 0.0


# ----------------------------------------------------------------------------- factories
def test_from_static_penetration_gives_the_load_at_the_penetration() -> None:
    r = rng(12)
    for load, pen in zip(r.uniform(1.0, 500.0, 50), 10.0 ** r.uniform(-6, -3, 50), strict=True):
        params = ContactParams.from_static_penetration(load, pen, damping=200.0)
        assert params.damping == 200.0
        assert normal_force(pen, 0.0, params)[()] == pytest.approx(load, rel=LAW_REL_TOL)


@pytest.mark.parametrize(
    ("load", "pen", "field"),
    [
        (0.0, 1e-4, "load"),
        (-1.0, 1e-4, "load"),
        (10.0, 0.0, "penetration"),
        (10.0, math.nan, "penetration"),
    ],
)
def test_from_static_penetration_validates(load: float, pen: float, field: str) -> None:
    with pytest.raises(ParameterError) as info:
        ContactParams.from_static_penetration(load, pen)
    assert info.value.field == field


def test_hertz_impact_reference() -> None:
    r = rng(13)
    exact = 2.0 * 1.25**0.4 * math.gamma(0.4) * math.gamma(0.5) / (2.5 * math.gamma(0.9))
    assert 3.2181 == pytest.approx(exact, rel=HERTZ_COEFFICIENT_TOL)
    for m, v0, k in zip(
        r.uniform(0.1, 50, 20), r.uniform(0.1, 5, 20), 10.0 ** r.uniform(5, 9, 20), strict=True
    ):
        ref = hertz_impact(m, v0, k)
        d = ref["peak_penetration"]
        assert d == pytest.approx((5.0 * m * v0**2 / (4.0 * k)) ** 0.4, rel=1e-14)
        assert ref["peak_force"] == pytest.approx(k * d**1.5, rel=1e-14)
        # all kinetic energy stored at the peak: 2/5 K d^(5/2) = m v0^2 / 2
        assert 0.4 * k * d**2.5 == pytest.approx(0.5 * m * v0**2, rel=1e-12)
        assert ref["duration"] == pytest.approx(
            exact * (m**2 / (k**2 * v0)) ** 0.2, rel=HERTZ_COEFFICIENT_TOL
        )


# ----------------------------------------------------------------------------- absorber
ABSORBER = AbsorberParams()
MAX_STROKE = 0.03  # [m], the paper vehicle's


def test_unloaded_absorber_carries_no_force_at_full_extension() -> None:
    # The preload is held by the internal extension stop: no external force at stroke 0.
    assert absorber_force(0.0, 0.0, MAX_STROKE, ABSORBER) == 0.0
    knee = ABSORBER.knee_stroke
    assert knee == pytest.approx(
        ABSORBER.preload / (ABSORBER.stop_stiffness - ABSORBER.stiffness), rel=1e-15
    )
    # the stop carries the load up to the preload, then the spring takes over continuously
    assert absorber_force(knee, 0.0, MAX_STROKE, ABSORBER) == pytest.approx(
        ABSORBER.preload + ABSORBER.stiffness * knee, rel=1e-12
    )
    assert absorber_force(MAX_STROKE, 0.0, MAX_STROKE, ABSORBER) == pytest.approx(
        ABSORBER.preload + ABSORBER.stiffness * MAX_STROKE, rel=1e-15
    )


def test_absorber_spring_damper_within_the_stroke() -> None:
    r = rng(14)
    p = ABSORBER
    strokes = r.uniform(p.knee_stroke, MAX_STROKE, 200)
    for s, rate in zip(strokes, r.uniform(-2, 2, 200), strict=True):
        expected = p.preload + p.stiffness * s + p.damping * rate
        assert absorber_force(s, rate, MAX_STROKE, p) == pytest.approx(
            expected, rel=1e-13, abs=1e-12
        )


def test_absorber_stops_engage_beyond_the_stroke() -> None:
    r = rng(15)
    p = ABSORBER
    for over, rate in zip(10.0 ** r.uniform(-7, -2, 100), r.uniform(-2, 2, 100), strict=True):
        for s in (-over, min(over, 0.999 * p.knee_stroke)):  # extension stop engaged
            expected = p.stop_stiffness * s + (p.damping + p.stop_damping) * rate
            assert absorber_force(s, rate, MAX_STROKE, p) == pytest.approx(
                expected, rel=1e-12, abs=1e-9
            )
        s = MAX_STROKE + over  # beyond full compression
        expected = (
            p.preload
            + p.stiffness * s
            + p.damping * rate
            + p.stop_stiffness * over
            + p.stop_damping * rate
        )
        assert absorber_force(s, rate, MAX_STROKE, p) == pytest.approx(
            expected, rel=1e-12, abs=1e-9
        )


def test_absorber_rejects_a_stop_softer_than_the_spring() -> None:
    with pytest.raises(ParameterError) as info:
        AbsorberParams(stiffness=1e4, stop_stiffness=1e4)
    assert info.value.field == "stop_stiffness"


def test_absorber_energy_is_the_potential_of_its_elastic_force() -> None:
    p = ABSORBER
    h = ABSORBER_FD_STEP_M
    # avoid the kinks at the knee stroke and s_max by more than the step
    knee = p.knee_stroke
    strokes = np.concatenate(
        [
            rng(16).uniform(-5e-3, knee - 2 * h, 30),
            rng(17).uniform(knee + 2 * h, MAX_STROKE - 2 * h, 30),
            rng(18).uniform(MAX_STROKE + 2 * h, MAX_STROKE + 5e-3, 30),
        ]
    )
    for s in strokes:
        e = lambda x: absorber_energy_scalar(  # noqa: E731
            x, MAX_STROKE, p.stiffness, p.preload, p.stop_stiffness
        )
        derivative = (e(s + h) - e(s - h)) / (2 * h)
        assert derivative == pytest.approx(
            absorber_force(s, 0.0, MAX_STROKE, p), abs=ABSORBER_FD_TOL_N
        )
    assert absorber_energy_scalar(0.0, MAX_STROKE, p.stiffness, p.preload, p.stop_stiffness) == 0.0


@pytest.mark.parametrize("max_stroke", [0.0, -0.01, math.nan])
def test_absorber_rejects_a_bad_max_stroke(max_stroke: float) -> None:
    with pytest.raises(ParameterError) as info:
        absorber_force(0.0, 0.0, max_stroke, ABSORBER)
    assert info.value.field == "max_stroke"
