"""Unit tests of the user's own ground: any Terrain sampled for the kernel, heightfields from
arrays, images and GeoTIFF files, and the seeded stairs and boulder generators."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from uavland import kernel
from uavland.errors import ParameterError
from uavland.scenarios import drop_test
from uavland.simulation import Simulation, State, pack_terrain
from uavland.terrain import (
    SAMPLING_TOLERANCE_M,
    Compound,
    Flat,
    Heightfield,
    Slope,
    Terrain,
    TerrainSampling,
    TerrainSamplingWarning,
    boulder_layout,
    sample_terrain,
)
from uavland.vehicle.model import Vehicle

# The bilinear interpolant's error peaks at the cell centres for a terrain whose second
# derivatives are constant over a cell; a smooth terrain's third-order terms can move the peak
# slightly off them (on the bumps below 20000 random points reach 0.99 of the reported bound);
# 5 % is margin, far from a wrong bound (factors of 2 and more).
BOUND_SLACK = 1.05
# Heights that are rounded products of a few floats (ulp-level agreement).
EXACT_TOL = 1e-12
# The paper's UAV's default sampled square: its farthest footpad 0.4 m from the base, plus
# the 1 m travel margin [m].
UAV_HALF_EXTENT_M = 1.4


@dataclass(frozen=True)
class Bumps(Terrain):
    """A user's terrain written as the Terrain docstring says: egg-box bumps."""

    amplitude_m: float = 0.02
    wavelength_m: float = 0.8

    def height(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        k = 2.0 * math.pi / self.wavelength_m
        return np.asarray(self.amplitude_m * np.sin(k * np.asarray(x)) * np.cos(k * np.asarray(y)))

    def gradient(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        k = 2.0 * math.pi / self.wavelength_m
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        out = np.empty((*xa.shape, 2))
        out[..., 0] = self.amplitude_m * k * np.cos(k * xa) * np.cos(k * ya)
        out[..., 1] = -self.amplitude_m * k * np.sin(k * xa) * np.sin(k * ya)
        return out

    def describe(self) -> str:
        return f"bumps of {self.amplitude_m} m every {self.wavelength_m} m"


class Holes(Bumps):
    """A terrain whose height is NaN somewhere (a user's bug)."""

    def height(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        h = super().height(x, y)
        return np.where(np.asarray(x) > 0.5, np.nan, h)


@pytest.fixture(scope="module")
def uav() -> Vehicle:
    return Vehicle.paper()


# ---------------------------------------------------------------- any Terrain runs


def test_a_user_terrain_runs_in_drop_test_within_its_reported_error() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", TerrainSamplingWarning)  # 1 cm is fine for these bumps
        result = drop_test(None, Bumps(), vz=1.0, duration=0.5)
    meta = result.trajectory.meta["terrain_sampling"]
    assert meta["resolution_m"] == 0.01
    assert meta["nodes"] == [281, 281]
    assert meta["height_error_m"] <= SAMPLING_TOLERANCE_M
    assert not result.metrics["overturned"]
    assert result.metrics["touchdown_time_s"] is not None
    # the same sampling by hand gives the same grid, and its error anywhere in the square is
    # within the reported bound
    field, report = sample_terrain(Bumps(), half_extent_m=UAV_HALF_EXTENT_M)
    assert report.to_dict() == meta
    rng = np.random.default_rng(11)
    x, y = rng.uniform(-UAV_HALF_EXTENT_M, UAV_HALF_EXTENT_M, (2, 20000))
    error = np.max(np.abs(Bumps().height(x, y) - field.height(x, y)))
    assert error <= BOUND_SLACK * report.height_error_m
    assert error > 0.5 * report.height_error_m  # the bound is not loose either


def test_a_coarse_sampling_warns_with_its_error(uav: Vehicle) -> None:
    with pytest.warns(TerrainSamplingWarning, match="departs from its interpolation"):
        sim = Simulation(uav, Bumps(), terrain_sampling=TerrainSampling(resolution_m=0.05))
    report = sim.terrain_sampling_report
    assert report is not None
    assert report.height_error_m > SAMPLING_TOLERANCE_M
    assert report.resolution_m == 0.05


def test_a_footpad_leaving_the_sampled_square_warns(uav: Vehicle) -> None:
    sampling = TerrainSampling(half_extent_m=0.2)  # smaller than the 0.4 m footprint
    sim = Simulation(uav, Bumps(), terrain_sampling=sampling)
    q = uav.nominal_configuration()
    q[2] += 0.5  # well clear of the 2 cm bumps
    with pytest.warns(TerrainSamplingWarning, match="left the sampled square"):
        sim.run(State(0.0, q, np.zeros(0)), 0.01)


def test_only_the_parts_without_compiled_form_are_sampled() -> None:
    slope = Slope(angle_deg=5.0)
    prims, field, report = pack_terrain(
        Compound(slope, Bumps()), lambda t: sample_terrain(t, half_extent_m=0.5)
    )
    assert [int(k) for k in prims[:, 0]] == [kernel.T_SLOPE, kernel.T_HEIGHTFIELD]
    assert report is not None and report.terrain == Bumps().describe()
    assert field is not None and field.bounds == ((-0.5, 0.5), (-0.5, 0.5))
    # a heightfield on its own is used as it is, with no report
    own = Heightfield.random(3)
    assert pack_terrain(own)[1:] == (own, None)


def test_without_a_sampler_a_user_terrain_is_refused() -> None:
    with pytest.raises(ParameterError, match="Bumps has no compiled form"):
        pack_terrain(Bumps())


def test_sampling_is_aligned_to_the_lattice() -> None:
    field = Heightfield.sample(Flat(), half_extent_m=0.1, center_xy=(0.003, -0.2))
    assert np.allclose(field.x / 0.01, np.round(field.x / 0.01), atol=1e-9, rtol=0.0)
    (x0, x1), (y0, y1) = field.bounds
    assert x0 <= 0.003 - 0.1 and x1 >= 0.003 + 0.1 and y0 <= -0.3 and y1 >= -0.1
    assert x1 - x0 < 0.2 + 2 * 0.01 + EXACT_TOL


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"half_extent_m": -1.0}, "half_extent_m"),
        ({"half_extent_m": 1.0, "resolution_m": 0.0}, "resolution_m"),
        ({"half_extent_m": 100.0, "resolution_m": 0.001}, "nodes per axis"),
        ({"half_extent_m": 1.0, "center_xy": (0.0,)}, "center_xy"),
    ],
)
def test_sample_refuses_bad_arguments(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        Heightfield.sample(Bumps(), **kwargs)  # type: ignore[arg-type]


def test_sample_refuses_non_finite_heights() -> None:
    with pytest.raises(ParameterError, match=r"Holes.height returned nan at \(0.51"):
        Heightfield.sample(Holes(), half_extent_m=1.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"resolution_m": -0.01},
        {"half_extent_m": 0.0},
        {"tolerance_m": -1.0},
        {"travel_margin_m": math.nan},
        {"center_xy": (1.0, 2.0, 3.0)},
    ],
)
def test_terrain_sampling_validates(kwargs: dict[str, object]) -> None:
    with pytest.raises(ParameterError):
        TerrainSampling(**kwargs)  # type: ignore[arg-type]


