"""Unit tests of uavland.terrain: every terrain's heights, gradients, normals and validation."""

from __future__ import annotations

import dataclasses
import math
import pickle
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from uavland.errors import ParameterError, TerrainError
from uavland.terrain import (
    TERRAIN_FORMS,
    Compound,
    Flat,
    Heightfield,
    Slope,
    Step,
    Terrain,
    parse_terrain,
)

# Central finite-difference step [m]. Its truncation error is about FD_STEP**2 * |h'''| / 6,
# below 1e-12 for the few-centimetre, metre-wavelength terrains here (and zero for planes and
# for the bilinear cells, linear along each axis), and its rounding error is about
# eps * |h| / FD_STEP, at most 4.4e-10 for the |h| < 2 m of the sampled points.
FD_STEP = 1e-6
# Tolerance on each gradient and normal component from finite differences: about 20 times the
# worst rounding error above (the largest seen is 1.2e-10), yet far below any real mistake (a
# wrong sign or a missing factor changes a component by more than 1e-3 here).
FD_TOL = 1e-8
# Points used for finite differences stay this far from a step edge or a grid line [m], so
# that both difference points lie on the same smooth piece (10x the FD step).
SMOOTH_MARGIN = 10 * FD_STEP
# Analytic planes: components are products of a few correctly rounded floats, so they agree
# with the closed form to a few ulp; 1e-12 is the tolerance the specification asks for.
PLANE_TOL = 1e-12
# Bilinear interpolation of affine data: a handful of operations on O(1) values, each within
# an ulp (2.2e-16); 1e-12 leaves a margin of a few thousand ulp.
AFFINE_TOL = 1e-12
# Unit length of a normal: one division by a square root, a few ulp.
UNIT_TOL = 1e-14

RNG_SEED = 20240517


def rng(offset: int = 0) -> np.random.Generator:
    return np.random.default_rng(RNG_SEED + offset)


# ------------------------------------------------------------------------------------------
# Terrains under test, with samplers of points where the height map is smooth
# ------------------------------------------------------------------------------------------

Sampler = Callable[[np.random.Generator, int], tuple[np.ndarray, np.ndarray]]


