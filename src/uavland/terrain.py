"""Terrain models: the ground under the landing gear as a height map z = h(x, y).

Every terrain is a height map over the world xy plane (z up, SI units). The contact model asks
it, for a batch of footpad positions, for the ground height, its gradient and the unit upward
normal. All methods are vectorised: ``x`` and ``y`` may be scalars or arrays of any two shapes
that broadcast together, and the results have the broadcast shape (a 0-d array for scalars),
with a trailing axis of length 2 for gradients and 3 for normals.

The terrains:

* :class:`Flat`: a horizontal plane.
* :class:`Step`: two horizontal treads separated by a straight edge (a step up or a drop).
* :class:`Slope`: an inclined plane.
* :class:`Compound`: the sum of other terrains, e.g. a step on a slope.
* :class:`Heightfield`: a bilinearly interpolated grid, read from a file (``.npz``, ``.csv``,
  a grey image, a GeoTIFF elevation model), built from an array, sampled from a function or
  any terrain, or generated (:meth:`~Heightfield.random`, :meth:`~Heightfield.stairs`,
  :meth:`~Heightfield.boulders`, each seeded or deterministic).

A terrain of the user's own is any :class:`Terrain` subclass. The compiled engine has exact
forms for the flat ground, the step, the slope, their sums and one heightfield; any other
terrain is sampled into a heightfield as :class:`TerrainSampling` says (1 cm over the
vehicle's footprint plus 1 m by default), and :func:`sample_terrain` reports the error of that
sampling (:class:`SamplingReport`, a :class:`TerrainSamplingWarning` above the tolerance).

:func:`parse_terrain` turns the command line's short strings (``"step:0.05"``) into terrains,
and each terrain's :attr:`Terrain.spec` gives the string back where one exists.

Inputs are not checked for NaN: a NaN coordinate gives a NaN height on the slope and the
heightfield and an arbitrary tread height on the flat ground and the step. The integrator's
divergence check is the place that catches non-finite states.
"""

from __future__ import annotations

import math
import numbers
import os
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavland.errors import ParameterError, TerrainError

__all__ = [
    "Compound",
    "Flat",
    "Heightfield",
    "SamplingReport",
    "Slope",
    "Step",
    "Terrain",
    "TerrainSampling",
    "TerrainSamplingWarning",
    "boulder_layout",
    "parse_terrain",
    "sample_terrain",
]

FloatArray = NDArray[np.float64]

#: Largest number of grid nodes along one axis that :meth:`Heightfield.random` will make.
MAX_RANDOM_NODES_PER_AXIS = 4001

#: The accepted forms of a terrain string, as listed in :func:`parse_terrain`'s errors.
TERRAIN_FORMS = (
    "flat, flat:H, step:H, step:H:EDGE, slope:DEG, compound:H:DEG, compound:H:DEG:EDGE, "
    "heightfield:PATH (H and EDGE in m, DEG in degrees, PATH a .npz or .csv file)"
)


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------


def _show(value: object) -> str:
    """Repr of a value for error messages (numpy scalars shown as plain numbers)."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return repr(float(value))
    return repr(value)


def _real(name: str, value: object, allowed: str = "any finite number") -> float:
    """Return ``value`` as a float, or raise TerrainError if it is not a finite real number."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TerrainError(name, f"must be a real number, got {value!r}; allowed: {allowed}")
    result = float(value)
    if not math.isfinite(result):
        raise TerrainError(name, f"must be finite, got {_show(value)}; allowed: {allowed}")
    return result


def _unit_xy(direction_deg: float) -> tuple[float, float]:
    """Unit vector of the xy plane at ``direction_deg`` from +x, exact at multiples of 90."""
    reduced = direction_deg % 360.0
    exact = {0.0: (1.0, 0.0), 90.0: (0.0, 1.0), 180.0: (-1.0, 0.0), 270.0: (0.0, -1.0)}
    if reduced in exact:
        return exact[reduced]
    angle = math.radians(reduced)
    return (math.cos(angle), math.sin(angle))


def _fmt(value: float) -> str:
    """Shortest text that reads back as ``value`` ("10" rather than "10.0", no "-0")."""
    text = repr(float(value) + 0.0)
    return text[:-2] if text.endswith(".0") else text


def _shape(x: ArrayLike, y: ArrayLike) -> tuple[int, ...]:
    return np.broadcast_shapes(np.shape(x), np.shape(y))


def _up(shape: tuple[int, ...]) -> FloatArray:
    """Array of +z unit normals of the given batch shape."""
    normals = np.zeros((*shape, 3))
    normals[..., 2] = 1.0
    return normals


def _normal_from_gradient(gradient: FloatArray) -> FloatArray:
    """Unit upward normals (-hx, -hy, 1) / norm from gradients of shape (..., 2)."""
    gx = gradient[..., 0]
    gy = gradient[..., 1]
    normals = np.empty((*gradient.shape[:-1], 3))
    inv_norm = 1.0 / np.sqrt(1.0 + gx * gx + gy * gy)
    normals[..., 0] = -gx * inv_norm
    normals[..., 1] = -gy * inv_norm
    normals[..., 2] = inv_norm
    return normals


def _leaves(terrain: Terrain) -> list[Terrain]:
    """The non-compound parts of a terrain, nested compounds flattened (the engine's order)."""
    if isinstance(terrain, Compound):
        return [leaf for part in terrain.terrains for leaf in _leaves(part)]
    return [terrain]