# ---------------------------------------------------------------- from data


def test_from_array_round_trips_the_heights_at_the_nodes() -> None:
    heights = np.random.default_rng(5).uniform(-0.05, 0.05, (7, 9))
    field = Heightfield.from_array(heights, (0.02, 0.03), origin=(1.0, -2.0))
    assert np.array_equal(field.z, heights)
    assert np.allclose(field.x, 1.0 + 0.02 * np.arange(7), atol=EXACT_TOL, rtol=0.0)
    assert np.allclose(field.y, -2.0 + 0.03 * np.arange(9), atol=EXACT_TOL, rtol=0.0)
    gx, gy = np.meshgrid(field.x, field.y, indexing="ij")
    assert np.array_equal(field.height(gx, gy), heights)
    # default origin: centred on the world origin
    centred = Heightfield.from_array(heights, 0.5)
    assert centred.bounds == ((-1.5, 1.5), (-2.0, 2.0))


@pytest.mark.parametrize(
    ("heights", "cell_size", "origin", "match"),
    [
        (np.zeros((3, 3)), -0.1, None, "cell_size"),
        (np.zeros((3, 3)), 0.0, None, "cell_size"),
        (np.zeros((3, 3)), (0.1, math.nan), None, "cell_size"),
        (np.zeros((3, 3)), (0.1, 0.1, 0.1), None, "cell_size"),
        (np.array([[0.0, 1.0], [np.nan, 0.0]]), 0.1, None, r"nan at index \(1, 0\)"),
        (np.zeros(5), 0.1, None, "2-D array"),
        (np.zeros((2, 2, 2)), 0.1, None, "2-D array"),
        (np.zeros((1, 5)), 0.1, None, "at least 2 x 2"),
        (np.zeros((3, 3)), 0.1, (0.0,), "origin"),
        ("not heights", 0.1, None, "heights"),
    ],
)
def test_from_array_refuses_bad_inputs(
    heights: object, cell_size: object, origin: object, match: str
) -> None:
    with pytest.raises(ParameterError, match=match):
        Heightfield.from_array(heights, cell_size, origin)  # type: ignore[arg-type]