def _uniform(gen: np.random.Generator, n: int, half: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    return gen.uniform(-half, half, n), gen.uniform(-half, half, n)


def _away_from_step(step: Step) -> Sampler:
    def sample(gen: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        x, y = _uniform(gen, 4 * n)
        keep = np.abs(step.signed_distance(x, y)) > SMOOTH_MARGIN
        return x[keep][:n], y[keep][:n]

    return sample


def _inside_cells(hf: Heightfield) -> Sampler:
    def sample(gen: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        i = gen.integers(0, hf.x.size - 1, n)
        j = gen.integers(0, hf.y.size - 1, n)
        fx = gen.uniform(0.1, 0.9, n)
        fy = gen.uniform(0.1, 0.9, n)
        return hf.x[i] + fx * np.diff(hf.x)[i], hf.y[j] + fy * np.diff(hf.y)[j]

    return sample


def _wavy_field() -> Heightfield:
    x = np.linspace(-1.0, 1.0, 21)
    y = np.linspace(-0.8, 1.2, 17) ** 3  # non-uniform spacing
    return Heightfield.from_function(lambda gx, gy: 0.03 * np.sin(3 * gx) * np.cos(2 * gy), x, y)


STEP_DIAG = Step(step_height=-0.08, edge=0.1, direction_deg=37.0, base_height=0.02)
COMPOUND = Compound.step_on_slope(0.05, 12.0, edge=-0.2, direction_deg=70.0)
RANDOM_FIELD = Heightfield.random(3, extent_m=2.0, resolution_m=0.05, amplitude_m=0.03)
WAVY_FIELD = _wavy_field()
MIXED = Compound(Slope(angle_deg=-5.0, direction_deg=200.0), WAVY_FIELD, Step(step_height=0.03))

CASES: list[tuple[str, Terrain, Sampler]] = [
    ("flat", Flat(), lambda g, n: _uniform(g, n)),
    ("flat-raised", Flat(base_height=0.3), lambda g, n: _uniform(g, n)),
    ("step", Step(), _away_from_step(Step())),
    ("step-diag-drop", STEP_DIAG, _away_from_step(STEP_DIAG)),
    ("slope", Slope(), lambda g, n: _uniform(g, n)),
    ("slope-diag", Slope(angle_deg=-25.0, direction_deg=135.0, origin=(0.3, -0.2)), _uniform),
    ("compound", COMPOUND, _away_from_step(COMPOUND.terrains[1])),  # type: ignore[arg-type]
    ("heightfield-random", RANDOM_FIELD, _inside_cells(RANDOM_FIELD)),
    ("heightfield-wavy", WAVY_FIELD, _inside_cells(WAVY_FIELD)),
]
TERRAINS = [pytest.param(t, id=name) for name, t, _ in CASES]
TERRAINS_WITH_SAMPLERS = [pytest.param(t, s, id=name) for name, t, s in CASES]


# ------------------------------------------------------------------------------------------
# Every terrain
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("terrain", TERRAINS + [pytest.param(MIXED, id="mixed")])
class TestEveryTerrain:
    def test_scalar_inputs_give_0d_arrays(self, terrain: Terrain) -> None:
        h = terrain.height(0.1, -0.2)
        g = terrain.gradient(0.1, -0.2)
        n = terrain.normal(0.1, -0.2)
        hh, nn = terrain.height_and_normal(0.1, -0.2)
        assert isinstance(h, np.ndarray) and h.shape == () and h.dtype == np.float64
        assert isinstance(g, np.ndarray) and g.shape == (2,)
        assert isinstance(n, np.ndarray) and n.shape == (3,)
        assert isinstance(hh, np.ndarray) and hh.shape == ()
        assert nn.shape == (3,)

    @pytest.mark.parametrize(
        ("xshape", "yshape", "expected"),
        [((7,), (7,), (7,)), ((3, 1), (4,), (3, 4)), ((), (5,), (5,)), ((2, 3), (), (2, 3))],
    )
    def test_array_shapes_broadcast(
        self,
        terrain: Terrain,
        xshape: tuple[int, ...],
        yshape: tuple[int, ...],
        expected: tuple[int, ...],
    ) -> None:
        gen = rng(1)
        x = gen.uniform(-1.5, 1.5, xshape)
        y = gen.uniform(-1.5, 1.5, yshape)
        assert terrain.height(x, y).shape == expected
        assert terrain.gradient(x, y).shape == (*expected, 2)
        assert terrain.normal(x, y).shape == (*expected, 3)
        h, n = terrain.height_and_normal(x, y)
        assert h.shape == expected and n.shape == (*expected, 3)

    def test_lists_are_accepted(self, terrain: Terrain) -> None:
        h = terrain.height([0.1, 0.2], [0.3, -0.4])
        np.testing.assert_array_equal(
            h, terrain.height(np.array([0.1, 0.2]), np.array([0.3, -0.4]))
        )

    def test_height_and_normal_match_separate_calls(self, terrain: Terrain) -> None:
        x, y = _uniform(rng(2), 50, half=2.5)  # also outside the heightfields' grids
        h, n = terrain.height_and_normal(x, y)
        np.testing.assert_array_equal(h, terrain.height(x, y))
        np.testing.assert_allclose(n, terrain.normal(x, y), rtol=0, atol=UNIT_TOL)

    def test_normals_are_unit_and_upward(self, terrain: Terrain) -> None:
        x, y = _uniform(rng(3), 200, half=2.5)
        n = terrain.normal(x, y)
        np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, rtol=0, atol=UNIT_TOL)
        assert np.all(n[..., 2] > 0)

    def test_normal_is_from_gradient(self, terrain: Terrain) -> None:
        x, y = _uniform(rng(4), 50, half=2.5)
        g = terrain.gradient(x, y)
        raw = np.stack((-g[:, 0], -g[:, 1], np.ones(len(x))), axis=-1)
        expected = raw / np.linalg.norm(raw, axis=-1, keepdims=True)
        np.testing.assert_allclose(terrain.normal(x, y), expected, rtol=0, atol=UNIT_TOL)

    def test_results_are_writable_copies(self, terrain: Terrain) -> None:
        h, n = terrain.height_and_normal(np.zeros(3), np.zeros(3))
        h[...] = 99.0
        n[...] = 99.0
        assert np.all(terrain.height(np.zeros(3), np.zeros(3)) != 99.0)

    def test_describe_is_short_text(self, terrain: Terrain) -> None:
        text = terrain.describe()
        assert isinstance(text, str) and 0 < len(text) < 400 and "\n" not in text

    def test_frozen(self, terrain: Terrain) -> None:
        name = dataclasses.fields(terrain)[0].name  # type: ignore[arg-type]
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(terrain, name, getattr(terrain, name))

    def test_pickle_round_trip(self, terrain: Terrain) -> None:
        clone = pickle.loads(pickle.dumps(terrain))
        assert clone == terrain
        x, y = _uniform(rng(5), 20)
        np.testing.assert_array_equal(clone.height(x, y), terrain.height(x, y))


@pytest.mark.parametrize(("terrain", "sample"), TERRAINS_WITH_SAMPLERS)
def test_normal_matches_finite_differences(terrain: Terrain, sample: Sampler) -> None:
    x, y = sample(rng(6), 100)
    assert len(x) >= 50
    hx = (terrain.height(x + FD_STEP, y) - terrain.height(x - FD_STEP, y)) / (2 * FD_STEP)
    hy = (terrain.height(x, y + FD_STEP) - terrain.height(x, y - FD_STEP)) / (2 * FD_STEP)
    raw = np.stack((-hx, -hy, np.ones_like(hx)), axis=-1)
    expected = raw / np.linalg.norm(raw, axis=-1, keepdims=True)
    np.testing.assert_allclose(terrain.normal(x, y), expected, rtol=0, atol=FD_TOL)
    np.testing.assert_allclose(terrain.gradient(x, y), np.stack((hx, hy), -1), rtol=0, atol=FD_TOL)


# ------------------------------------------------------------------------------------------
# Validation common to the analytic terrains
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("cls", "name"),
    [
        (Flat, "base_height"),
        (Step, "step_height"),
        (Step, "edge"),
        (Step, "direction_deg"),
        (Step, "base_height"),
        (Slope, "angle_deg"),
        (Slope, "direction_deg"),
        (Slope, "base_height"),
    ],
)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "0.1", None, True])
def test_analytic_rejects_non_finite_or_non_numbers(cls: type, name: str, bad: object) -> None:
    with pytest.raises(TerrainError, match=name) as info:
        cls(**{name: bad})
    assert info.value.field == name
    assert isinstance(info.value, ParameterError) and isinstance(info.value, ValueError)


def test_analytic_accepts_ints_and_numpy_scalars_as_floats() -> None:
    step = Step(step_height=np.float32(0.5), edge=1, direction_deg=np.int64(90))
    assert type(step.step_height) is float and type(step.edge) is float
    assert step == Step(step_height=0.5, edge=1.0)