def _step_sphere_contact(
    h: FloatArray,
    s: FloatArray,
    step_height: float,
    ux: float,
    uy: float,
    z: ArrayLike,
    radius: ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """Spheres against a step solid (see :meth:`Step.sphere_contact`); the kernel's twin.

    Args:
        h: Tread height under each centre [m].
        s: Signed distance of each centre from the edge [m], positive on the side raised by
            ``step_height``.
        step_height: Height of the side s >= 0 above the other [m].
        ux: x of the unit vector towards the side s >= 0.
        uy: y of that vector.
        z: Centres' heights [m].
        radius: Radii [m].
    """
    h, s, z, r = np.broadcast_arrays(
        np.asarray(h, dtype=np.float64),
        np.asarray(s, dtype=np.float64),
        np.asarray(z, dtype=np.float64),
        np.asarray(radius, dtype=np.float64),
    )
    depth = np.asarray(r - (z - h) * 1.0)  # the tread: the height map's rule, n_z = 1
    normal = _up(depth.shape)
    # Per centre: the horizontal unit vector w towards the other tread and that tread's rise.
    towards = np.where(s >= 0.0, -1.0, 1.0)
    rise = np.where(s >= 0.0, -step_height, step_height)
    a = np.abs(s)
    dz = z - h
    above = dz - rise  # height above the other tread
    corner_d = np.hypot(a, above)
    corner = (rise > 0.0) & (above >= 0.0) & (corner_d < dz) & (corner_d > 0.0)
    riser_out = (rise > 0.0) & (above < 0.0) & (dz >= 0.0) & (a < dz)
    riser_in = (rise < 0.0) & (dz < 0.0) & (a < -dz)
    with np.errstate(invalid="ignore", divide="ignore"):
        cx = -towards * a / corner_d
        cz = above / corner_d
    depth = np.where(corner, r - corner_d, depth)
    depth = np.where(riser_out, r - a, depth)
    depth = np.where(riser_in, r + a, depth)
    horizontal = np.where(
        corner, cx, np.where(riser_out, -towards, np.where(riser_in, towards, 0.0))
    )
    vertical = np.where(corner, cz, np.where(riser_out | riser_in, 0.0, 1.0))
    normal[..., 0] = horizontal * ux
    normal[..., 1] = horizontal * uy
    normal[..., 2] = vertical
    return np.asarray(depth), normal


def _pair(name: str, value: object, *, positive: bool) -> tuple[float, float]:
    """A pair of finite numbers (one number for both when ``positive``), each > 0 if asked."""
    allowed = "a number > 0 or a pair of them [m]" if positive else "a pair of finite numbers"
    if positive and isinstance(value, numbers.Real) and not isinstance(value, bool):
        items: tuple[Any, ...] = (value, value)
    else:
        items = tuple(value) if isinstance(value, Iterable) else ()
        if len(items) != 2:
            raise TerrainError(name, f"must be {allowed}, got {value!r}")
    pair = (_real(name, items[0], allowed), _real(name, items[1], allowed))
    if positive and min(pair) <= 0.0:
        raise TerrainError(name, f"must be > 0 [m], got {value!r}")
    return pair


def _square_axis(extent_m: float, resolution_m: float) -> FloatArray:
    """The axis of a square grid [-extent_m / 2, extent_m / 2] of spacing near resolution_m.

    round(extent_m / resolution_m) + 1 nodes (the spacing is the nearest to ``resolution_m``
    that divides ``extent_m``), at most :data:`MAX_RANDOM_NODES_PER_AXIS`.
    """
    extent = _real("extent_m", extent_m, "> 0 [m]")
    if extent <= 0.0:
        raise TerrainError("extent_m", f"must be > 0 [m], got {_show(extent_m)}")
    resolution = _real("resolution_m", resolution_m, "0 < resolution_m <= extent_m [m]")
    if not 0.0 < resolution <= extent:
        raise TerrainError(
            "resolution_m",
            f"must satisfy 0 < resolution_m <= extent_m = {extent!r} [m], got {resolution_m!r}",
        )
    nodes = round(extent / resolution) + 1
    if nodes > MAX_RANDOM_NODES_PER_AXIS:
        raise TerrainError(
            "resolution_m",
            f"{resolution_m!r} m over {extent_m!r} m gives {nodes} nodes per axis; allowed: "
            f"at most {MAX_RANDOM_NODES_PER_AXIS} (resolution_m >= "
            f"{extent / (MAX_RANDOM_NODES_PER_AXIS - 1)!r} m)",
        )
    return np.linspace(-extent / 2.0, extent / 2.0, nodes)


#: Weights of R, G and B in a colour image's grey value (ITU-R 601-2 luma, as Pillow's "L").
LUMA_WEIGHTS = (0.299, 0.587, 0.114)


def _read_grey_image(p: Path) -> tuple[FloatArray, float]:
    """The grey values (rows, columns) of an image and the full scale of its format."""
    if not p.is_file():
        raise TerrainError("path", f"no such file: {str(p)!r}")
    try:
        from PIL import Image
    except ImportError:
        return _read_grey_imageio(p)
    try:
        with Image.open(p) as image:
            mode = image.mode
            if mode.startswith("I;16") or mode == "I":
                data = np.asarray(image, dtype=np.float64)
                full_scale = 65535.0
            elif mode == "F":
                data = np.asarray(image, dtype=np.float64)
                full_scale = 1.0
            else:
                data = np.asarray(image.convert("L"), dtype=np.float64)
                full_scale = 255.0
    except OSError as exc:  # Pillow's UnidentifiedImageError is an OSError
        raise TerrainError("path", f"cannot read {str(p)!r} as an image: {exc}") from exc
    return _check_grey(p, data, full_scale)


def _read_grey_imageio(p: Path) -> tuple[FloatArray, float]:
    try:
        import imageio.v3 as iio
    except ImportError as exc:
        raise ParameterError(
            "pillow",
            "is not installed (nor imageio); Heightfield.from_image needs one of them: pip "
            "install pillow",
        ) from exc
    try:
        raw = np.asarray(iio.imread(p))
    except Exception as exc:  # imageio raises plugin-specific errors for unreadable files
        raise TerrainError("path", f"cannot read {str(p)!r} as an image: {exc}") from exc
    if raw.dtype == np.uint16:
        full_scale = 65535.0
    elif np.issubdtype(raw.dtype, np.floating):
        full_scale = 1.0
    else:
        full_scale = 255.0
    data = raw.astype(np.float64)
    if data.ndim == 3:  # colour (and alpha, ignored): to grey
        data = data[..., :3] @ np.asarray(LUMA_WEIGHTS)
    return _check_grey(p, data, full_scale)


def _check_grey(p: Path, data: FloatArray, full_scale: float) -> tuple[FloatArray, float]:
    if data.ndim != 2:
        raise TerrainError("path", f"{str(p)!r} is not a 2-D image (shape {data.shape})")
    if not np.all(np.isfinite(data)) or data.min() < 0.0 or data.max() > full_scale:
        raise TerrainError(
            "path",
            f"{str(p)!r} holds values outside [0, {full_scale:g}], the full scale of its format",
        )
    return data, full_scale


def _strip_field(error: TerrainError) -> str:
    """The message of a TerrainError without its leading ``"field: "``."""
    text = str(error)
    prefix = f"{error.field}: "
    return text[len(prefix) :] if text.startswith(prefix) else text


# --------------------------------------------------------------------------------------------
# The base class
# --------------------------------------------------------------------------------------------


class Terrain(ABC):
    """Abstract height map z = h(x, y) of the ground, in the world frame (z up) [m].

    Subclasses implement :meth:`height`, :meth:`gradient` and :meth:`describe`; the base class
    derives :meth:`normal` and :meth:`height_and_normal` from them. A subclass of the user's
    runs in every simulation: the compiled kernel samples it into a :class:`Heightfield`
    (see :class:`TerrainSampling`). All methods accept scalars
    or arrays of any two broadcastable shapes and always return numpy arrays (0-d for scalar
    input), newly allocated, that the caller may modify.
    """

    __slots__ = ()

    @abstractmethod
    def height(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Ground height under the points (x, y).

        Args:
            x: World x coordinates [m].
            y: World y coordinates [m], broadcastable with ``x``.

        Returns:
            The height h(x, y) [m], of the broadcast shape of ``x`` and ``y``.
        """

    @abstractmethod
    def gradient(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Slope of the height map under the points (x, y).

        Args:
            x: World x coordinates [m].
            y: World y coordinates [m], broadcastable with ``x``.

        Returns:
            Array of shape (..., 2) holding (dh/dx, dh/dy) [m/m].
        """

    def normal(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Unit outward (upward) normal of the ground under the points (x, y).

        The normal is (-dh/dx, -dh/dy, 1) divided by its norm, so its z component is always
        positive.

        Args:
            x: World x coordinates [m].
            y: World y coordinates [m], broadcastable with ``x``.

        Returns:
            Array of shape (..., 3) of unit vectors.
        """
        return _normal_from_gradient(self.gradient(x, y))

    def height_and_normal(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Height and unit normal together (what the contact model needs each step).

        Args:
            x: World x coordinates [m].
            y: World y coordinates [m], broadcastable with ``x``.

        Returns:
            ``(height, normal)``: the height [m] of the broadcast shape and the unit normals
            of shape (..., 3), as :meth:`height` and :meth:`normal` return them.
        """
        return self.height(x, y), self.normal(x, y)

    def sphere_contact(
        self, x: ArrayLike, y: ArrayLike, z: ArrayLike, radius: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Penetration depth and contact normal of spheres (footpads) against the ground.

        The engine's contact geometry, one source for every caller. On a height map the
        sphere of centre (x, y, z) meets the tangent plane of the ground under its centre:
        depth = radius - (z - h) n_z with the unit normal n there. A :class:`Step` (alone or
        summed with flat parts) is a solid instead: its riser and edge are contact surfaces
        too (see :meth:`Step.sphere_contact`).

        Args:
            x: Centres' world x [m].
            y: Centres' world y [m].
            z: Centres' world z [m] (all four arguments broadcast together).
            radius: Spheres' radii [m].

        Returns:
            ``(depth, normal)``: the depth [m] (positive inside the ground, negative a
            clearance) and the unit outward normals, shape (..., 3).
        """
        h, n = self.height_and_normal(x, y)
        depth = (
            np.asarray(radius, dtype=np.float64)
            - (np.asarray(z, dtype=np.float64) - h) * (n[..., 2])
        )
        return np.asarray(depth), n

    @abstractmethod
    def describe(self) -> str:
        """Return a short human-readable description, with units."""

    @property
    def spec(self) -> str | None:
        """The :func:`parse_terrain` string that rebuilds this terrain, or None if none does."""
        return None

    def _constant_gradient(self) -> tuple[float, float] | None:
        """The gradient (dh/dx, dh/dy) if it is the same everywhere, else None.

        A hook that lets :class:`Compound` precompute the normal of a sum of planes and steps.
        """
        return None


# --------------------------------------------------------------------------------------------
# Analytic terrains
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True, slots=True)
class Flat(Terrain):
    """Horizontal ground at a constant height.

    The normal is +z everywhere.

    Attributes:
        base_height: Height of the ground [m].
    """

    base_height: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "base_height", _real("base_height", self.base_height))

    def height(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Ground height under the points (x, y): ``base_height`` everywhere [m]."""
        return np.full(_shape(x, y), self.base_height)

    def gradient(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Gradient under the points (x, y): zero everywhere, shape (..., 2) [m/m]."""
        return np.zeros((*_shape(x, y), 2))

    def normal(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Unit normal under the points (x, y): +z everywhere, shape (..., 3)."""
        return _up(_shape(x, y))

    def height_and_normal(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Height [m] and unit normal (+z) under the points (x, y)."""
        shape = _shape(x, y)
        return np.full(shape, self.base_height), _up(shape)

    def describe(self) -> str:
        """Return a short description, e.g. ``"flat ground at z = 0 m"``."""
        return f"flat ground at z = {_fmt(self.base_height)} m"

    @property
    def spec(self) -> str:
        """``"flat"``, or ``"flat:H"`` when the ground is not at z = 0."""
        return "flat" if self.base_height == 0.0 else f"flat:{_fmt(self.base_height)}"

    def _constant_gradient(self) -> tuple[float, float]:
        return (0.0, 0.0)


@dataclass(frozen=True, kw_only=True, slots=True)
class Step(Terrain):
    """Two horizontal treads separated by a straight edge: a step up, or a drop.

    With u = (cos direction_deg, sin direction_deg) the unit vector of the xy plane pointing to
    the raised side and s = (x, y) . u - edge the signed distance from the edge, the ground is
    ``base_height`` where s < 0 and ``base_height + step_height`` where s >= 0.

    Edge rule:

    * on the edge itself (s == 0) the height is the raised side's, ``base_height +
      step_height`` (also when ``step_height`` is negative, then the "raised" side is the low
      one);
    * the gradient is zero everywhere and the normal is +z on both treads and on the edge: as a
      height map the riser is a discontinuity. For the contacts the step is a solid whose riser
      and edge are surfaces (:meth:`sphere_contact`).

    For the multiples of 90 degrees u is exact (no cos(90 deg) = 6e-17 residue), so the default
    edge is exactly the line y = edge.

    Attributes:
        step_height: Height of the side s >= 0 above the side s < 0 [m]; negative for a drop.
        edge: Offset of the edge line from the origin along u [m].
        direction_deg: Direction of u, the horizontal direction pointing to the side s >= 0,
            counter-clockwise from +x [deg]; the default 90 puts that side towards +y.
        base_height: Height of the tread s < 0 [m].
    """

    step_height: float = 0.05
    edge: float = 0.0
    direction_deg: float = 90.0
    base_height: float = 0.0
    _ux: float = field(init=False, repr=False, compare=False)
    _uy: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("step_height", "edge", "direction_deg", "base_height"):
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        ux, uy = _unit_xy(self.direction_deg)
        object.__setattr__(self, "_ux", ux)
        object.__setattr__(self, "_uy", uy)

    @property
    def direction(self) -> tuple[float, float]:
        """Unit vector u of the xy plane pointing to the side s >= 0."""
        return (self._ux, self._uy)

    def signed_distance(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Signed horizontal distance s = (x, y) . u - edge from the edge line.

        Args:
            x: World x coordinates [m].
            y: World y coordinates [m], broadcastable with ``x``.

        Returns:
            s [m], positive on the side of ``base_height + step_height``.
        """
        xa = np.asarray(x, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        return np.asarray(xa * self._ux + ya * self._uy - self.edge)

    def height(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Ground height under the points (x, y) [m]; the raised side's on the edge."""
        xa = np.asarray(x, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        # (x, y) . u >= edge is the same test as s >= 0, without the subtraction.
        return np.where(
            xa * self._ux + ya * self._uy >= self.edge,
            self.base_height + self.step_height,
            self.base_height,
        )

    def gradient(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Gradient under the points (x, y): zero everywhere, edge included [m/m]."""
        return np.zeros((*_shape(x, y), 2))

    def normal(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Unit normal under the points (x, y): +z everywhere, edge included."""
        return _up(_shape(x, y))

    def height_and_normal(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Height [m] and unit normal (+z) under the points (x, y)."""
        heights = self.height(x, y)
        return heights, _up(heights.shape)

    def sphere_contact(
        self, x: ArrayLike, y: ArrayLike, z: ArrayLike, radius: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Depth [m] and unit normal of spheres against the step as a solid.

        The treads, the riser and the edge line are all surfaces, so a footpad that slides or
        swings into the riser is pushed back by it instead of finding the ground 0.05 m higher
        from one step to the next. The sphere meets the feature of the solid nearest to its
        centre (one contact per sphere):

        * on the tread side of a raised neighbour (a rise R > 0 ahead at the horizontal distance
          a from the centre, dz = z - h above this tread): the edge line if the centre is above
          the neighbour's tread and hypot(a, dz - R) < dz (normal from the edge to the centre);
          the riser if the centre is below that tread and a < dz (horizontal normal, away from
          the riser); the tread otherwise;
        * on a tread whose neighbour is lower, a centre below the tread (dz < 0, inside the
          solid) leaves through the riser if a < -dz (horizontal normal towards the lower side),
          through the tread otherwise.

        Wherever the tread is the nearest feature the result is the height map's
        (:meth:`Terrain.sphere_contact`), bit for bit. One contact per sphere: in the concave
        corner at the foot of the riser the nearer of the two faces carries the contact.
        """
        return _step_sphere_contact(
            self.height(x, y),
            self.signed_distance(x, y),
            self.step_height,
            self._ux,
            self._uy,
            z,
            radius,
        )

    def describe(self) -> str:
        """Return a short description of the step, its edge and its direction."""
        return (
            f"step of {'+' if self.step_height >= 0.0 else ''}{_fmt(self.step_height)} m, edge "
            f"at {_fmt(self.edge)} m along {_fmt(self.direction_deg)} deg (treads at z = "
            f"{_fmt(self.base_height)} m and {_fmt(self.base_height + self.step_height)} m)"
        )

    @property
    def spec(self) -> str | None:
        """``"step:H"`` or ``"step:H:EDGE"``; None unless direction 90 deg and base 0."""
        if self.direction_deg != 90.0 or self.base_height != 0.0:
            return None
        if self.edge == 0.0:
            return f"step:{_fmt(self.step_height)}"
        return f"step:{_fmt(self.step_height)}:{_fmt(self.edge)}"

    def _constant_gradient(self) -> tuple[float, float]:
        return (0.0, 0.0)


@dataclass(frozen=True, kw_only=True, slots=True)
class Slope(Terrain):
    """An inclined plane rising at ``angle_deg`` towards the horizontal direction u.

    With u = (cos direction_deg, sin direction_deg) the height is
    h = base_height + tan(angle_deg) * ((x, y) - origin) . u, so the height at ``origin`` is
    ``base_height`` and the ground rises by tan(angle_deg) over each metre along u. The normal
    is exact: (-sin(angle) u_x, -sin(angle) u_y, cos(angle)).

    Attributes:
        angle_deg: Inclination of the plane [deg], -90 < angle_deg < 90; negative descends
            towards u.
        direction_deg: Direction of u, the direction of steepest ascent for a positive angle,
            counter-clockwise from +x [deg]; the default 90 rises towards +y.
        origin: Point (x, y) of the xy plane where the height is ``base_height`` [m].
        base_height: Height of the plane at ``origin`` [m].
    """

    angle_deg: float = 10.0
    direction_deg: float = 90.0
    origin: tuple[float, float] = (0.0, 0.0)
    base_height: float = 0.0
    _gx: float = field(init=False, repr=False, compare=False)
    _gy: float = field(init=False, repr=False, compare=False)
    _normal: tuple[float, float, float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        angle = _real("angle_deg", self.angle_deg, "-90 < angle_deg < 90 [deg]")
        if not -90.0 < angle < 90.0:
            raise TerrainError(
                "angle_deg", f"must satisfy -90 < angle_deg < 90 [deg], got {_show(self.angle_deg)}"
            )
        object.__setattr__(self, "angle_deg", angle)
        for name in ("direction_deg", "base_height"):
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        try:
            origin = tuple(self.origin)
        except TypeError:
            origin = ()
        if len(origin) != 2:
            raise TerrainError(
                "origin", f"must be a pair (x, y) of finite numbers [m], got {self.origin!r}"
            )
        object.__setattr__(
            self,
            "origin",
            tuple(_real("origin", v, "a pair of finite numbers [m]") for v in origin),
        )
        ux, uy = _unit_xy(self.direction_deg)
        rad = math.radians(angle)
        tan = math.tan(rad)
        object.__setattr__(self, "_gx", tan * ux)
        object.__setattr__(self, "_gy", tan * uy)
        sin, cos = math.sin(rad), math.cos(rad)
        object.__setattr__(self, "_normal", (-sin * ux, -sin * uy, cos))

    @property
    def direction(self) -> tuple[float, float]:
        """Unit vector u of the xy plane along which the plane rises (for angle_deg > 0)."""
        return _unit_xy(self.direction_deg)

    def height(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Ground height under the points (x, y) [m]."""
        ox, oy = self.origin
        xa = np.asarray(x, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        return np.asarray(self.base_height + (self._gx * (xa - ox) + self._gy * (ya - oy)))

    def gradient(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Gradient under the points (x, y): tan(angle) u everywhere, shape (..., 2) [m/m]."""
        gradients = np.empty((*_shape(x, y), 2))
        gradients[..., 0] = self._gx
        gradients[..., 1] = self._gy
        return gradients

    def normal(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Exact unit normal under the points (x, y), the same everywhere, shape (..., 3)."""
        normals = np.empty((*_shape(x, y), 3))
        normals[...] = self._normal
        return normals

    def height_and_normal(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Height [m] and exact unit normal under the points (x, y)."""
        heights = self.height(x, y)
        normals = np.empty((*heights.shape, 3))
        normals[...] = self._normal
        return heights, normals

    def describe(self) -> str:
        """Return a short description of the plane."""
        ox, oy = self.origin
        return (
            f"slope of {_fmt(self.angle_deg)} deg rising towards {_fmt(self.direction_deg)} deg, "
            f"z = {_fmt(self.base_height)} m at ({_fmt(ox)}, {_fmt(oy)}) m"
        )

    @property
    def spec(self) -> str | None:
        """``"slope:DEG"``; None unless direction 90 deg, origin (0, 0) and base 0."""
        if self.direction_deg != 90.0 or self.origin != (0.0, 0.0) or self.base_height != 0.0:
            return None
        return f"slope:{_fmt(self.angle_deg)}"

    def _constant_gradient(self) -> tuple[float, float]:
        return (self._gx, self._gy)


@dataclass(frozen=True, kw_only=True, slots=True)
class Compound(Terrain):
    """The sum of several terrains: heights add, and so do gradients.

    Real terrain is rarely a single feature; a step on a slope, for instance, is
    ``Compound(Slope(angle_deg=10.0), Step(step_height=0.05))`` (or
    :meth:`Compound.step_on_slope`). The normal follows from the summed gradient, so on a step
    on a slope it is the slope's normal on both treads.

    The parts may be given positionally, ``Compound(a, b)``, or as ``Compound(terrains=(a,
    b))``, not both.

    Attributes:
        terrains: The parts, at least one.
    """

    terrains: tuple[Terrain, ...]
    _gradient: tuple[float, float] | None = field(init=False, repr=False, compare=False)
    _normal: tuple[float, float, float] | None = field(init=False, repr=False, compare=False)

    def __init__(self, *parts: Terrain, terrains: Iterable[Terrain] | None = None) -> None:
        if parts and terrains is not None:
            raise TerrainError(
                "terrains", "give the parts either positionally or as terrains=..., not both"
            )
        if terrains is None:
            chosen: tuple[Any, ...] = parts
        else:
            try:
                chosen = tuple(terrains)
            except TypeError:
                raise TerrainError(
                    "terrains", f"must be a sequence of Terrain objects, got {terrains!r}"
                ) from None
        object.__setattr__(self, "terrains", chosen)
        self.__post_init__()

    def __post_init__(self) -> None:
        if len(self.terrains) == 0:
            raise TerrainError("terrains", "needs at least one part, got none")
        for index, part in enumerate(self.terrains):
            if not isinstance(part, Terrain):
                raise TerrainError(
                    "terrains", f"part {index} must be a Terrain, got {type(part).__name__}"
                )
        # A sum of planes and steps has a constant gradient: precompute its normal.
        gradient: tuple[float, float] | None = (0.0, 0.0)
        normal: tuple[float, float, float] | None = None
        for part in self.terrains:
            part_gradient = part._constant_gradient()
            if gradient is None or part_gradient is None:
                gradient = None
                break
            gradient = (gradient[0] + part_gradient[0], gradient[1] + part_gradient[1])
        if gradient is not None:
            gx, gy = gradient
            inv_norm = 1.0 / math.sqrt(1.0 + gx * gx + gy * gy)
            normal = (-gx * inv_norm, -gy * inv_norm, inv_norm)
        object.__setattr__(self, "_gradient", gradient)
        object.__setattr__(self, "_normal", normal)

    @classmethod
    def step_on_slope(
        cls,
        step_height: float,
        slope_deg: float,
        *,
        edge: float = 0.0,
        direction_deg: float = 90.0,
        slope_direction_deg: float | None = None,
        origin: tuple[float, float] = (0.0, 0.0),
        base_height: float = 0.0,
    ) -> Compound:
        """A step superimposed on a slope: ``Compound(Slope(...), Step(...))``.

        Args:
            step_height: Height of the step's raised side above its other side [m].
            slope_deg: Inclination of the slope [deg], -90 < slope_deg < 90.
            edge: Offset of the step's edge from the origin along the step's direction [m].
            direction_deg: Direction pointing to the step's raised side [deg].
            slope_direction_deg: Direction in which the slope rises [deg]; defaults to
                ``direction_deg`` (the step and the slope rise the same way).
            origin: Point (x, y) where the slope is at ``base_height`` [m].
            base_height: Height of the slope at ``origin`` on the step's low side [m].

        Returns:
            The compound terrain, the slope first.
        """
        slope = Slope(
            angle_deg=slope_deg,
            direction_deg=direction_deg if slope_direction_deg is None else slope_direction_deg,
            origin=origin,
            base_height=base_height,
        )
        step = Step(step_height=step_height, edge=edge, direction_deg=direction_deg)
        return cls(slope, step)

    def height(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Sum of the parts' heights under the points (x, y) [m]."""
        first, *rest = self.terrains
        heights = first.height(x, y)
        for part in rest:
            heights = heights + part.height(x, y)
        return np.asarray(heights)

    def gradient(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Sum of the parts' gradients under the points (x, y), shape (..., 2) [m/m]."""
        if self._gradient is not None:
            gradients = np.empty((*_shape(x, y), 2))
            gradients[...] = self._gradient
            return gradients
        first, *rest = self.terrains
        gradients = first.gradient(x, y)
        for part in rest:
            gradients = gradients + part.gradient(x, y)
        return gradients

    def normal(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Unit normal under the points (x, y), from the summed gradient, shape (..., 3)."""
        if self._normal is None:
            return _normal_from_gradient(self.gradient(x, y))
        normals = np.empty((*_shape(x, y), 3))
        normals[...] = self._normal
        return normals

    def height_and_normal(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Height [m] and unit normal under the points (x, y)."""
        heights = self.height(x, y)
        if self._normal is None:
            return heights, _normal_from_gradient(self.gradient(x, y))
        normals = np.empty((*heights.shape, 3))
        normals[...] = self._normal
        return heights, normals

    def sphere_contact(
        self, x: ArrayLike, y: ArrayLike, z: ArrayLike, radius: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Depth [m] and unit normal of spheres against the sum.

        A step's solid if the parts are one :class:`Step` and flat parts
        (:meth:`Step.sphere_contact`), else the height map's.
        """
        parts = _leaves(self)
        steps = [p for p in parts if isinstance(p, Step)]
        if len(steps) == 1 and all(isinstance(p, (Step, Flat)) for p in parts):
            step = steps[0]
            return _step_sphere_contact(
                self.height(x, y),
                step.signed_distance(x, y),
                step.step_height,
                step.direction[0],
                step.direction[1],
                z,
                radius,
            )
        return Terrain.sphere_contact(self, x, y, z, radius)

    def _constant_gradient(self) -> tuple[float, float] | None:
        return self._gradient

    def describe(self) -> str:
        """Return a short description listing the parts."""
        return "sum of: " + "; ".join(part.describe() for part in self.terrains)

    @property
    def spec(self) -> str | None:
        """``"compound:H:DEG"`` (or ``":EDGE"`` appended) for a step on a slope, else None."""
        if len(self.terrains) != 2:
            return None
        steps = [p for p in self.terrains if isinstance(p, Step)]
        slopes = [p for p in self.terrains if isinstance(p, Slope)]
        if len(steps) != 1 or len(slopes) != 1:
            return None
        step_spec, slope_spec = steps[0].spec, slopes[0].spec
        if step_spec is None or slope_spec is None:
            return None
        step = steps[0]
        text = f"compound:{_fmt(step.step_height)}:{_fmt(slopes[0].angle_deg)}"
        return text if step.edge == 0.0 else f"{text}:{_fmt(step.edge)}"


# --------------------------------------------------------------------------------------------
# Heightfield
# --------------------------------------------------------------------------------------------


def _axis(name: str, values: object) -> FloatArray:
    """Validated read-only float copy of a grid axis."""
    try:
        axis = np.array(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TerrainError(
            name, f"must be a 1-D array of numbers, got {type(values).__name__}: {exc}"
        ) from exc
    if axis.ndim != 1:
        raise TerrainError(name, f"must be 1-D, got an array of shape {axis.shape}")
    if axis.size < 2:
        raise TerrainError(name, f"needs at least 2 grid points, got {axis.size}")
    bad = np.flatnonzero(~np.isfinite(axis))
    if bad.size:
        k = int(bad[0])
        raise TerrainError(name, f"must be finite, got {_show(axis[k])} at index {k}")
    steps = np.diff(axis)
    repeated = np.flatnonzero(steps == 0.0)
    if repeated.size:
        k = int(repeated[0])
        raise TerrainError(
            name,
            f"must be strictly increasing, got the repeated value {_show(axis[k])} at indices "
            f"{k} and {k + 1}",
        )
    decreasing = np.flatnonzero(steps < 0.0)
    if decreasing.size:
        k = int(decreasing[0])
        raise TerrainError(
            name,
            f"must be strictly increasing, got {_show(axis[k])} at index {k} followed by "
            f"{_show(axis[k + 1])}",
        )
    axis.setflags(write=False)
    return axis


def _heightfield_from_state(
    x: FloatArray, y: FloatArray, z: FloatArray, source: str | None
) -> Heightfield:
    """Rebuild a pickled Heightfield (through validation, so its arrays are read-only)."""
    return Heightfield(x, y, z, source=source)


@dataclass(frozen=True, kw_only=True, slots=True)
class Heightfield(Terrain):
    """A height map sampled on a rectilinear grid and interpolated bilinearly.

    ``z[i, j]`` is the height at ``(x[i], y[j])``. Inside a cell [x[i], x[i+1]] x [y[j],
    y[j+1]] the height is the bilinear interpolant of the four corner heights; it passes
    exactly through every node, and reproduces an affine height map a + b x + c y exactly.

    Gradient: the exact gradient of the bilinear interpolant of the cell containing the point.
    It is discontinuous across cell edges; on a shared cell edge (or node) the cell on the +
    side (the larger index) is used, consistently, and on the grid's last line the last cell.

    Outside the grid the height is clamped: a point is moved to the nearest point of the grid's
    rectangle before interpolating, so the border values extend horizontally to infinity. The
    gradient component along a clamped direction is zero (the other one is the border's), e.g.
    beyond x[-1] the gradient is (0, dh/dy at x[-1]).

    The arrays are copied and made read-only on construction.

    File formats (:meth:`from_file`, :meth:`save`):

    * ``.npz``: a numpy archive with arrays ``x`` (nx,), ``y`` (ny,) and ``z`` (nx, ny).
    * ``.csv``: a header line ``x,y,z`` then one row ``x,y,z`` per grid node, in any order,
      every node exactly once (nx * ny rows); blank lines and lines starting with ``#`` are
      ignored.

    Attributes:
        x: Grid x coordinates (nx,), strictly increasing, nx >= 2 [m].
        y: Grid y coordinates (ny,), strictly increasing, ny >= 2 [m].
        z: Heights (nx, ny), finite [m].
        source: The file the grid was read from, if any; used only by :attr:`spec` and
            :meth:`describe` (ignored by ``==``).
    """

    x: FloatArray = field(kw_only=False)
    y: FloatArray = field(kw_only=False)
    z: FloatArray = field(kw_only=False)
    source: str | None = None
    _dx: FloatArray = field(init=False, repr=False, compare=False)
    _dy: FloatArray = field(init=False, repr=False, compare=False)
    _x_inner: FloatArray = field(init=False, repr=False, compare=False)
    _y_inner: FloatArray = field(init=False, repr=False, compare=False)
    _corners: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        x = _axis("x", self.x)
        y = _axis("y", self.y)
        try:
            z = np.array(self.z, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise TerrainError(
                "z", f"must be a 2-D array of numbers, got {type(self.z).__name__}: {exc}"
            ) from exc
        if z.shape != (x.size, y.size):
            raise TerrainError(
                "z",
                f"must have shape (len(x), len(y)) = ({x.size}, {y.size}) with z[i, j] the "
                f"height at (x[i], y[j]), got shape {z.shape}",
            )
        bad = np.argwhere(~np.isfinite(z))
        if bad.size:
            i, j = (int(k) for k in bad[0])
            raise TerrainError("z", f"must be finite, got {_show(z[i, j])} at index ({i}, {j})")
        z.setflags(write=False)
        if self.source is not None and not isinstance(self.source, str):
            raise TerrainError("source", f"must be a str or None, got {self.source!r}")
        dx = np.diff(x)
        dy = np.diff(y)
        dx.setflags(write=False)
        dy.setflags(write=False)
        for name, value in (("x", x), ("y", y), ("z", z), ("_dx", dx), ("_dy", dy)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_x_inner", x[1:-1])
        object.__setattr__(self, "_y_inner", y[1:-1])
        # The four corner heights (z00, z10, z01, z11) of each cell, gathered in one look-up.
        corners = np.stack((z[:-1, :-1], z[1:, :-1], z[:-1, 1:], z[1:, 1:]), axis=-1)
        corners.setflags(write=False)
        object.__setattr__(self, "_corners", corners)

    # Arrays make the generated __eq__ and __hash__ unusable; compare the grids' contents.
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Heightfield) or type(other) is not type(self):
            return NotImplemented
        return (
            np.array_equal(self.x, other.x)
            and np.array_equal(self.y, other.y)
            and np.array_equal(self.z, other.z)
        )

    def __hash__(self) -> int:
        return hash((self.x.tobytes(), self.y.tobytes(), self.z.tobytes()))

    def __repr__(self) -> str:
        source = "" if self.source is None else f", source={self.source!r}"
        return (
            f"Heightfield(<{self.x.size} x {self.y.size} nodes, x {_fmt(self.x[0])}..."
            f"{_fmt(self.x[-1])} m, y {_fmt(self.y[0])}...{_fmt(self.y[-1])} m, z "
            f"{_fmt(self.z.min())}...{_fmt(self.z.max())} m>{source})"
        )

    def __reduce__(self) -> tuple[Any, ...]:
        return (_heightfield_from_state, (self.x, self.y, self.z, self.source))

    # ---------------------------------------------------------------- constructors

    @classmethod
    def from_function(
        cls,
        f: Callable[[FloatArray, FloatArray], ArrayLike],
        x: ArrayLike,
        y: ArrayLike,
    ) -> Heightfield:
        """Sample a height function on a grid.

        Args:
            f: Vectorised height function f(X, Y) [m], called once with the (nx, ny) arrays of
                ``np.meshgrid(x, y, indexing="ij")``; its result must broadcast to (nx, ny).
            x: Grid x coordinates, strictly increasing, at least 2 [m].
            y: Grid y coordinates, strictly increasing, at least 2 [m].

        Returns:
            The heightfield with ``z[i, j] = f(x[i], y[j])``.
        """
        ax = _axis("x", x)
        ay = _axis("y", y)
        gx, gy = np.meshgrid(ax, ay, indexing="ij")
        try:
            z = np.broadcast_to(np.asarray(f(gx, gy), dtype=np.float64), gx.shape)
        except (TypeError, ValueError) as exc:
            raise TerrainError(
                "f", f"must return heights broadcastable to shape {gx.shape}: {exc}"
            ) from exc
        return cls(ax, ay, z)

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> Heightfield:
        """Read a heightfield from a ``.npz`` or ``.csv`` file (formats in the class doc).

        Args:
            path: The file; its extension (case-insensitive) selects the format.

        Returns:
            The heightfield, with ``source`` set to ``str(path)``.

        Raises:
            TerrainError: ``path`` for an unsupported extension, a missing or unreadable file,
                missing arrays or a malformed CSV; ``x``, ``y`` or ``z`` for invalid grid data.
        """
        p = Path(path)
        suffix = p.suffix.lower()
        if suffix not in (".npz", ".csv"):
            raise TerrainError(
                "path",
                f"unsupported file extension {p.suffix!r} of {str(p)!r}; allowed: .npz (arrays "
                "x, y, z) or .csv (header x,y,z and one row per grid node)",
            )
        if not p.is_file():
            raise TerrainError("path", f"no such file: {str(p)!r}")
        if suffix == ".npz":
            x, y, z = cls._read_npz(p)
        else:
            x, y, z = cls._read_csv(p)
        try:
            return cls(x, y, z, source=str(path))
        except TerrainError as exc:
            raise TerrainError(exc.field, f"{_strip_field(exc)} (read from {str(p)!r})") from exc

    @staticmethod
    def _read_npz(p: Path) -> tuple[FloatArray, FloatArray, FloatArray]:
        try:
            with np.load(p, allow_pickle=False) as data:
                missing = [name for name in ("x", "y", "z") if name not in data.files]
                if missing:
                    raise TerrainError(
                        "path",
                        f"{str(p)!r} lacks the array(s) {', '.join(missing)}; a heightfield "
                        f".npz holds x (nx,), y (ny,) and z (nx, ny), got {sorted(data.files)}",
                    )
                return data["x"], data["y"], data["z"]
        except TerrainError:
            raise
        except Exception as exc:  # zipfile, pickle and OS errors all mean "unreadable"
            raise TerrainError("path", f"cannot read {str(p)!r} as a .npz archive: {exc}") from exc

    @staticmethod
    def _read_csv(p: Path) -> tuple[FloatArray, FloatArray, FloatArray]:
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise TerrainError("path", f"cannot read {str(p)!r}: {exc}") from exc
        lines = [line.strip() for line in text.splitlines()]
        lines = [line for line in lines if line and not line.startswith("#")]
        if not lines or [c.strip().lower() for c in lines[0].split(",")] != ["x", "y", "z"]:
            first = lines[0] if lines else ""
            raise TerrainError(
                "path", f"{str(p)!r} must start with the header line 'x,y,z', got {first!r}"
            )
        if len(lines) < 2:
            raise TerrainError("path", f"{str(p)!r} has a header but no data rows")
        try:
            data = np.loadtxt(lines[1:], delimiter=",", ndmin=2, dtype=np.float64)
        except ValueError as exc:
            raise TerrainError(
                "path", f"{str(p)!r} must hold rows of three numbers x,y,z: {exc}"
            ) from exc
        if data.shape[1] != 3:
            raise TerrainError("path", f"{str(p)!r} must hold 3 columns x,y,z, got {data.shape[1]}")
        for column, name in enumerate(("x", "y", "z")):
            bad = np.flatnonzero(~np.isfinite(data[:, column]))
            if bad.size:
                row = int(bad[0])
                raise TerrainError(
                    name,
                    f"must be finite, got {_show(data[row, column])} in data row {row + 1} of "
                    f"{str(p)!r}",
                )
        xs, ys, zs = data[:, 0], data[:, 1], data[:, 2]
        x = np.unique(xs)
        y = np.unique(ys)
        rows = data.shape[0]
        if x.size * y.size != rows:
            raise TerrainError(
                "path",
                f"the {rows} rows of {str(p)!r} do not form a full grid: {x.size} distinct x "
                f"and {y.size} distinct y values need {x.size * y.size} rows, one per node",
            )
        i = np.searchsorted(x, xs)
        j = np.searchsorted(y, ys)
        if np.unique(i * y.size + j).size != rows:
            raise TerrainError("path", f"{str(p)!r} lists some grid node more than once")
        z = np.empty((x.size, y.size))
        z[i, j] = zs
        return x, y, z

    @classmethod
    def random(
        cls,
        seed: int,
        *,
        extent_m: float = 2.0,
        resolution_m: float = 0.02,
        amplitude_m: float = 0.02,
        n_modes: int = 6,
    ) -> Heightfield:
        """A smooth random terrain: a seeded sum of sinusoidal ridges on a square grid.

        The grid is the square [-extent_m / 2, extent_m / 2]^2 centred on the origin, with
        round(extent_m / resolution_m) + 1 nodes per axis (the spacing is the nearest to
        ``resolution_m`` that divides ``extent_m``). The heights are a sum of ``n_modes`` plane
        waves of random direction, phase, weight and wavelength (log-uniform between
        max(extent_m / 8, 8 spacings) and extent_m, so every wave is well resolved), scaled so
        that the largest abs(z) on the grid is exactly ``amplitude_m``. The same arguments always
        give the same terrain.

        Args:
            seed: Seed of ``numpy.random.default_rng``, an int >= 0.
            extent_m: Side of the square grid [m], > 0.
            resolution_m: Wanted node spacing [m], 0 < resolution_m <= extent_m.
            amplitude_m: Largest absolute height on the grid [m], >= 0 (0 gives flat ground at
                z = 0).
            n_modes: Number of superimposed waves, >= 1.

        Returns:
            The heightfield.
        """
        if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
            raise TerrainError("seed", f"must be an int >= 0, got {seed!r}")
        if isinstance(n_modes, bool) or not isinstance(n_modes, numbers.Integral) or n_modes < 1:
            raise TerrainError("n_modes", f"must be an int >= 1, got {n_modes!r}")
        axis = _square_axis(extent_m, resolution_m)
        extent = float(axis[-1] - axis[0])
        amplitude = _real("amplitude_m", amplitude_m, ">= 0 [m]")
        if amplitude < 0.0:
            raise TerrainError("amplitude_m", f"must be >= 0 [m], got {_show(amplitude_m)}")
        nodes = axis.size
        spacing = extent / (nodes - 1)
        rng = np.random.default_rng(int(seed))
        longest = extent
        shortest = min(max(extent / 8.0, 8.0 * spacing), longest)
        gx, gy = np.meshgrid(axis, axis, indexing="ij")
        z = np.zeros_like(gx)
        for _ in range(int(n_modes)):
            theta = rng.uniform(0.0, 2.0 * math.pi)
            wavelength = math.exp(rng.uniform(math.log(shortest), math.log(longest)))
            phase = rng.uniform(0.0, 2.0 * math.pi)
            weight = rng.uniform(0.5, 1.0)
            k = 2.0 * math.pi / wavelength
            z += weight * np.sin(k * (math.cos(theta) * gx + math.sin(theta) * gy) + phase)
        peak = float(np.max(np.abs(z)))
        z = z * (amplitude / peak) if peak > 0.0 else np.zeros_like(z)
        return cls(axis, axis, z)

    @classmethod
    def from_array(
        cls,
        heights: ArrayLike,
        cell_size: float | tuple[float, float],
        origin: tuple[float, float] | None = None,
        *,
        source: str | None = None,
    ) -> Heightfield:
        """A heightfield from a 2-D array of heights on a regular grid.

        ``heights[i, j]`` is the height at ``(x0 + i dx, y0 + j dy)``: the first index runs
        along x, as in :attr:`z` (an image's rows run along -y, see :meth:`from_image`).

        Args:
            heights: Heights (nx, ny) [m], finite, nx >= 2 and ny >= 2.
            cell_size: Node spacing [m], > 0: one number for both axes, or a pair (dx, dy).
            origin: World (x0, y0) of the node ``heights[0, 0]`` [m]; default None centres the
                grid on the world origin (where the landing functions touch down).
            source: The file the heights came from, for :meth:`describe` (and :attr:`spec`
                for a ``.npz`` or ``.csv`` file).

        Returns:
            The heightfield; ``from_array(hf.z, ...)`` of a regular grid gives ``hf`` back.

        Raises:
            TerrainError: ``heights`` not a finite 2-D array of at least 2 x 2 numbers,
                ``cell_size`` not positive and finite, ``origin`` not a pair of finite numbers.
        """
        try:
            z = np.array(heights, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise TerrainError(
                "heights", f"must be a 2-D array of numbers [m], got {type(heights).__name__}"
            ) from exc
        if z.ndim != 2 or min(z.shape) < 2:
            raise TerrainError(
                "heights",
                f"must be a 2-D array (nx, ny) of at least 2 x 2 heights [m], heights[i, j] at "
                f"(x0 + i dx, y0 + j dy), got shape {z.shape}",
            )
        bad = np.argwhere(~np.isfinite(z))
        if bad.size:
            i, j = (int(k) for k in bad[0])
            raise TerrainError(
                "heights",
                f"must be finite, got {_show(z[i, j])} at index ({i}, {j}) "
                f"({bad.shape[0]} non-finite value(s) in all)",
            )
        dx, dy = _pair("cell_size", cell_size, positive=True)
        nx, ny = z.shape
        if origin is None:
            x0, y0 = -0.5 * (nx - 1) * dx, -0.5 * (ny - 1) * dy
        else:
            x0, y0 = _pair("origin", origin, positive=False)
        x = x0 + dx * np.arange(nx)
        y = y0 + dy * np.arange(ny)
        return cls(x, y, z, source=source)

    @classmethod
    def from_image(
        cls,
        path: str | os.PathLike[str],
        cell_size: float | tuple[float, float],
        height_range: tuple[float, float],
        origin: tuple[float, float] | None = None,
    ) -> Heightfield:
        """A heightfield from a grey-scale image (PNG, TIFF, ...): one pixel a node.

        The image is read by Pillow (or imageio when Pillow is missing); colour images are
        converted to grey (ITU-R 601-2 luma). A pixel's value, as a fraction of the format's
        full scale (255 for 8-bit, 65535 for 16-bit images, 1 for floating-point ones), maps
        linearly onto ``height_range``: black is ``height_range[0]``, white
        ``height_range[1]``. The image is north-up: its columns run along +x and its rows,
        top to bottom, along -y, so the top-left pixel is the node of largest y, smallest x.

        Args:
            path: The image file.
            cell_size: Ground size of a pixel [m], > 0: one number, or a pair (dx, dy).
            height_range: Heights (black, white) [m], finite.
            origin: World (x, y) of the bottom-left pixel's node [m]; default None centres
                the grid on the world origin.

        Returns:
            The heightfield, nx = the image's width, ny = its height.

        Raises:
            ParameterError: Neither Pillow nor imageio is installed.
            TerrainError: A missing or unreadable file, a floating-point image outside
                [0, 1], or bad ``cell_size``, ``height_range`` or ``origin``.
        """
        p = Path(path)
        low, high = _pair("height_range", height_range, positive=False)
        grey, full_scale = _read_grey_image(p)
        fraction = grey[::-1, :].T / full_scale
        heights = low + fraction * (high - low)
        return cls.from_array(heights, cell_size, origin, source=str(path))

    @classmethod
    def from_geotiff(
        cls, path: str | os.PathLike[str], *, band: int = 1, centred: bool = False
    ) -> Heightfield:
        """A heightfield from a GeoTIFF digital elevation model (needs rasterio, ``[geo]``).

        The cell size and origin come from the file's affine transform, in the file's
        projected coordinates [m]: the node of pixel (row r, column c) is at its centre,
        ``x = c0 + a (c + 1/2)``, ``y = f0 + e (r + 1/2)`` (transform (a, 0, c0, 0, e, f0);
        at the pixel's corner, without the 1/2, when the file says ``AREA_OR_POINT=Point``).
        North-up (e < 0) and south-up grids are both read with y increasing.

        Args:
            path: The GeoTIFF file.
            band: The band holding the elevations [m], 1-based.
            centred: Shift the grid so that its centre is the world origin (the landing
                functions touch down at (0, 0)); default False keeps the file's coordinates.

        Returns:
            The heightfield, with ``source`` the path.

        Raises:
            ParameterError: rasterio is not installed (``pip install 'uavland[geo]'``).
            TerrainError: An unreadable file or missing band; a rotated or sheared transform
                (warp it north-up first, e.g. ``gdalwarp``); a geographic CRS (degrees) or
                a projected one whose unit is not the metre (reproject first, e.g. to UTM);
                cells holding the no-data value or NaN.
        """
        from uavland._optional import require

        rasterio = require("rasterio", "geo", "Heightfield.from_geotiff", "rasterio.errors")
        p = Path(path)
        if not p.is_file():
            raise TerrainError("path", f"no such file: {str(p)!r}")
        try:
            with rasterio.open(p) as dataset:
                if isinstance(band, bool) or not isinstance(band, numbers.Integral):
                    raise TerrainError("band", f"must be an int, got {band!r}")
                if not 1 <= band <= dataset.count:
                    raise TerrainError(
                        "band", f"must be in 1..{dataset.count} for {str(p)!r}, got {band!r}"
                    )
                transform = dataset.transform
                crs = dataset.crs
                nodata = dataset.nodata
                area_or_point = str(dataset.tags().get("AREA_OR_POINT", "Area"))
                data = np.asarray(dataset.read(int(band)), dtype=np.float64)
        except rasterio.errors.RasterioError as exc:
            raise TerrainError("path", f"cannot read {str(p)!r} as a GeoTIFF: {exc}") from exc
        a, b, c0, d, e, f0 = (float(transform[k]) for k in range(6))
        if b != 0.0 or d != 0.0:
            raise TerrainError(
                "transform",
                f"{str(p)!r} has a rotated or sheared transform (b = {b!r}, d = {d!r}); allowed: "
                "north-up grids (b = d = 0); warp it first, e.g. gdalwarp",
            )
        if crs is not None:
            if crs.is_geographic:
                raise TerrainError(
                    "crs",
                    f"{str(p)!r} is in the geographic CRS {crs} (degrees); allowed: a projected "
                    "CRS in metres (e.g. UTM); reproject it first, e.g. gdalwarp -t_srs",
                )
            try:
                unit, factor = crs.linear_units_factor
            except rasterio.errors.CRSError as exc:
                raise TerrainError(
                    "crs", f"{str(p)!r} has a CRS {crs} without linear units; allowed: metres"
                ) from exc
            if factor != 1.0:
                raise TerrainError(
                    "crs",
                    f"{str(p)!r} is in {crs}, whose unit is {unit!r} ({factor!r} m); allowed: "
                    "metres; reproject it first, e.g. gdalwarp -t_srs",
                )
        invalid = ~np.isfinite(data)
        if nodata is not None and math.isfinite(nodata):
            invalid |= data == nodata
        if invalid.any():
            row, col = (int(k) for k in np.argwhere(invalid)[0])
            raise TerrainError(
                "heights",
                f"{int(invalid.sum())} cell(s) of band {band} of {str(p)!r} hold no elevation "
                f"(no-data value {nodata!r} or NaN), the first at row {row}, column {col}; "
                "fill them first (e.g. gdal_fillnodata)",
            )
        offset = 0.0 if area_or_point.lower() == "point" else 0.5
        rows, cols = data.shape
        heights = data.T  # heights[i, j]: column i (along x), row j
        x0 = c0 + a * offset
        y0 = f0 + e * offset
        if a < 0.0:
            heights = heights[::-1, :]
            x0 = c0 + a * (cols - 1 + offset)
        if e < 0.0:  # north-up: the rows run along -y
            heights = heights[:, ::-1]
            y0 = f0 + e * (rows - 1 + offset)
        origin = None if centred else (x0, y0)
        return cls.from_array(heights, (abs(a), abs(e)), origin, source=str(path))

    @classmethod
    def sample(
        cls,
        terrain: Terrain,
        *,
        half_extent_m: float,
        center_xy: tuple[float, float] = (0.0, 0.0),
        resolution_m: float = 0.01,
    ) -> Heightfield:
        """Sample any terrain's heights on a square grid (the kernel's form of a terrain).

        The nodes are the points of the lattice ``resolution_m * (k, l)`` (k, l integers) in
        the square of half-side ``half_extent_m`` around ``center_xy``, widened to whole
        cells; aligning the grid with the lattice makes the sample independent of where the
        square falls. :meth:`sampling_error` measures how far the result is from the terrain.

        Args:
            terrain: Any terrain; only its :meth:`Terrain.height` is called, once, with the
                (nx, ny) arrays of the grid.
            half_extent_m: Half the side of the square [m], > 0.
            center_xy: World (x, y) of the square's centre [m].
            resolution_m: Node spacing [m], > 0.

        Returns:
            The heightfield (no ``source``).

        Raises:
            TerrainError: Bad arguments, more than :data:`MAX_RANDOM_NODES_PER_AXIS` nodes
                per axis, or non-finite heights from the terrain (the message names a node).
        """
        if not isinstance(terrain, Terrain):
            raise TerrainError("terrain", f"must be a Terrain, got {type(terrain).__name__}")
        half = _real("half_extent_m", half_extent_m, "> 0 [m]")
        if half <= 0.0:
            raise TerrainError("half_extent_m", f"must be > 0 [m], got {_show(half_extent_m)}")
        resolution = _real("resolution_m", resolution_m, "> 0 [m]")
        if resolution <= 0.0:
            raise TerrainError("resolution_m", f"must be > 0 [m], got {_show(resolution_m)}")
        cx, cy = _pair("center_xy", center_xy, positive=False)
        axes = []
        for centre in (cx, cy):
            first = math.floor((centre - half) / resolution)
            last = math.ceil((centre + half) / resolution)
            nodes = last - first + 1
            if nodes > MAX_RANDOM_NODES_PER_AXIS:
                raise TerrainError(
                    "resolution_m",
                    f"{resolution!r} m over {2.0 * half!r} m gives {nodes} nodes per axis; "
                    f"allowed: at most {MAX_RANDOM_NODES_PER_AXIS}",
                )
            axes.append(resolution * np.arange(first, last + 1, dtype=np.float64))
        gx, gy = np.meshgrid(axes[0], axes[1], indexing="ij")
        try:
            z = np.broadcast_to(np.asarray(terrain.height(gx, gy), dtype=np.float64), gx.shape)
        except (TypeError, ValueError) as exc:
            raise TerrainError(
                "terrain",
                f"{type(terrain).__name__}.height must return heights of the shape of its "
                f"inputs {gx.shape} [m]: {exc}",
            ) from exc
        bad = np.argwhere(~np.isfinite(z))
        if bad.size:
            i, j = (int(k) for k in bad[0])
            raise TerrainError(
                "terrain",
                f"{type(terrain).__name__}.height returned {_show(z[i, j])} at "
                f"({_show(gx[i, j])}, {_show(gy[i, j])}) m; heights must be finite",
            )
        return cls(axes[0], axes[1], z)

    def sampling_error(self, terrain: Terrain) -> tuple[float, float]:
        """How far this grid's interpolation is from a terrain, between the nodes.

        The bilinear interpolant is exact at the nodes; its error is largest between them.
        The height error is measured at every cell's centre and at the midpoint of every
        cell edge, the gradient error at every cell's centre.

        Args:
            terrain: The terrain the grid samples (e.g. by :meth:`sample`).

        Returns:
            ``(height_error, gradient_error)``: the largest abs(terrain height - grid height)
            [m] over those points, and the largest abs difference of a gradient component
            [m/m] over the cell centres.
        """
        xm = 0.5 * (self.x[:-1] + self.x[1:])
        ym = 0.5 * (self.y[:-1] + self.y[1:])
        height_error = 0.0
        for px, py in ((xm, ym), (xm, self.y), (self.x, ym)):
            gx, gy = np.meshgrid(px, py, indexing="ij")
            diff = np.abs(np.asarray(terrain.height(gx, gy)) - self.height(gx, gy))
            height_error = max(height_error, float(np.max(diff)))
        gx, gy = np.meshgrid(xm, ym, indexing="ij")
        gradient_diff = np.abs(np.asarray(terrain.gradient(gx, gy)) - self.gradient(gx, gy))
        return height_error, float(np.max(gradient_diff))

    @classmethod
    def stairs(
        cls,
        *,
        step_height_m: float = 0.05,
        tread_depth_m: float = 0.3,
        count: int = 5,
        direction_deg: float = 90.0,
        first_edge_m: float = 0.0,
        extent_m: float = 4.0,
        resolution_m: float = 0.01,
    ) -> Heightfield:
        """A flight of stairs: ``count`` risers of ``step_height_m``, ``tread_depth_m`` apart.

        With u = (cos direction_deg, sin direction_deg) and s = (x, y) . u, the k-th edge
        (k = 0 ... count - 1) is the line s = first_edge_m + k tread_depth_m, and the height is
        step_height_m times the number of edges at or behind the point: 0 before the first
        edge, k + 1 on the k-th tread, count * step_height_m on the landing beyond the last.
        The grid is the square of side ``extent_m`` centred on the origin (as
        :meth:`random`); a node within 1e-9 treads of an edge counts as on it (the raised
        side). Between the nodes the interpolation turns each riser into a ramp one cell wide
        that ends at the edge; along x or y (direction a multiple of 90 deg) and with the
        edges on grid lines (offsets multiples of the spacing) the ramp lies in the cells just
        before the edges, and the treads are exact. No random draw: the same arguments give
        the same stairs.

        Args:
            step_height_m: Height of each riser [m], finite (negative: stairs down).
            tread_depth_m: Distance between consecutive edges along u [m], > 0.
            count: Number of risers, >= 1.
            direction_deg: Direction of u, the way up, counter-clockwise from +x [deg].
            first_edge_m: Offset of the first edge from the origin along u [m].
            extent_m: Side of the square grid [m], > 0.
            resolution_m: Wanted node spacing [m], as in :meth:`random`.

        Returns:
            The heightfield.
        """
        rise = _real("step_height_m", step_height_m)
        tread = _real("tread_depth_m", tread_depth_m, "> 0 [m]")
        if tread <= 0.0:
            raise TerrainError("tread_depth_m", f"must be > 0 [m], got {_show(tread_depth_m)}")
        if isinstance(count, bool) or not isinstance(count, numbers.Integral) or count < 1:
            raise TerrainError("count", f"must be an int >= 1, got {count!r}")
        ux, uy = _unit_xy(_real("direction_deg", direction_deg))
        first = _real("first_edge_m", first_edge_m)
        axis = _square_axis(extent_m, resolution_m)
        gx, gy = np.meshgrid(axis, axis, indexing="ij")
        s = gx * ux + gy * uy
        # edges at or behind the point, with a relative slack for the rounding of s on an edge
        passed = np.floor((s - first) / tread + 1e-9) + 1.0
        z = rise * np.clip(passed, 0.0, float(count))
        return cls(axis, axis, z)

    @classmethod
    def boulders(
        cls,
        seed: int,
        *,
        count: int = 20,
        radius_range_m: tuple[float, float] = (0.05, 0.2),
        height_range_m: tuple[float, float] = (0.02, 0.08),
        extent_m: float = 2.0,
        resolution_m: float = 0.01,
    ) -> Heightfield:
        """A seeded field of boulders on flat ground at z = 0.

        Each boulder is the upper half of an ellipsoid of revolution: radius R on the ground,
        height H at its centre, h = H sqrt(1 - r^2 / R^2) at a distance r < R from it. Where
        boulders overlap the ground is the highest of them (the union of the rocks). The
        layout is :func:`boulder_layout` of the same arguments: centres uniform in the square
        of side ``extent_m`` centred on the origin (the grid, as :meth:`random`), radii and
        heights uniform in their ranges. The same arguments always give the same field.

        Args:
            seed: Seed of ``numpy.random.default_rng``, an int >= 0.
            count: Number of boulders, >= 0.
            radius_range_m: (smallest, largest) ground radius [m], 0 < smallest <= largest.
            height_range_m: (smallest, largest) height [m], 0 <= smallest <= largest.
            extent_m: Side of the square [m], > 0.
            resolution_m: Wanted node spacing [m], as in :meth:`random`.

        Returns:
            The heightfield.
        """
        axis = _square_axis(extent_m, resolution_m)
        layout = boulder_layout(
            seed,
            count=count,
            radius_range_m=radius_range_m,
            height_range_m=height_range_m,
            extent_m=extent_m,
        )
        gx, gy = np.meshgrid(axis, axis, indexing="ij")
        z = np.zeros_like(gx)
        for bx, by, radius, height in layout:
            r2 = ((gx - bx) ** 2 + (gy - by) ** 2) / (radius * radius)
            z = np.maximum(z, height * np.sqrt(np.maximum(1.0 - r2, 0.0)))
        return cls(axis, axis, z)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the grid to a ``.npz`` archive (or ``.csv``) that :meth:`from_file` reads back.

        The ``.csv`` holds every value with 17 significant digits, so both formats round-trip
        exactly.

        Args:
            path: The file to write; its extension (``.npz`` or ``.csv``) selects the format.
        """
        p = Path(path)
        suffix = p.suffix.lower()
        if suffix == ".npz":
            with p.open("wb") as stream:  # a stream: numpy would append ".npz" to ".NPZ"
                np.savez(stream, x=self.x, y=self.y, z=self.z)
        elif suffix == ".csv":
            gx, gy = np.meshgrid(self.x, self.y, indexing="ij")
            rows = np.column_stack((gx.ravel(), gy.ravel(), self.z.ravel()))
            np.savetxt(p, rows, fmt="%.17g", delimiter=",", header="x,y,z", comments="")
        else:
            raise TerrainError(
                "path",
                f"unsupported file extension {p.suffix!r} of {str(p)!r}; allowed: .npz or .csv",
            )

    # ---------------------------------------------------------------- queries

    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The grid's rectangle ((x_min, x_max), (y_min, y_max)) [m]."""
        return (
            (float(self.x[0]), float(self.x[-1])),
            (float(self.y[0]), float(self.y[-1])),
        )

    def _evaluate(
        self, x: ArrayLike, y: ArrayLike, *, want_height: bool, want_gradient: bool
    ) -> tuple[FloatArray | None, FloatArray | None]:
        xa = np.asarray(x, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        # Searching the interior nodes gives the cell index 0 ... n-2 directly: a point on a
        # shared cell edge belongs to the cell on the + side (side="right"), points on the last
        # line or beyond to the last cell, points before the first line to the first cell.
        i = self._x_inner.searchsorted(xa, side="right")
        j = self._y_inner.searchsorted(ya, side="right")
        dx = self._dx[i]
        dy = self._dy[j]
        # Clamping to the grid's rectangle is clamping the in-cell coordinates to [0, 1].
        tx_raw = (xa - self.x[i]) / dx
        ty_raw = (ya - self.y[j]) / dy
        tx = np.minimum(np.maximum(tx_raw, 0.0), 1.0)
        ty = np.minimum(np.maximum(ty_raw, 0.0), 1.0)
        corners = self._corners[i, j]
        z00 = corners[..., 0]
        z10 = corners[..., 1]
        z01 = corners[..., 2]
        z11 = corners[..., 3]
        sx = 1.0 - tx
        sy = 1.0 - ty
        heights = None
        gradients = None
        if want_height:
            # The weighted form is exact at the nodes (a weight of 1 times the node's height).
            heights = np.asarray(sy * (sx * z00 + tx * z10) + ty * (sx * z01 + tx * z11))
        if want_gradient:
            hx = (sy * (z10 - z00) + ty * (z11 - z01)) / dx
            hy = (sx * (z01 - z00) + tx * (z11 - z10)) / dy
            gradients = np.empty((*np.shape(hx), 2))
            gradients[..., 0] = np.where((tx_raw < 0.0) | (tx_raw > 1.0), 0.0, hx)
            gradients[..., 1] = np.where((ty_raw < 0.0) | (ty_raw > 1.0), 0.0, hy)
        return heights, gradients

    def height(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Bilinearly interpolated height under the points (x, y), clamped outside [m]."""
        heights, _ = self._evaluate(x, y, want_height=True, want_gradient=False)
        return np.asarray(heights)

    def gradient(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Exact gradient of the bilinear interpolant under the points (x, y) [m/m].

        On a shared cell edge the + side's cell is used; along a clamped direction outside the
        grid the component is zero.
        """
        _, gradients = self._evaluate(x, y, want_height=False, want_gradient=True)
        return np.asarray(gradients)

    def height_and_normal(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Height [m] and unit normal under the points (x, y), sharing the cell look-up."""
        heights, gradients = self._evaluate(x, y, want_height=True, want_gradient=True)
        return np.asarray(heights), _normal_from_gradient(np.asarray(gradients))

    def describe(self) -> str:
        """Return a short description of the grid."""
        (x0, x1), (y0, y1) = self.bounds
        text = (
            f"heightfield of {self.x.size} x {self.y.size} nodes over x [{_fmt(x0)}, "
            f"{_fmt(x1)}] m, y [{_fmt(y0)}, {_fmt(y1)}] m, z [{_fmt(self.z.min())}, "
            f"{_fmt(self.z.max())}] m"
        )
        return text if self.source is None else f"{text} from {self.source}"

    @property
    def spec(self) -> str | None:
        """``"heightfield:PATH"`` for a grid read from a ``.npz`` or ``.csv`` file, else None."""
        if self.source is None or Path(self.source).suffix.lower() not in (".npz", ".csv"):
            return None
        return f"heightfield:{self.source}"


def boulder_layout(
    seed: int,
    *,
    count: int = 20,
    radius_range_m: tuple[float, float] = (0.05, 0.2),
    height_range_m: tuple[float, float] = (0.02, 0.08),
    extent_m: float = 2.0,
) -> FloatArray:
    """The boulders of :meth:`Heightfield.boulders`: rows (x [m], y [m], radius [m], height [m]).

    ``numpy.random.default_rng(seed)`` draws, in this order, the ``count`` centres' x, their
    y (each uniform in [-extent_m / 2, extent_m / 2)), the radii and the heights (uniform in
    their ranges).

    Args:
        seed: Seed of ``numpy.random.default_rng``, an int >= 0.
        count: Number of boulders, >= 0.
        radius_range_m: (smallest, largest) ground radius [m], 0 < smallest <= largest.
        height_range_m: (smallest, largest) height [m], 0 <= smallest <= largest.
        extent_m: Side of the square of the centres [m], > 0.

    Returns:
        A read-only array (count, 4).
    """
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise TerrainError("seed", f"must be an int >= 0, got {seed!r}")
    if isinstance(count, bool) or not isinstance(count, numbers.Integral) or count < 0:
        raise TerrainError("count", f"must be an int >= 0, got {count!r}")
    r_low, r_high = _pair("radius_range_m", radius_range_m, positive=False)
    if not 0.0 < r_low <= r_high:
        raise TerrainError(
            "radius_range_m", f"must satisfy 0 < smallest <= largest [m], got {radius_range_m!r}"
        )
    h_low, h_high = _pair("height_range_m", height_range_m, positive=False)
    if not 0.0 <= h_low <= h_high:
        raise TerrainError(
            "height_range_m", f"must satisfy 0 <= smallest <= largest [m], got {height_range_m!r}"
        )
    extent = _real("extent_m", extent_m, "> 0 [m]")
    if extent <= 0.0:
        raise TerrainError("extent_m", f"must be > 0 [m], got {_show(extent_m)}")
    rng = np.random.default_rng(int(seed))
    n = int(count)
    layout = np.column_stack(
        (
            rng.uniform(-extent / 2.0, extent / 2.0, n),
            rng.uniform(-extent / 2.0, extent / 2.0, n),
            rng.uniform(r_low, r_high, n),
            rng.uniform(h_low, h_high, n),
        )
    )
    layout.setflags(write=False)
    return layout


# --------------------------------------------------------------------------------------------
# Sampling any terrain into the kernel's heightfield
# --------------------------------------------------------------------------------------------

#: Default node spacing of a sampled terrain [m]: the bilinear interpolation's error on a
#: smooth terrain is about (|h_xx| + |h_yy|) spacing^2 / 8, 3.1e-5 m measured on 2 cm bumps of
#: 0.8 m wavelength (docs/terrain.rst), below the contact's static penetration; 1 cm keeps the
#: paper's UAV's default square (2.8 m) at 281 x 281 nodes (0.6 MB).
SAMPLING_RESOLUTION_M = 0.01
#: Default travel allowance of the sampled square beyond the vehicle's footprint [m]: a landing
#: at the paper's speeds (V_Y up to 2 m/s) moves the footpads a few decimetres after touchdown.
SAMPLING_TRAVEL_MARGIN_M = 1.0
#: A sampled terrain whose interpolation is farther than this from the terrain warns [m]: a
#: fifth of the contact's static penetration under the paper's UAV on flat ground (0.25 mm,
#: measured in docs/terrain.rst), so the sampled ground moves the resting footpads by less.
SAMPLING_TOLERANCE_M = 5e-5


class TerrainSamplingWarning(UserWarning):
    """A terrain sampled into a heightfield is coarser than the tolerance, or left behind."""


@dataclass(frozen=True, kw_only=True, slots=True)
class TerrainSampling:
    """How a terrain without a compiled form is sampled into the kernel's heightfield.

    The square of half-side ``half_extent_m`` around ``center_xy`` is sampled with
    :meth:`Heightfield.sample`; outside it the sampled ground continues at its border heights
    (the heightfield's clamping), and a run whose footpads leave the square warns.

    Attributes:
        resolution_m: Node spacing [m], > 0.
        half_extent_m: Half the side of the square [m], > 0; None (default): the vehicle's
            footprint (the farthest footpad from the base at the nominal pose, plus its radius)
            plus ``travel_margin_m``.
        center_xy: World (x, y) of the square's centre [m]; None (default): the base's (x, y)
            at the nominal pose, the origin for the landing functions' touchdown point.
        travel_margin_m: Allowance beyond the footprint for the default extent [m], >= 0.
        tolerance_m: A height error above this warns [m], >= 0.
    """

    resolution_m: float = SAMPLING_RESOLUTION_M
    half_extent_m: float | None = None
    center_xy: tuple[float, float] | None = None
    travel_margin_m: float = SAMPLING_TRAVEL_MARGIN_M
    tolerance_m: float = SAMPLING_TOLERANCE_M

    def __post_init__(self) -> None:
        for name in ("resolution_m", "half_extent_m"):
            value = getattr(self, name)
            if value is None and name == "half_extent_m":
                continue
            checked = _real(name, value, "> 0 [m]")
            if checked <= 0.0:
                raise TerrainError(name, f"must be > 0 [m], got {_show(value)}")
            object.__setattr__(self, name, checked)
        for name in ("travel_margin_m", "tolerance_m"):
            value = getattr(self, name)
            checked = _real(name, value, ">= 0 [m]")
            if checked < 0.0:
                raise TerrainError(name, f"must be >= 0 [m], got {_show(value)}")
            object.__setattr__(self, name, checked)
        if self.center_xy is not None:
            object.__setattr__(
                self, "center_xy", _pair("center_xy", self.center_xy, positive=False)
            )


@dataclass(frozen=True, kw_only=True, slots=True)
class SamplingReport:
    """What sampling a terrain gave: the grid and its error (:meth:`Heightfield.sampling_error`).

    Attributes:
        terrain: The sampled terrain's :meth:`Terrain.describe`.
        resolution_m: Node spacing [m].
        bounds: The grid's ((x_min, x_max), (y_min, y_max)) [m].
        nodes: (nx, ny).
        height_error_m: Largest height difference at the cell centres and edge midpoints [m].
        gradient_error: Largest gradient-component difference at the cell centres [m/m].
        tolerance_m: The height error above which the sampling warned [m].
    """

    terrain: str
    resolution_m: float
    bounds: tuple[tuple[float, float], tuple[float, float]]
    nodes: tuple[int, int]
    height_error_m: float
    gradient_error: float
    tolerance_m: float

    def to_dict(self) -> dict[str, Any]:
        """The report as JSON-ready values (for a trajectory's metadata)."""
        return {
            "terrain": self.terrain,
            "resolution_m": self.resolution_m,
            "bounds_m": [list(self.bounds[0]), list(self.bounds[1])],
            "nodes": list(self.nodes),
            "height_error_m": self.height_error_m,
            "gradient_error": self.gradient_error,
            "tolerance_m": self.tolerance_m,
        }


def sample_terrain(
    terrain: Terrain,
    *,
    half_extent_m: float,
    center_xy: tuple[float, float] = (0.0, 0.0),
    resolution_m: float = SAMPLING_RESOLUTION_M,
    tolerance_m: float = SAMPLING_TOLERANCE_M,
) -> tuple[Heightfield, SamplingReport]:
    """Sample a terrain into a heightfield and measure the error; warn above the tolerance.

    Args:
        terrain: Any terrain.
        half_extent_m: Half the side of the sampled square [m], > 0.
        center_xy: World (x, y) of the square's centre [m].
        resolution_m: Node spacing [m], > 0.
        tolerance_m: A height error above this warns with :class:`TerrainSamplingWarning` [m].

    Returns:
        ``(heightfield, report)``.
    """
    field_ = Heightfield.sample(
        terrain, half_extent_m=half_extent_m, center_xy=center_xy, resolution_m=resolution_m
    )
    height_error, gradient_error = field_.sampling_error(terrain)
    report = SamplingReport(
        terrain=terrain.describe(),
        resolution_m=float(resolution_m),
        bounds=field_.bounds,
        nodes=(field_.x.size, field_.y.size),
        height_error_m=height_error,
        gradient_error=gradient_error,
        tolerance_m=float(tolerance_m),
    )
    if height_error > tolerance_m:
        warnings.warn(
            f"{terrain.describe()} sampled every {resolution_m:g} m departs from its "
            f"interpolation by up to {height_error:.3g} m (tolerance {tolerance_m:g} m, gradient "
            f"error {gradient_error:.3g}); use a finer TerrainSampling(resolution_m=...)",
            TerrainSamplingWarning,
            stacklevel=3,
        )
    return field_, report


# --------------------------------------------------------------------------------------------
# Command-line strings
# --------------------------------------------------------------------------------------------


def _bad_spec(spec: object, why: str) -> TerrainError:
    return TerrainError("terrain", f"{why} in {spec!r}; accepted forms: {TERRAIN_FORMS}")


def parse_terrain(spec: str) -> Terrain:
    """Build a terrain from a command-line string.

    The accepted forms (case-insensitive keyword, surrounding spaces ignored; H and EDGE in
    metres, DEG in degrees):

    * ``flat`` or ``flat:H``: :class:`Flat` at height H (default 0);
    * ``step:H`` or ``step:H:EDGE``: :class:`Step` of height H (negative for a drop) raised
      towards +y beyond the line y = EDGE (default 0);
    * ``slope:DEG``: :class:`Slope` rising towards +y at DEG;
    * ``compound:H:DEG`` or ``compound:H:DEG:EDGE``: a step of H (edge at y = EDGE) on a slope
      of DEG, both rising towards +y (:meth:`Compound.step_on_slope`);
    * ``heightfield:PATH``: :meth:`Heightfield.from_file` of PATH (which may contain ``:``).

    ``parse_terrain(t.spec)`` rebuilds ``t`` for every terrain whose :attr:`Terrain.spec` is not
    None.

    Args:
        spec: The string, e.g. ``"step:0.05"``.

    Returns:
        The terrain.

    Raises:
        TerrainError: With field ``terrain`` for an unknown form, a malformed number or
            parameters out of range (the message quotes the string and lists the accepted
            forms).
    """
    if not isinstance(spec, str):
        raise _bad_spec(spec, f"expected a string, got {type(spec).__name__}")
    kind, has_args, rest = spec.strip().partition(":")
    kind = kind.strip().lower()
    if kind == "heightfield":
        path = rest.strip()
        if not path:
            raise _bad_spec(spec, "missing the PATH of heightfield:PATH")
        try:
            return Heightfield.from_file(path)
        except TerrainError as exc:
            raise _bad_spec(spec, str(exc)) from exc
    arity = {"flat": (0, 1), "step": (1, 2), "slope": (1, 1), "compound": (2, 3)}
    if kind not in arity:
        raise _bad_spec(spec, f"unknown terrain kind {kind!r}")
    texts = [t.strip() for t in rest.split(":")] if has_args else []
    low, high = arity[kind]
    if not low <= len(texts) <= high:
        raise _bad_spec(spec, f"wrong number of parameters ({len(texts)}) for {kind!r}")
    values: list[float] = []
    for text in texts:
        try:
            values.append(float(text))
        except ValueError:
            raise _bad_spec(spec, f"{text!r} is not a number") from None
    try:
        if kind == "flat":
            return Flat(base_height=values[0] if values else 0.0)
        if kind == "step":
            return Step(step_height=values[0], edge=values[1] if len(values) > 1 else 0.0)
        if kind == "slope":
            return Slope(angle_deg=values[0])
        return Compound.step_on_slope(
            values[0], values[1], edge=values[2] if len(values) > 2 else 0.0
        )
    except TerrainError as exc:
        raise _bad_spec(spec, str(exc)) from exc