def test_from_image_maps_grey_to_heights_north_up(tmp_path: Path) -> None:
    image_module = pytest.importorskip("PIL.Image")
    grey = np.zeros((3, 4), dtype=np.uint16)  # 3 rows (y), 4 columns (x)
    grey[0, 0] = 65535  # top-left: smallest x, largest y
    grey[2, 3] = 32768
    path = tmp_path / "dem16.png"
    image_module.fromarray(grey).save(path)
    field = Heightfield.from_image(path, 0.1, (-0.5, 1.5), origin=(0.0, 0.0))
    assert field.z.shape == (4, 3)
    assert field.bounds == ((0.0, 0.30000000000000004), (0.0, 0.2))
    assert field.z[0, 2] == pytest.approx(1.5, abs=EXACT_TOL)
    assert field.z[3, 0] == pytest.approx(-0.5 + 2.0 * 32768 / 65535, abs=EXACT_TOL)
    assert field.z[1, 1] == pytest.approx(-0.5, abs=EXACT_TOL)
    assert field.spec is None  # not a heightfield:PATH that parse_terrain reads
    assert "dem16.png" in field.describe()
    # an 8-bit colour image is read as its grey (luma)
    rgb = np.zeros((2, 2, 3), dtype=np.uint8)
    rgb[..., :] = 255
    rgb_path = tmp_path / "white.png"
    image_module.fromarray(rgb).save(rgb_path)
    white = Heightfield.from_image(rgb_path, 0.1, (0.0, 0.2))
    assert np.allclose(white.z, 0.2, atol=EXACT_TOL, rtol=0.0)


def test_from_image_refuses_a_missing_or_unreadable_file(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="no such file"):
        Heightfield.from_image(tmp_path / "none.png", 0.1, (0.0, 1.0))
    junk = tmp_path / "junk.png"
    junk.write_text("not an image")
    pytest.importorskip("PIL")
    with pytest.raises(ParameterError, match="cannot read"):
        Heightfield.from_image(junk, 0.1, (0.0, 1.0))