def test_positional_arguments_are_refused() -> None:
    with pytest.raises(TypeError):
        Step(0.05)  # type: ignore[misc]


def test_dataclass_replace_recomputes_derived_values() -> None:
    slope = dataclasses.replace(Slope(angle_deg=10.0), direction_deg=0.0)
    np.testing.assert_allclose(slope.gradient(0.0, 0.0), (math.tan(math.radians(10.0)), 0.0))


# ------------------------------------------------------------------------------------------
# Plane terrains
# ------------------------------------------------------------------------------------------


def test_flat_height_and_exact_normal() -> None:
    flat = Flat(base_height=-0.25)
    x, y = _uniform(rng(7), 30, half=100.0)
    np.testing.assert_array_equal(flat.height(x, y), -0.25)
    np.testing.assert_array_equal(flat.gradient(x, y), 0.0)
    np.testing.assert_array_equal(flat.normal(x, y), np.broadcast_to([0.0, 0.0, 1.0], (30, 3)))


def _slope_cases() -> list[Slope]:
    gen = rng(8)
    cases = [Slope(), Slope(angle_deg=20.0), Slope(angle_deg=-15.0, direction_deg=0.0)]
    for _ in range(5):
        cases.append(
            Slope(
                angle_deg=float(gen.uniform(-80.0, 80.0)),
                direction_deg=float(gen.uniform(-720.0, 720.0)),
                origin=(float(gen.normal()), float(gen.normal())),
                base_height=float(gen.normal()),
            )
        )
    return cases


@pytest.mark.parametrize("slope", _slope_cases(), ids=lambda s: s.describe())
class TestSlope:
    def test_normal_is_the_exact_plane_normal(self, slope: Slope) -> None:
        a = math.radians(slope.angle_deg)
        d = math.radians(slope.direction_deg)
        expected = (-math.sin(a) * math.cos(d), -math.sin(a) * math.sin(d), math.cos(a))
        x, y = _uniform(rng(9), 40, half=50.0)
        np.testing.assert_allclose(
            slope.normal(x, y), np.broadcast_to(expected, (40, 3)), atol=PLANE_TOL, rtol=0
        )
        np.testing.assert_allclose(
            slope.height_and_normal(x, y)[1], slope.normal(x, y), atol=0, rtol=0
        )

    def test_height_at_origin_is_base(self, slope: Slope) -> None:
        assert slope.height(*slope.origin) == slope.base_height

    def test_rise_over_unit_distance_is_tan(self, slope: Slope) -> None:
        ux, uy = slope.direction
        gen = rng(10)
        for _ in range(10):
            px, py = gen.uniform(-3.0, 3.0, 2)
            rise = slope.height(px + ux, py + uy) - slope.height(px, py)
            across = slope.height(px - uy, py + ux) - slope.height(px, py)
            tan = math.tan(math.radians(slope.angle_deg))
            assert abs(rise - tan) < PLANE_TOL * max(1.0, abs(tan)) * 10
            assert abs(across) < PLANE_TOL * max(1.0, abs(tan)) * 10

    def test_gradient_is_tan_along_direction(self, slope: Slope) -> None:
        tan = math.tan(math.radians(slope.angle_deg))
        ux, uy = slope.direction
        np.testing.assert_allclose(
            slope.gradient(1.0, 2.0), (tan * ux, tan * uy), atol=PLANE_TOL, rtol=0
        )


def test_slope_default_rises_towards_plus_y() -> None:
    slope = Slope()
    assert slope.height(0.0, 1.0) > 0.0 > slope.height(0.0, -1.0)
    assert slope.height(5.0, 0.0) == 0.0
    assert slope.normal(0.0, 0.0)[1] < 0.0  # the normal leans away from the rising side


@pytest.mark.parametrize("angle", [90.0, -90.0, 90.0000001, 135.0, -400.0])
def test_slope_rejects_steep_angles(angle: float) -> None:
    with pytest.raises(TerrainError, match="angle_deg") as info:
        Slope(angle_deg=angle)
    assert info.value.field == "angle_deg"
    assert "-90 < angle_deg < 90" in str(info.value) and repr(angle) in str(info.value)


@pytest.mark.parametrize("origin", [(0.0,), (1.0, 2.0, 3.0), 5.0, (math.nan, 0.0), ("a", 0.0)])
def test_slope_rejects_bad_origins(origin: object) -> None:
    with pytest.raises(TerrainError, match="origin"):
        Slope(origin=origin)  # type: ignore[arg-type]


def test_slope_origin_becomes_a_tuple_of_floats() -> None:
    slope = Slope(origin=np.array([1, 2]))  # type: ignore[arg-type]
    assert slope.origin == (1.0, 2.0) and all(type(v) is float for v in slope.origin)


# ------------------------------------------------------------------------------------------
# Step
# ------------------------------------------------------------------------------------------


def test_step_default_is_raised_towards_plus_y() -> None:
    step = Step()
    assert step.height(0.0, 0.1) == 0.05
    assert step.height(0.0, -0.1) == 0.0
    assert step.height(1e3, -1e-300) == 0.0  # no cos(90 deg) residue moves the edge
    assert step.height(-1e3, 0.0) == 0.05


def test_step_edge_rule_raised_side_on_the_edge() -> None:
    step = Step(step_height=0.07, edge=0.25)
    x = rng(11).uniform(-10.0, 10.0, 20)
    np.testing.assert_array_equal(step.height(x, 0.25), 0.07)
    np.testing.assert_array_equal(step.height(x, np.nextafter(0.25, -1.0)), 0.0)
    np.testing.assert_array_equal(step.gradient(x, 0.25), 0.0)
    np.testing.assert_array_equal(step.normal(x, 0.25), np.broadcast_to([0.0, 0.0, 1.0], (20, 3)))


@pytest.mark.parametrize("direction", [0.0, 90.0, 180.0, 270.0, -90.0, 450.0])
def test_step_axis_directions_are_exact(direction: float) -> None:
    step = Step(step_height=0.1, edge=0.3, direction_deg=direction)
    ux, uy = step.direction
    assert (ux, uy) in {(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)}
    # On the edge line, far along it, exactly the raised height.
    along = np.array([-1e4, -1.0, 0.0, 1.0, 1e4])
    np.testing.assert_array_equal(step.height(0.3 * ux - along * uy, 0.3 * uy + along * ux), 0.1)


@pytest.mark.parametrize("seed", range(5))
def test_step_arbitrary_direction_and_negative_height(seed: int) -> None:
    gen = rng(100 + seed)
    height = float(gen.uniform(-0.2, 0.2))
    edge = float(gen.uniform(-1.0, 1.0))
    direction = float(gen.uniform(-360.0, 360.0))
    base = float(gen.uniform(-1.0, 1.0))
    step = Step(step_height=height, edge=edge, direction_deg=direction, base_height=base)
    u = np.array([math.cos(math.radians(direction)), math.sin(math.radians(direction))])
    perp = np.array([-u[1], u[0]])
    t = gen.uniform(1e-6, 2.0, 50) * gen.choice([-1.0, 1.0], 50)  # signed distance to the edge
    w = gen.uniform(-3.0, 3.0, 50)  # position along the edge
    p = (edge + t)[:, None] * u + w[:, None] * perp
    expected = np.where(t > 0, base + height, base)
    np.testing.assert_allclose(step.height(p[:, 0], p[:, 1]), expected, rtol=0, atol=0)
    np.testing.assert_allclose(step.signed_distance(p[:, 0], p[:, 1]), t, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(step.gradient(p[:, 0], p[:, 1]), 0.0)


def test_step_drop() -> None:
    drop = Step(step_height=-0.1, direction_deg=0.0)
    assert drop.height(1.0, 0.0) == -0.1
    assert drop.height(0.0, 5.0) == -0.1  # the edge (s == 0) takes the s >= 0 side's height
    assert drop.height(-1.0, 0.0) == 0.0


def test_step_describe_mentions_height_and_direction() -> None:
    text = Step(step_height=-0.05, direction_deg=30.0).describe()
    assert "-0.05 m" in text and "30 deg" in text


# ------------------------------------------------------------------------------------------
# Compound
# ------------------------------------------------------------------------------------------


COMPOUND_PARTS: list[tuple[Terrain, ...]] = [
    (Slope(angle_deg=10.0), Step(step_height=0.05)),
    (Flat(base_height=0.1), Slope(angle_deg=-7.0, direction_deg=33.0), STEP_DIAG),
    (WAVY_FIELD, Slope(angle_deg=3.0, direction_deg=0.0)),
    (RANDOM_FIELD,),
]


@pytest.mark.parametrize(
    "parts", COMPOUND_PARTS, ids=lambda p: "+".join(type(t).__name__ for t in p)
)
def test_compound_equals_sum_of_parts(parts: tuple[Terrain, ...]) -> None:
    compound = Compound(*parts)
    assert Compound(terrains=list(parts)) == compound
    assert compound.terrains == parts
    x, y = _uniform(rng(12), 300, half=1.2)
    np.testing.assert_allclose(
        compound.height(x, y), sum(p.height(x, y) for p in parts), rtol=0, atol=1e-15
    )
    gradient = sum(p.gradient(x, y) for p in parts)
    np.testing.assert_allclose(compound.gradient(x, y), gradient, rtol=0, atol=1e-15)
    raw = np.concatenate((-gradient, np.ones((len(x), 1))), axis=-1)
    np.testing.assert_allclose(
        compound.normal(x, y),
        raw / np.linalg.norm(raw, axis=-1, keepdims=True),
        atol=UNIT_TOL,
        rtol=0,
    )


def test_compound_step_on_slope() -> None:
    compound = Compound.step_on_slope(0.05, 10.0)
    assert compound == Compound(Slope(angle_deg=10.0), Step(step_height=0.05))
    slope = Slope(angle_deg=10.0)
    # Either tread has the slope's normal (the step adds no gradient).
    for y in (-0.5, 0.0, 0.5):
        np.testing.assert_allclose(
            compound.normal(0.2, y), slope.normal(0.2, y), atol=PLANE_TOL, rtol=0
        )
    assert compound.height(0.0, 0.0) == 0.05  # on the edge: the raised side
    assert compound.height(0.0, -1e-9) < 1e-9
    tan = math.tan(math.radians(10.0))
    assert abs(compound.height(0.0, 1.0) - (tan + 0.05)) < PLANE_TOL


def test_compound_step_on_slope_directions() -> None:
    compound = Compound.step_on_slope(
        0.1,
        5.0,
        edge=0.3,
        direction_deg=0.0,
        slope_direction_deg=90.0,
        origin=(1.0, 1.0),
        base_height=2.0,
    )
    slope, step = compound.terrains
    assert slope == Slope(angle_deg=5.0, direction_deg=90.0, origin=(1.0, 1.0), base_height=2.0)
    assert step == Step(step_height=0.1, edge=0.3, direction_deg=0.0)


def test_compound_of_compounds() -> None:
    inner = Compound(Slope(), Step())
    outer = Compound(inner, Flat(base_height=1.0))
    assert outer.height(0.0, 1.0) == pytest.approx(inner.height(0.0, 1.0) + 1.0, abs=1e-15)


def test_compound_rejects_bad_parts() -> None:
    with pytest.raises(TerrainError, match="terrains") as info:
        Compound()
    assert "at least one" in str(info.value)
    with pytest.raises(TerrainError, match="terrains"):
        Compound(terrains=())
    with pytest.raises(TerrainError, match="terrains"):
        Compound(Flat(), 3.0)  # type: ignore[arg-type]
    with pytest.raises(TerrainError, match="terrains"):
        Compound(Flat(), terrains=(Flat(),))
    with pytest.raises(TerrainError, match="terrains"):
        Compound(terrains=5)  # type: ignore[arg-type]


def test_compound_replace_and_hash() -> None:
    compound = Compound(Slope(), Step())
    assert hash(compound) == hash(Compound(terrains=(Slope(), Step())))
    other = dataclasses.replace(compound, terrains=(Flat(),))
    assert other.terrains == (Flat(),)
    assert other.normal(0.0, 0.0).tolist() == [0.0, 0.0, 1.0]


# ------------------------------------------------------------------------------------------
# Heightfield
# ------------------------------------------------------------------------------------------


def _random_grid(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    gen = rng(200 + seed)
    x = np.cumsum(gen.uniform(0.05, 0.3, 9)) - 1.0
    y = np.cumsum(gen.uniform(0.05, 0.3, 6)) - 0.5
    z = gen.normal(0.0, 0.05, (9, 6))
    return x, y, z


@pytest.mark.parametrize("seed", range(3))
def test_heightfield_reproduces_nodes_exactly(seed: int) -> None:
    x, y, z = _random_grid(seed)
    hf = Heightfield(x, y, z)
    gx, gy = np.meshgrid(x, y, indexing="ij")
    np.testing.assert_array_equal(hf.height(gx, gy), z)
    h, _ = hf.height_and_normal(gx, gy)
    np.testing.assert_array_equal(h, z)


@pytest.mark.parametrize("seed", range(3))
def test_heightfield_reproduces_affine_function_exactly(seed: int) -> None:
    gen = rng(300 + seed)
    a, b, c = gen.normal(size=3)
    x, y, _ = _random_grid(seed)
    hf = Heightfield.from_function(lambda gx, gy: a + b * gx + c * gy, x, y)
    # Random interior points, plus every node and points on the grid lines.
    px = np.concatenate((gen.uniform(x[0], x[-1], 300), np.repeat(x, y.size), gen.choice(x, 50)))
    py = np.concatenate(
        (gen.uniform(y[0], y[-1], 300), np.tile(y, x.size), gen.uniform(y[0], y[-1], 50))
    )
    np.testing.assert_allclose(hf.height(px, py), a + b * px + c * py, rtol=0, atol=AFFINE_TOL)
    np.testing.assert_allclose(
        hf.gradient(px, py), np.broadcast_to([b, c], (px.size, 2)), rtol=0, atol=AFFINE_TOL
    )
    raw = np.array([-b, -c, 1.0])
    np.testing.assert_allclose(
        hf.normal(px, py),
        np.broadcast_to(raw / np.linalg.norm(raw), (px.size, 3)),
        rtol=0,
        atol=AFFINE_TOL,
    )


def test_heightfield_clamps_outside_the_grid() -> None:
    a, b, c = 0.2, 0.5, -0.3
    x = np.linspace(-1.0, 1.0, 5)
    y = np.linspace(0.0, 2.0, 3)
    hf = Heightfield.from_function(lambda gx, gy: a + b * gx + c * gy, x, y)
    # Beyond x: the border value at x = 1 (or -1), gradient (0, c).
    assert hf.height(5.0, 0.7) == pytest.approx(a + b * 1.0 + c * 0.7, abs=AFFINE_TOL)
    assert hf.height(-5.0, 0.7) == pytest.approx(a - b + c * 0.7, abs=AFFINE_TOL)
    np.testing.assert_allclose(hf.gradient(5.0, 0.7), (0.0, c), atol=AFFINE_TOL, rtol=0)
    np.testing.assert_allclose(hf.gradient(-5.0, 0.7), (0.0, c), atol=AFFINE_TOL, rtol=0)
    # Beyond y: gradient (b, 0).
    assert hf.height(0.3, 9.0) == pytest.approx(a + b * 0.3 + c * 2.0, abs=AFFINE_TOL)
    np.testing.assert_allclose(hf.gradient(0.3, -9.0), (b, 0.0), atol=AFFINE_TOL, rtol=0)
    # Beyond a corner: the corner's height, zero gradient, normal +z.
    assert hf.height(3.0, -3.0) == pytest.approx(a + b, abs=AFFINE_TOL)
    np.testing.assert_array_equal(hf.gradient(3.0, -3.0), (0.0, 0.0))
    np.testing.assert_array_equal(hf.normal(3.0, -3.0), (0.0, 0.0, 1.0))
    # On the border itself the gradient is the border cell's (not clamped).
    np.testing.assert_allclose(hf.gradient(1.0, 2.0), (b, c), atol=AFFINE_TOL, rtol=0)


def test_heightfield_gradient_on_shared_cell_edge_uses_plus_side() -> None:
    # A V-shaped valley along x: slope -1 for x < 0 and +1 for x > 0.
    x = np.array([-1.0, 0.0, 1.0, 3.0])
    y = np.array([0.0, 1.0])
    z = np.abs(x)[:, None] * np.ones((1, 2))
    hf = Heightfield(x, y, z)
    np.testing.assert_array_equal(hf.gradient(0.0, 0.5), (1.0, 0.0))  # + side cell
    np.testing.assert_array_equal(hf.gradient(-1.0, 0.5), (-1.0, 0.0))  # first line: first cell
    np.testing.assert_array_equal(hf.gradient(1.0, 0.5), (1.0, 0.0))
    np.testing.assert_array_equal(hf.gradient(3.0, 0.5), (1.0, 0.0))  # last line: last cell
    np.testing.assert_array_equal(hf.gradient(np.nextafter(0.0, -1.0), 0.5), (-1.0, 0.0))
    # The same rule in y.
    hft = Heightfield(y, x, z.T)
    np.testing.assert_array_equal(hft.gradient(0.5, 0.0), (0.0, 1.0))


def test_heightfield_cell_interpolation_is_bilinear() -> None:
    hf = Heightfield([0.0, 2.0], [0.0, 1.0], [[0.0, 1.0], [2.0, 5.0]])
    # h = 0 (1-tx)(1-ty) + 2 tx (1-ty) + 1 (1-tx) ty + 5 tx ty at tx = 0.25, ty = 0.5.
    assert hf.height(0.5, 0.5) == pytest.approx(2 * 0.25 * 0.5 + 0.75 * 0.5 + 5 * 0.25 * 0.5)
    # dh/dx = ((2-0)(1-ty) + (5-1) ty) / 2, dh/dy = (1-0)(1-tx) + (5-2) tx.
    np.testing.assert_allclose(hf.gradient(0.5, 0.5), (1.5, 1.5), rtol=0, atol=1e-15)


def test_heightfield_arrays_are_read_only_copies() -> None:
    x, y, z = _random_grid(0)
    hf = Heightfield(x=x, y=y, z=z)
    for name in ("x", "y", "z"):
        array = getattr(hf, name)
        assert not array.flags.writeable
        with pytest.raises(ValueError):
            array[0] = 1.0
    before = hf.height(0.0, 0.0)
    z[...] = 7.0
    x[...] = 0.0
    assert hf.height(0.0, 0.0) == before
    clone = pickle.loads(pickle.dumps(hf))
    assert not clone.z.flags.writeable and clone == hf


def test_heightfield_accepts_lists_and_ints() -> None:
    hf = Heightfield([0, 1, 2], [0, 1], [[0, 0], [1, 1], [2, 2]])
    assert hf.x.dtype == np.float64 and hf.z.dtype == np.float64
    assert hf.height(1.5, 0.5) == 1.5
    assert hf.bounds == ((0.0, 2.0), (0.0, 1.0))


def test_heightfield_equality_and_hash() -> None:
    x, y, z = _random_grid(1)
    a = Heightfield(x, y, z)
    b = Heightfield(x.copy(), y.copy(), z.copy(), source="somewhere.npz")
    assert a == b and hash(a) == hash(b)
    assert a != Heightfield(x, y, z + 1.0)
    assert a != Flat()
    assert "9 x 6" in repr(a)


BAD_FIELDS: list[tuple[str, str, dict[str, object]]] = [
    ("x-nan", "x", {"x": [0.0, math.nan, 2.0]}),
    ("y-nan", "y", {"y": [0.0, math.nan]}),
    ("z-nan", "z", {"z": [[0.0, 1.0], [math.nan, 0.0], [0.0, 0.0]]}),
    ("x-inf", "x", {"x": [0.0, 1.0, math.inf]}),
    ("y-inf", "y", {"y": [-math.inf, 1.0]}),
    ("z-inf", "z", {"z": [[0.0, 1.0], [0.0, -math.inf], [0.0, 0.0]]}),
    ("x-non-monotone", "x", {"x": [0.0, 2.0, 1.0]}),
    ("y-decreasing", "y", {"y": [1.0, 0.0]}),
    ("x-repeated", "x", {"x": [0.0, 1.0, 1.0]}),
    ("y-repeated", "y", {"y": [0.5, 0.5]}),
    ("z-shape-transposed", "z", {"z": np.zeros((2, 3))}),
    ("z-shape-1d", "z", {"z": np.zeros(6)}),
    ("x-too-few", "x", {"x": [0.0], "z": np.zeros((1, 2))}),
    ("y-too-few", "y", {"y": [], "z": np.zeros((3, 0))}),
    ("x-2d", "x", {"x": np.zeros((3, 1))}),
    ("x-not-numbers", "x", {"x": ["a", "b", "c"]}),
    ("z-not-numbers", "z", {"z": "flat"}),
]


@pytest.mark.parametrize(("field", "changes"), [pytest.param(f, c, id=i) for i, f, c in BAD_FIELDS])
def test_heightfield_rejections(field: str, changes: dict[str, object]) -> None:
    kwargs: dict[str, object] = {"x": [0.0, 1.0, 2.0], "y": [0.0, 1.0], "z": np.zeros((3, 2))}
    kwargs.update(changes)
    with pytest.raises(TerrainError) as info:
        Heightfield(**kwargs)  # type: ignore[arg-type]
    assert info.value.field == field
    assert str(info.value).startswith(f"{field}: ")


def test_heightfield_rejection_messages_name_the_value() -> None:
    with pytest.raises(TerrainError, match=r"nan at index 1"):
        Heightfield([0.0, math.nan], [0.0, 1.0], np.zeros((2, 2)))
    with pytest.raises(TerrainError, match=r"repeated value 1.0 at indices 1 and 2"):
        Heightfield([0.0, 1.0, 1.0], [0.0, 1.0], np.zeros((3, 2)))
    with pytest.raises(TerrainError, match=r"\(3, 2\).*got shape \(2, 3\)"):
        Heightfield([0.0, 1.0, 2.0], [0.0, 1.0], np.zeros((2, 3)))


def test_heightfield_from_function() -> None:
    x = np.linspace(0.0, 1.0, 4)
    y = np.linspace(-1.0, 1.0, 3)
    hf = Heightfield.from_function(lambda gx, gy: gx**2 - gy, x, y)
    np.testing.assert_array_equal(hf.z, x[:, None] ** 2 - y[None, :])
    flat = Heightfield.from_function(lambda gx, gy: 0.5, x, y)  # a scalar broadcasts
    np.testing.assert_array_equal(flat.z, 0.5)
    with pytest.raises(TerrainError, match="^f: "):
        Heightfield.from_function(lambda gx, gy: np.zeros(7), x, y)
    with pytest.raises(TerrainError, match="^x: "):
        Heightfield.from_function(lambda gx, gy: gx, [1.0, 0.0], y)


@pytest.mark.parametrize("suffix", [".npz", ".csv", ".NPZ"])
def test_heightfield_save_and_from_file_round_trip(tmp_path: Path, suffix: str) -> None:
    hf = Heightfield.from_function(
        lambda gx, gy: 0.1 * np.sin(gx) * np.cos(3 * gy) + 1 / 3,
        np.linspace(-1, 1, 7),
        np.geomspace(0.1, 2, 5),
    )
    path = tmp_path / f"field{suffix}"
    hf.save(path)
    loaded = Heightfield.from_file(path)
    assert loaded == hf  # bit-for-bit, the CSV too (17 significant digits)
    assert loaded.source == str(path)
    assert loaded.spec == f"heightfield:{path}"
    assert str(path) in loaded.describe()
    assert Heightfield.from_file(str(path)) == hf
    assert parse_terrain(f"heightfield:{path}") == hf


def test_heightfield_csv_documented_layout(tmp_path: Path) -> None:
    # Header x,y,z, one row per node in any order, '#' comments and blank lines ignored.
    text = "# a 3 x 2 grid\nx, y, z\n\n1.0,0.0,0.5\n0.0,0.0,0.0\n2.0,1.0,3.0\n0.0,1.0,1.0\n"
    text += "2.0,0.0,2.0\n1.0,1.0,1.5\n"
    path = tmp_path / "grid.csv"
    path.write_text(text)
    hf = Heightfield.from_file(path)
    np.testing.assert_array_equal(hf.x, [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(hf.y, [0.0, 1.0])
    np.testing.assert_array_equal(hf.z, [[0.0, 1.0], [0.5, 1.5], [2.0, 3.0]])


def test_heightfield_npz_written_by_numpy(tmp_path: Path) -> None:
    path = tmp_path / "grid.npz"
    np.savez(path, x=[0.0, 1.0], y=[0.0, 2.0, 3.0], z=np.arange(6.0).reshape(2, 3), extra=[1])
    hf = Heightfield.from_file(path)
    assert hf.z.shape == (2, 3) and hf.height(1.0, 3.0) == 5.0


BAD_FILES: list[tuple[str, str, str, str]] = [
    ("bad-extension", "grid.txt", "x,y,z\n0,0,0\n", "path"),
    ("no-extension", "grid", "", "path"),
    ("csv-no-header", "g.csv", "0,0,0\n0,1,0\n1,0,0\n1,1,0\n", "path"),
    ("csv-empty", "g.csv", "", "path"),
    ("csv-header-only", "g.csv", "x,y,z\n", "path"),
    ("csv-not-numbers", "g.csv", "x,y,z\n0,0,a\n", "path"),
    ("csv-two-columns", "g.csv", "x,y,z\n0,0\n0,1\n", "path"),
    ("csv-incomplete-grid", "g.csv", "x,y,z\n0,0,0\n0,1,0\n1,0,0\n", "path"),
    ("csv-duplicate-node", "g.csv", "x,y,z\n0,0,0\n0,0,1\n1,1,0\n1,0,0\n", "path"),
    ("csv-nan-height", "g.csv", "x,y,z\n0,0,0\n0,1,nan\n1,0,0\n1,1,0\n", "z"),
    ("csv-inf-x", "g.csv", "x,y,z\n0,0,0\n0,1,0\ninf,0,0\ninf,1,0\n", "x"),
    ("csv-one-x", "g.csv", "x,y,z\n0,0,0\n0,1,0\n", "x"),
    ("npz-corrupt", "g.npz", "not a zip file", "path"),
]


@pytest.mark.parametrize(
    ("name", "content", "field"), [pytest.param(n, c, f, id=i) for i, n, c, f in BAD_FILES]
)
def test_heightfield_from_file_rejections(
    tmp_path: Path, name: str, content: str, field: str
) -> None:
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(TerrainError) as info:
        Heightfield.from_file(path)
    assert info.value.field == field
    assert str(info.value).startswith(f"{field}: ")
    assert name in str(info.value)  # the message names the file


def test_heightfield_from_file_missing_file_and_arrays(tmp_path: Path) -> None:
    with pytest.raises(TerrainError, match="^path: no such file"):
        Heightfield.from_file(tmp_path / "absent.npz")
    path = tmp_path / "partial.npz"
    np.savez(path, x=[0.0, 1.0], y=[0.0, 1.0])
    with pytest.raises(TerrainError, match="^path: .*lacks the array.*z"):
        Heightfield.from_file(path)
    path = tmp_path / "bad.npz"
    np.savez(path, x=[0.0, 1.0], y=[1.0, 0.0], z=np.zeros((2, 2)))
    with pytest.raises(TerrainError, match=r"^y: .*bad\.npz"):
        Heightfield.from_file(path)


def test_heightfield_save_rejects_other_extensions(tmp_path: Path) -> None:
    with pytest.raises(TerrainError, match="^path: unsupported file extension '.json'"):
        RANDOM_FIELD.save(tmp_path / "grid.json")
    assert not (tmp_path / "grid.json").exists()


def test_heightfield_random_is_seeded_smooth_and_scaled() -> None:
    a = Heightfield.random(7, extent_m=3.0, resolution_m=0.1, amplitude_m=0.04)
    assert a == Heightfield.random(7, extent_m=3.0, resolution_m=0.1, amplitude_m=0.04)
    assert a != Heightfield.random(8, extent_m=3.0, resolution_m=0.1, amplitude_m=0.04)
    assert a.x.size == a.y.size == 31
    assert a.bounds == ((-1.5, 1.5), (-1.5, 1.5))
    assert np.max(np.abs(a.z)) == pytest.approx(0.04, rel=1e-15)
    # Smooth: neighbouring nodes differ by much less than the amplitude.
    assert np.max(np.abs(np.diff(a.z, axis=0))) < 0.5 * 0.04
    flat = Heightfield.random(1, amplitude_m=0.0)
    np.testing.assert_array_equal(flat.z, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"seed": True}, "seed"),
        ({"extent_m": 0.0}, "extent_m"),
        ({"extent_m": math.inf}, "extent_m"),
        ({"resolution_m": 0.0}, "resolution_m"),
        ({"resolution_m": 3.0}, "resolution_m"),
        ({"resolution_m": 1e-6}, "resolution_m"),
        ({"amplitude_m": -0.1}, "amplitude_m"),
        ({"amplitude_m": math.nan}, "amplitude_m"),
        ({"n_modes": 0}, "n_modes"),
    ],
)
def test_heightfield_random_rejections(kwargs: dict[str, object], field: str) -> None:
    args: dict[str, object] = {"seed": 0, "extent_m": 2.0, "resolution_m": 0.1}
    args.update(kwargs)
    with pytest.raises(TerrainError) as info:
        Heightfield.random(**args)  # type: ignore[arg-type]
    assert info.value.field == field


# ------------------------------------------------------------------------------------------
# parse_terrain and spec
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("flat", Flat()),
        ("flat:0.2", Flat(base_height=0.2)),
        ("flat:-1e-3", Flat(base_height=-0.001)),
        ("step:0.05", Step(step_height=0.05)),
        ("step:-0.1", Step(step_height=-0.1)),
        ("step:0.05:0.3", Step(step_height=0.05, edge=0.3)),
        ("slope:10", Slope(angle_deg=10.0)),
        ("slope:-20.5", Slope(angle_deg=-20.5)),
        ("compound:0.05:10", Compound.step_on_slope(0.05, 10.0)),
        ("compound:-0.05:15:0.1", Compound.step_on_slope(-0.05, 15.0, edge=0.1)),
        ("  STEP : 0.05 ", Step(step_height=0.05)),
        ("Slope:1e1", Slope(angle_deg=10.0)),
    ],
)
def test_parse_terrain_accepted_forms(spec: str, expected: Terrain) -> None:
    terrain = parse_terrain(spec)
    assert terrain == expected
    assert terrain.spec is not None
    assert parse_terrain(terrain.spec) == terrain