def _write_geotiff(
    path: Path,
    heights: NDArray[np.float64],
    *,
    west: float,
    north: float,
    cell: tuple[float, float],
    crs: str | None = "EPSG:32633",
    rotation_deg: float = 0.0,
    nodata: float | None = None,
) -> None:
    rasterio = pytest.importorskip("rasterio")
    from affine import Affine

    transform = (
        Affine.translation(west, north)
        @ Affine.rotation(rotation_deg)
        @ Affine.scale(cell[0], -cell[1])
    )
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        height=heights.shape[0],
        width=heights.shape[1],
        count=1,
        dtype="float64",
        crs=crs,
        transform=transform,
        nodata=nodata,
    ) as dataset:
        dataset.write(heights, 1)


def test_from_geotiff_takes_cell_size_and_origin_from_the_transform(tmp_path: Path) -> None:
    rows = np.arange(20.0).reshape(4, 5)  # 4 rows (north to south), 5 columns (west to east)
    path = tmp_path / "dem.tif"
    _write_geotiff(path, rows, west=500000.0, north=4000000.0, cell=(2.0, 3.0))
    field = Heightfield.from_geotiff(path)
    # pixel centres: x = west + 2 (c + 1/2), y = north - 3 (r + 1/2), y increasing
    assert np.array_equal(field.x, 500001.0 + 2.0 * np.arange(5))
    assert np.array_equal(field.y, 4000000.0 - 10.5 + 3.0 * np.arange(4))
    assert field.z[0, 3] == rows[0, 0]  # the north-west pixel: smallest x, largest y
    assert field.z[4, 0] == rows[3, 4]  # the south-east pixel
    centred = Heightfield.from_geotiff(path, centred=True)
    assert centred.bounds == ((-4.0, 4.0), (-4.5, 4.5))
    assert np.array_equal(centred.z, field.z)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"rotation_deg": 10.0}, "rotated or sheared"),
        ({"crs": "EPSG:4326"}, "geographic"),
        ({"crs": "EPSG:2263"}, "foot"),
        ({"nodata": -9999.0}, "no-data value"),
    ],
)
def test_from_geotiff_refuses_what_it_cannot_place(
    tmp_path: Path, options: dict[str, object], match: str
) -> None:
    rows = np.zeros((3, 3))
    if "nodata" in options:
        rows[1, 2] = -9999.0
    path = tmp_path / "bad.tif"
    _write_geotiff(path, rows, west=100.0, north=100.0, cell=(1.0, 1.0), **options)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match=match):
        Heightfield.from_geotiff(path)


def test_a_geotiff_like_array_runs_in_drop_test(tmp_path: Path) -> None:
    # a 2 m x 2 m DEM at 5 cm with 1 cm of gentle relief, in UTM metres, landed on centred
    xs = np.linspace(0.0, 2.0, 41)
    relief = 0.01 * np.sin(np.pi * xs)[None, :] * np.cos(np.pi * xs)[:, None]
    path = tmp_path / "site.tif"
    _write_geotiff(path, relief, west=430000.0, north=5200000.0, cell=(0.05, 0.05))
    field = Heightfield.from_geotiff(path, centred=True)
    assert field.x.size == 41 and field.x[1] - field.x[0] == pytest.approx(0.05)
    result = drop_test(None, field, vz=1.0, duration=0.3)
    assert result.metrics["touchdown_time_s"] is not None
    assert "terrain_sampling" not in result.trajectory.meta  # a heightfield needs no sampling


def test_from_geotiff_without_rasterio_says_what_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import builtins

    real_import = builtins.__import__

    def no_rasterio(name: str, *args: object, **kwargs: object) -> object:
        if name.startswith("rasterio"):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(builtins, "__import__", no_rasterio)
    with pytest.raises(ParameterError, match=r"uavland\[geo\]"):
        Heightfield.from_geotiff(tmp_path / "dem.tif")


# ---------------------------------------------------------------- generators