def test_spec_strings() -> None:
    assert Flat().spec == "flat"
    assert Step().spec == "step:0.05"
    assert Slope().spec == "slope:10"
    assert Step(step_height=0.1, edge=-0.2).spec == "step:0.1:-0.2"
    assert Compound.step_on_slope(0.05, 10.0).spec == "compound:0.05:10"
    assert Compound(Step(), Slope()).spec == "compound:0.05:10"
    assert Step(direction_deg=0.0).spec is None
    assert Slope(origin=(1.0, 0.0)).spec is None
    assert Compound(Flat(), Step()).spec is None
    assert RANDOM_FIELD.spec is None


@pytest.mark.parametrize(
    "spec",
    [
        "",
        "   ",
        "bogus",
        "flat:",
        "flat:1:2",
        "step",
        "step:",
        "step:abc",
        "step:0.05:0.1:0.2",
        "step:nan",
        "slope",
        "slope:95",
        "slope:90",
        "slope:inf",
        "slope:10:20",
        "compound:0.05",
        "compound:0.05:100",
        "heightfield",
        "heightfield:",
        "heightfield:/nonexistent/grid.npz",
        "heightfield:grid.txt",
        "step:0,05",
    ],
)
def test_parse_terrain_rejects_bad_strings(spec: str) -> None:
    with pytest.raises(TerrainError) as info:
        parse_terrain(spec)
    assert info.value.field == "terrain"
    message = str(info.value)
    assert message.startswith("terrain: ")
    assert repr(spec) in message
    assert TERRAIN_FORMS in message


def test_parse_terrain_rejects_non_strings() -> None:
    with pytest.raises(TerrainError, match="terrain"):
        parse_terrain(0.05)  # type: ignore[arg-type]


def test_parse_terrain_keeps_the_cause() -> None:
    with pytest.raises(TerrainError) as info:
        parse_terrain("slope:95")
    assert "angle_deg" in str(info.value) and "-90 < angle_deg < 90" in str(info.value)
    assert isinstance(info.value.__cause__, TerrainError)