def test_stairs_have_the_stated_geometry() -> None:
    stairs = Heightfield.stairs(step_height_m=0.05, tread_depth_m=0.3, count=3)
    assert stairs == Heightfield.stairs(step_height_m=0.05, tread_depth_m=0.3, count=3)
    x = np.zeros(6)
    y = np.array([-0.15, 0.15, 0.45, 0.75, 1.5, -1.9])
    assert np.allclose(stairs.height(x, y), [0.0, 0.05, 0.10, 0.15, 0.15, 0.0], atol=EXACT_TOL)
    # a node on an edge is on the raised side; x does not matter
    assert float(stairs.height(0.7, 0.3)) == pytest.approx(0.10, abs=EXACT_TOL)
    # along +x, going down, starting at x = 0.5
    down = Heightfield.stairs(
        step_height_m=-0.02, tread_depth_m=0.2, count=2, direction_deg=0.0, first_edge_m=0.5
    )
    assert np.allclose(down.height(np.array([0.4, 0.6, 0.8, 1.5]), 0.3), [0.0, -0.02, -0.04, -0.04])


def test_boulders_are_seeded_and_shaped_as_stated() -> None:
    kwargs = {"count": 8, "radius_range_m": (0.1, 0.3), "height_range_m": (0.02, 0.05)}
    field = Heightfield.boulders(4, **kwargs)  # type: ignore[arg-type]
    assert field == Heightfield.boulders(4, **kwargs)  # type: ignore[arg-type]
    assert field != Heightfield.boulders(5, **kwargs)  # type: ignore[arg-type]
    layout = boulder_layout(4, **kwargs)  # type: ignore[arg-type]
    assert layout.shape == (8, 4) and not layout.flags.writeable
    assert np.all((layout[:, 2] >= 0.1) & (layout[:, 2] <= 0.3))
    assert np.all((layout[:, 3] >= 0.02) & (layout[:, 3] <= 0.05))
    assert np.all(np.abs(layout[:, :2]) <= 1.0)
    # every node: the highest half-ellipsoid over it
    gx, gy = np.meshgrid(field.x, field.y, indexing="ij")
    expected = np.zeros_like(gx)
    for bx, by, r, h in layout:
        d2 = (gx - bx) ** 2 + (gy - by) ** 2
        expected = np.maximum(expected, h * np.sqrt(np.clip(1.0 - d2 / r**2, 0.0, None)))
    assert np.allclose(field.z, expected, atol=EXACT_TOL, rtol=0.0)
    # one boulder: its height at its centre's nearest node, flat ground a radius away
    ((bx, by, r, h),) = boulder_layout(1, count=1)
    single = Heightfield.boulders(1, count=1)
    i, j = int(np.argmin(np.abs(single.x - bx))), int(np.argmin(np.abs(single.y - by)))
    d2 = (single.x[i] - bx) ** 2 + (single.y[j] - by) ** 2
    assert single.z[i, j] == pytest.approx(h * math.sqrt(1.0 - d2 / r**2), abs=EXACT_TOL)
    away = bx - math.copysign(r + 0.02, bx)  # towards the grid's centre, still on the grid
    assert float(single.height(away, by)) == 0.0
    assert np.array_equal(Heightfield.boulders(0, count=0).z, np.zeros_like(single.z))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"tread_depth_m": 0.0}, "tread_depth_m"),
        ({"count": 0}, "count"),
        ({"step_height_m": math.inf}, "step_height_m"),
        ({"resolution_m": -0.01}, "resolution_m"),
    ],
)
def test_stairs_refuse_bad_inputs(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        Heightfield.stairs(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("seed", "kwargs", "match"),
    [
        (-1, {}, "seed"),
        (0, {"count": -1}, "count"),
        (0, {"radius_range_m": (0.0, 0.1)}, "radius_range_m"),
        (0, {"radius_range_m": (0.2, 0.1)}, "radius_range_m"),
        (0, {"height_range_m": (-0.01, 0.1)}, "height_range_m"),
        (0, {"extent_m": -2.0}, "extent_m"),
    ],
)
def test_boulders_refuse_bad_inputs(seed: int, kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        Heightfield.boulders(seed, **kwargs)  # type: ignore[arg-type]
