"""Browser replays of recorded trajectories with Meshcat (``pip install 'uavland[viz]'``).

A :class:`Replay` takes a :class:`~uavland.trajectory.Trajectory`, never the simulation loop
(as Pinocchio's ``BaseVisualizer.play`` does): it rebuilds the vehicle's visual model from the
URDF (Pinocchio's ``GeometryType.VISUAL`` geometry), the terrain from the trajectory's metadata,
and turns the logged samples into a Meshcat animation. Three outputs:

* a self-contained HTML file (:meth:`Replay.save_html`) with Meshcat's JavaScript viewer, the
  scene and a readout (time, playback speed, stability distance, a time slider) inlined: it
  plays in a browser from disk, without a server or a network; in Jupyter a replay displays
  inline (:meth:`Replay._repr_html_`);
* a live viewer (:meth:`Replay.open`): a Meshcat server in a subprocess, its URL returned;
* a video (:meth:`Replay.save_video`, :mod:`uavland.viz.video`): the page's frames rendered by
  headless Chromium and encoded as .mp4 or .gif.

The Meshcat scene under ``/meshcat/uavland`` (placed so that the run's centre is at the
viewer's origin, where the camera looks):

* ``vehicle/<joint>``: one node per joint of the full vehicle's Pinocchio model that carries
  geometry, animated with the joint's world placement ``oMi``;
  ``vehicle/<joint>/<geometry>`` holds a visual primitive (box, cylinder, sphere, cone) or mesh,
  placed on its joint as in Pinocchio's ``GeometryModel``. So a geometry's world placement is
  Pinocchio's ``oMg`` (:func:`pinocchio.updateGeometryPlacements`).
* ``terrain/...``: the ground, static: a slab for :class:`~uavland.terrain.Flat`, two slabs
  for :class:`~uavland.terrain.Step`, a tilted slab for :class:`~uavland.terrain.Slope`, a
  triangle mesh for :class:`~uavland.terrain.Heightfield` and any other terrain.
* ``forces/<footpad>``: optional arrows of the applied contact force (normal + friction, world
  frame) on each footpad, from the sole, of length proportional to the force, drawn over the
  vehicle in a colour of their own.
* ``support/<k>``: the support polygon, the convex hull of the soles of the footpads in
  contact, on the ground; one pre-built polygon per stretch of samples with the same footpads
  in contact (and soles within the tolerance), shown while it holds, coloured by the
  stability distance.
* ``com/marker`` and ``com/plumb``: the centre of mass, and the plumb line from it down to its
  projection on the ground (along gravity).

The animation has keyframes at the display rate (:attr:`Replay.fps` frames per second of
playback), plus the logged samples needed to keep every animated point within
:attr:`Replay.tolerance` of its logged position when the viewer interpolates between them
(:func:`select_keyframes`); its values are float32, what three.js stores.

Meshcat is imported only when a scene is drawn; without it the functions raise a
:class:`~uavland.errors.ParameterError` that says what to install.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import uuid
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from uavland._optional import require
from uavland.errors import ModelError, ParameterError, TerrainError, UavlandError
from uavland.trajectory import Trajectory
from uavland.viz.meshcat_server import LOOPBACK

if TYPE_CHECKING:
    from uavland.terrain import Terrain
    from uavland.vehicle.model import Vehicle

__all__ = [
    "DEFAULT_FPS",
    "DEFAULT_TOLERANCE_M",
    "INSTALL_HINT",
    "Replay",
    "SceneRecorder",
    "SupportPolygon",
    "TerrainPart",
    "full_configurations",
    "import_meshcat",
    "interpolation_errors",
    "load_trajectory",
    "save_html",
    "select_keyframes",
    "stability_color",
    "terrain_from_meta",
    "terrain_parts",
    "vehicle_from_meta",
    "wait_for_interrupt",
]

#: What to install for the replays.
INSTALL_HINT = "pip install 'uavland[viz]'"

#: The Meshcat path under which a replay draws its scene.
ROOT_PATH = "/meshcat/uavland"

#: Thickness of the terrain slabs below the surface [m] (visual only).
TERRAIN_THICKNESS_M = 0.05
#: Margin of the drawn ground around the footpads' footprint over the run [m].
TERRAIN_MARGIN_M = 1.0
#: Most nodes per axis of a terrain drawn as a triangle mesh (keeps the HTML file small).
MESH_MAX_NODES = 161
#: Length of the longest contact-force arrow when no force scale is given [m].
DEFAULT_LONGEST_ARROW_M = 0.6
#: Radius of the contact-force arrows' shafts [m]: thicker than the legs' tubes (0.012 m).
ARROW_RADIUS_M = 0.015
#: Radius of the arrows' heads [m].
ARROW_HEAD_RADIUS_M = 0.035
#: Share of an arrow's length taken by its head.
ARROW_HEAD_FRACTION = 0.2
#: Radius of the centre-of-mass marker [m].
COM_RADIUS_M = 0.025
#: Radius of the plumb line under the centre of mass [m], and of its foot on the ground [m].
PLUMB_RADIUS_M = 0.004
PLUMB_FOOT_RADIUS_M = 0.03
#: Height of the support polygon and the plumb line's foot above the ground [m]: above the
#: terrain's top face by more than the depth buffer resolves at a few metres, so they do not
#: flicker through it.
GROUND_LIFT_M = 0.004
#: Default display rate: keyframes per second of playback (at least) [1/s].
DEFAULT_FPS = 30.0
#: Default largest distance between an animated point and its logged position [m]: below a
#: pixel for a camera framing the vehicle (about 1.5 mm per pixel at 800 px).
DEFAULT_TOLERANCE_M = 1e-3
#: The soles of a support polygon move at most this much before a new polygon is drawn,
#: when the tolerance is 0 [m] (an exact replay would otherwise draw one per sample).
SUPPORT_MIN_DRIFT_M = 1e-4
#: Half the width of the quad drawn around one or two soles in contact [m].
SUPPORT_POINT_HALF_WIDTH_M = 0.015
#: Shortest lever arm of a rotation in the keyframe test [m] (a vehicle's size is larger).
MIN_LEVER_M = 0.1
#: Vertical field of view of Meshcat's default camera [deg].
CAMERA_FOV_DEG = 75.0
#: Direction from the run's centre to the camera: azimuth from +x about +z, elevation [deg].
CAMERA_AZIMUTH_DEG = -35.0
CAMERA_ELEVATION_DEG = 22.0
#: Distance of the camera as a multiple of what just fits the run's bounding sphere.
CAMERA_MARGIN = 1.05
#: Height of an inline replay in a notebook [px].
NOTEBOOK_HEIGHT_PX = 480
#: Scale of an arrow without force: three.js needs an invertible matrix, so not exactly 0.
_HIDDEN_SCALE = 1e-6

_TERRAIN_COLOR = 0x8A9A7B
#: Magenta: a hue found nowhere else in the scene (the vehicle is grey, black, orange and
#: blue, the ground grey-green, the sky blue), so the arrows stand out from the legs.
_ARROW_COLOR = 0xFF00FF
_COM_COLOR = 0xFFFFFF
_OUTLINE_COLOR = 0x202020
#: Colours of the stability distance [RGB in 0-1]: red at d <= 0, yellow at half the
#: full-scale distance, green at and above it; grey where it is undefined.
STABILITY_COLORS = ((0.85, 0.10, 0.10), (0.95, 0.80, 0.10), (0.10, 0.75, 0.20))
_UNDEFINED_RGB = (0.5, 0.5, 0.5)
#: msgpack's extension code for a Float32Array (Meshcat's viewer decodes it as one).
_FLOAT32_EXT = 0x17


def stability_color(distance: ArrayLike, full_scale: float) -> NDArray[np.float64]:
    """Colours of stability distances: red at 0 and below, yellow at half, green at full_scale.

    Args:
        distance: Stability distances d_min [m], any shape; NaN is shown grey.
        full_scale: Distance shown green [m], > 0.

    Returns:
        RGB in [0, 1], shape ``distance.shape + (3,)``, linear between the three colours.
    """
    if not (math.isfinite(full_scale) and full_scale > 0.0):
        raise ParameterError("full_scale", f"must be > 0 [m], got {full_scale!r}")
    d = np.asarray(distance, dtype=float)
    s = np.clip(np.nan_to_num(d, nan=0.0) / full_scale, 0.0, 1.0)[..., None]
    red, yellow, green = (np.asarray(c) for c in STABILITY_COLORS)
    low = red + (yellow - red) * (2.0 * s)
    high = yellow + (green - yellow) * (2.0 * s - 1.0)
    out = np.where(s < 0.5, low, high)
    return np.where(np.isnan(d)[..., None], np.asarray(_UNDEFINED_RGB), out)


# --------------------------------------------------------------------------------------------
# Optional dependency, inputs
# --------------------------------------------------------------------------------------------


def import_meshcat() -> Any:
    """Import and return the ``meshcat`` package (with its geometry and animation modules).

    Raises:
        ParameterError: Meshcat is not installed (the message says what to install).
    """
    # umsgpack: meshcat's wire format, used by the HTML writer
    submodules = ("meshcat.animation", "meshcat.geometry", "meshcat.path", "umsgpack")
    return require("meshcat", "viz", "a replay", *submodules)


def load_trajectory(path: str | os.PathLike[str]) -> Trajectory:
    """Load a trajectory saved by :meth:`Trajectory.save`, with an error naming the file.

    Raises:
        ParameterError: The file is missing or is not a uavland trajectory (field: the path).
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError(str(p), "no such file (expected a trajectory .npz)")
    try:
        trajectory = Trajectory.load(p)
    except ParameterError:
        raise  # names the file and what is wrong with it
    except Exception as exc:  # any unreadable file: numpy raises OSError, ValueError, ...
        raise ParameterError(
            str(p), f"is not a uavland trajectory (.npz of Trajectory.save): {exc}"
        ) from exc
    if trajectory.q.ndim != 2 or trajectory.q.shape[1] < 7 or len(trajectory) == 0:
        raise ParameterError(
            str(p), f"is not a uavland trajectory: q has shape {trajectory.q.shape}"
        )
    return trajectory


def vehicle_from_meta(meta: dict[str, Any]) -> Vehicle:
    """Rebuild the vehicle of a trajectory from its metadata (the paper's vehicles only).

    Uses ``meta["gear"]`` and ``meta["vehicle_params"]``; a vehicle loaded from another URDF
    (gear ``"custom"``) cannot be rebuilt, pass it to :class:`Replay` instead.

    Raises:
        ParameterError: The metadata does not describe a paper-style vehicle.
    """
    from uavland.vehicle.model import Vehicle
    from uavland.vehicle.params import GEARS, VehicleParams

    gear = meta.get("gear")
    if gear not in GEARS:
        raise ParameterError(
            "vehicle",
            f"the trajectory's vehicle {meta.get('vehicle')!r} (gear {gear!r}) cannot be rebuilt "
            "from its metadata; pass the Vehicle (allowed gears: 'adaptive', 'conventional')",
        )
    data = meta.get("vehicle_params")
    params = None if data is None else VehicleParams.from_dict(dict(data))
    return Vehicle.paper(gear=gear, params=params)


def terrain_from_meta(meta: dict[str, Any]) -> Terrain | None:
    """Rebuild the terrain of a trajectory from ``meta["terrain_spec"]``, or None.

    A terrain without a spec (or whose heightfield file is gone) gives None, with a warning
    when there was a spec: the replay then draws no ground.
    """
    from uavland.terrain import parse_terrain

    spec = meta.get("terrain_spec")
    if not spec:
        return None
    try:
        return parse_terrain(str(spec))
    except TerrainError as exc:
        warnings.warn(f"terrain not drawn: {exc}", stacklevel=2)
        return None


def full_configurations(trajectory: Trajectory, vehicle: Vehicle) -> NDArray[np.float64]:
    """The full vehicle's configurations at the trajectory's samples, shape (n, vehicle.nq).

    A locked run (``meta["locked"]``) logs the q of a reduced model without the motor joints;
    their fixed angles are ``meta["joint_targets"]``. The joints of the logged q are mapped to
    the full model by name (``meta["joint_names"]``, Pinocchio order).

    Raises:
        ParameterError: The trajectory's joints do not fit the vehicle.
    """
    model = vehicle.model
    q_log = np.asarray(trajectory.q, dtype=float)
    n, nq_log = q_log.shape
    meta = trajectory.meta
    template = vehicle.nominal_configuration()
    targets = meta.get("joint_targets")
    if targets is not None and len(targets) == model.nq - 7:
        template[7:] = np.asarray(targets, dtype=float)
    names = meta.get("joint_names")
    if names is None:
        names = list(model.names[2:]) if nq_log == model.nq else []
    q = np.tile(template, (n, 1))
    q[:, :7] = q_log[:, :7]
    idx = 7
    for name in names:
        jid = int(model.getJointId(str(name)))
        if jid >= model.njoints:
            raise ParameterError("trajectory", f"joint {name!r} is not in vehicle {vehicle.name!r}")
        joint = model.joints[jid]
        if idx + joint.nq > nq_log:
            break
        q[:, joint.idx_q : joint.idx_q + joint.nq] = q_log[:, idx : idx + joint.nq]
        idx += joint.nq
    if idx != nq_log:
        raise ParameterError(
            "trajectory",
            f"its q has {nq_log} coordinates but its joints {list(names)} map {idx} of them onto "
            f"vehicle {vehicle.name!r} (nq = {model.nq})",
        )
    return q


# --------------------------------------------------------------------------------------------
# Terrain geometry
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class TerrainPart:
    """One static piece of drawn ground.

    Attributes:
        name: Name of its Meshcat node under ``terrain/``.
        transform: Placement in the world, 4 x 4 homogeneous [m].
        box: Side lengths (x, y, z) of a box centred on the placement [m], or None.
        vertices: Vertices of a triangle mesh in the placement's frame, (n, 3) [m], or None.
        faces: Vertex indices of its triangles, (m, 3).
        normals: Unit normals at the vertices, (n, 3).
    """

    name: str
    transform: NDArray[np.float64]
    box: NDArray[np.float64] | None = None
    vertices: NDArray[np.float64] | None = None
    faces: NDArray[np.int64] | None = None
    normals: NDArray[np.float64] | None = None


def _placement(
    rotation: ArrayLike = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    translation: ArrayLike = (0.0, 0.0, 0.0),
) -> NDArray[np.float64]:
    out = np.eye(4)
    out[:3, :3] = np.asarray(rotation, dtype=float)
    out[:3, 3] = np.asarray(translation, dtype=float)
    return out


def _yaw(direction_deg: float) -> NDArray[np.float64]:
    c, s = math.cos(math.radians(direction_deg)), math.sin(math.radians(direction_deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _grid_mesh(
    terrain: Terrain, xs: NDArray[np.float64], ys: NDArray[np.float64], z: NDArray[np.float64]
) -> TerrainPart:
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    vertices = np.column_stack([gx.ravel(), gy.ravel(), z.ravel()])
    normals = terrain.normal(gx, gy).reshape(-1, 3)
    nx, ny = xs.size, ys.size
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
    a = (i * ny + j).ravel()
    b, c, d = a + ny, a + ny + 1, a + 1
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return TerrainPart("surface", np.eye(4), vertices=vertices, faces=faces, normals=normals)


def _subsample(axis: NDArray[np.float64], most: int) -> NDArray[np.float64]:
    if axis.size <= most:
        return axis
    index = np.unique(np.linspace(0, axis.size - 1, most).round().astype(int))
    return axis[index]


def terrain_parts(
    terrain: Terrain,
    center_xy: tuple[float, float] = (0.0, 0.0),
    half_size: float = 2.0,
    thickness: float = TERRAIN_THICKNESS_M,
) -> list[TerrainPart]:
    """The ground drawn for a terrain over a square region.

    Flat ground is a slab, a step two slabs (their top faces at the two treads' heights,
    their edge on the step's edge), a slope a tilted slab whose top face lies in the plane; a
    heightfield is a triangle mesh of its grid nodes (at most :data:`MESH_MAX_NODES` per axis),
    any other terrain (e.g. a :class:`~uavland.terrain.Compound`) a mesh sampling its height
    over the region. Mesh normals are the terrain's own.

    Args:
        terrain: The terrain.
        center_xy: Centre of the region [m].
        half_size: Half the side of the square region [m], > 0.
        thickness: Thickness of the slabs below the surface [m], > 0.
    """
    from uavland.terrain import Flat, Heightfield, Slope, Step

    if not (math.isfinite(half_size) and half_size > 0.0):
        raise ParameterError("half_size", f"must be > 0 [m], got {half_size!r}")
    if not (math.isfinite(thickness) and thickness > 0.0):
        raise ParameterError("thickness", f"must be > 0 [m], got {thickness!r}")
    cx, cy = (float(v) for v in center_xy)
    a, t = float(half_size), float(thickness)
    if isinstance(terrain, Flat):
        top = terrain.base_height
        return [
            TerrainPart(
                "ground",
                _placement(translation=(cx, cy, top - 0.5 * t)),
                box=np.array([2 * a, 2 * a, t]),
            )
        ]
    if isinstance(terrain, Step):
        ux, uy = terrain.direction
        rot = _yaw(terrain.direction_deg)
        s_c = cx * ux + cy * uy - terrain.edge  # signed distance of the centre from the edge
        # The centre's foot on the edge line, and the unit vector u along which s grows.
        foot = np.array([cx - s_c * ux, cy - s_c * uy])
        u = np.array([ux, uy])
        low, high = terrain.base_height, terrain.base_height + terrain.step_height
        bottom = min(low, high) - t
        parts = []
        for name, lo, hi, top in (
            ("lower", s_c - a, min(0.0, s_c + a), low),
            ("upper", max(0.0, s_c - a), s_c + a, high),
        ):
            if hi <= lo:
                continue
            xy = foot + 0.5 * (lo + hi) * u
            parts.append(
                TerrainPart(
                    f"tread_{name}",
                    _placement(rot, (xy[0], xy[1], 0.5 * (top + bottom))),
                    box=np.array([hi - lo, 2 * a, top - bottom]),
                )
            )
        return parts
    if isinstance(terrain, Slope):
        ux, uy = terrain.direction
        ang = math.radians(terrain.angle_deg)
        along = np.array([math.cos(ang) * ux, math.cos(ang) * uy, math.sin(ang)])
        side = np.array([-uy, ux, 0.0])
        normal = np.cross(along, side)
        surface = np.array([cx, cy, float(terrain.height(cx, cy))])
        return [
            TerrainPart(
                "plane",
                _placement(np.column_stack([along, side, normal]), surface - 0.5 * t * normal),
                box=np.array([2 * a / math.cos(ang), 2 * a, t]),
            )
        ]
    if isinstance(terrain, Heightfield):
        xs = _subsample(np.asarray(terrain.x, dtype=float), MESH_MAX_NODES)
        ys = _subsample(np.asarray(terrain.y, dtype=float), MESH_MAX_NODES)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        return [_grid_mesh(terrain, xs, ys, terrain.height(gx, gy))]
    xs = np.linspace(cx - a, cx + a, MESH_MAX_NODES)
    ys = np.linspace(cy - a, cy + a, MESH_MAX_NODES)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return [_grid_mesh(terrain, xs, ys, terrain.height(gx, gy))]


# --------------------------------------------------------------------------------------------
# An offline Meshcat window: the scene tree of meshcat's server, and its static HTML
# --------------------------------------------------------------------------------------------


class _Node:
    __slots__ = ("children", "object", "properties", "transform")

    def __init__(self) -> None:
        self.children: dict[str, _Node] = {}
        self.object: bytes | None = None
        self.properties: list[bytes] = []
        self.transform: bytes | None = None

    def find(self, path: list[str]) -> _Node:
        node = self
        for name in path:
            node = node.children.setdefault(name, _Node())
        return node

    def walk(self) -> Iterator[_Node]:
        yield self
        for child in self.children.values():
            yield from child.walk()


_HTML = """<!DOCTYPE html>
<html>
  <head><meta charset="utf-8"><title>{title}</title></head>
  <body>
    <div id="meshcat-pane"></div>
{overlay}
    <script>
{bundle}
    </script>
    <script>
      var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
      function uavlandCommand(b64) {{
        var raw = atob(b64), bytes = new Uint8Array(raw.length);
        for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
        viewer.handle_command_bytearray(bytes);
      }}
{commands}
    </script>
{script}
    <style>
      body {{ margin: 0; }}
      #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
    </style>
  </body>
</html>
"""

#: The readout and the slider over the viewer (the offline page only).
_OVERLAY_HTML = """    <div id="uavland-readout">
      <div id="uavland-time">t = 0.000 s</div>
      <div id="uavland-speed">playback 1x</div>
      <div id="uavland-stability"><span id="uavland-swatch" class="uavland-swatch"></span>
        stability distance <span id="uavland-d">n/a</span></div>
      <div id="uavland-contacts"></div>
      <div id="uavland-legend"></div>
    </div>
    <div id="uavland-bar">
      <button id="uavland-play" type="button" title="play / pause">pause</button>
      <input id="uavland-slider" type="range" min="0" max="1" step="any" value="0"
             aria-label="simulated time [s]">
    </div>
    <script id="uavland-data" type="application/json">{data}</script>
    <style>
      #uavland-readout {{ position: absolute; left: 1vmin; top: 1vmin; z-index: 10;
        font: calc(7px + 1vmin)/1.45 monospace; color: #fff;
        background: rgba(0, 0, 0, 0.55); padding: 0.4em 0.7em; border-radius: 4px;
        pointer-events: none; }}
      #uavland-legend {{ font-size: 80%; margin-top: 0.3em; }}
      @media (max-height: 420px) {{ #uavland-legend {{ display: none; }} }}
      .uavland-swatch {{ display: inline-block; width: 0.9em; height: 0.9em;
        vertical-align: -0.1em; border: 1px solid #fff; }}
      #uavland-bar {{ position: absolute; left: 10px; right: 10px; bottom: 10px; z-index: 10;
        display: flex; gap: 8px; align-items: center; }}
      #uavland-slider {{ flex: 1; }}
      body.uavland-video #uavland-bar, body.uavland-video .dg.main {{ display: none; }}
    </style>
"""

#: The readout's script: it follows the animation mixer's time, and offers hooks to seek
#: (``uavlandSeek(t)``, a URL fragment ``#t=0.17``) used by the slider, the tests and the
#: video renderer.
_OVERLAY_SCRIPT = """    <script>
(function () {
  var data = JSON.parse(document.getElementById("uavland-data").textContent);
  var anim = viewer.animator;
  var el = function (id) { return document.getElementById(id); };
  var slider = el("uavland-slider"), button = el("uavland-play");
  var dragging = false;
  slider.max = String(data.duration);
  function clipTime() {
    var t = 0;
    anim.actions.forEach(function (a) { t = Math.max(t, a.time); });
    return t;
  }
  function elapsed() { return Math.min(data.duration, clipTime() * data.speed); }
  function interp(xs, ys, x) {
    if (!xs.length) return NaN;
    if (x <= xs[0]) return ys[0];
    var n = xs.length;
    if (x >= xs[n - 1]) return ys[n - 1];
    var lo = 0, hi = n - 1;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (xs[mid] <= x) lo = mid; else hi = mid; }
    var w = (x - xs[lo]) / (xs[hi] - xs[lo]);
    return ys[lo] + w * (ys[hi] - ys[lo]);
  }
  function colour(d) {
    if (d === null || isNaN(d)) return data.undefined_rgb;
    var s = Math.max(0, Math.min(1, d / data.d_ref)), c = data.colors, out = [];
    for (var i = 0; i < 3; i++) {
      out.push(s < 0.5 ? c[0][i] + (c[1][i] - c[0][i]) * 2 * s
                       : c[1][i] + (c[2][i] - c[1][i]) * (2 * s - 1));
    }
    return out;
  }
  function css(rgb) {
    return "rgb(" + rgb.map(function (v) { return Math.round(255 * v); }).join(",") + ")";
  }
  function contacts(te) {
    for (var i = 0; i < data.support.length; i++) {
      var s = data.support[i];
      if (te >= s[0] && te < s[1]) return s[2];
    }
    return 0;
  }
  function show(te) {
    el("uavland-time").textContent = "t = " + (data.t0 + te).toFixed(3) + " s";
    var s = data.speed * anim.mixer.timeScale;
    var how = s === 1 ? " (real time)" : (s < 1 ? " (slow motion)" : " (fast)");
    el("uavland-speed").textContent = "playback " + +s.toPrecision(3) + "x" + how;
    if (data.stability) {
      var d = data.d.length && data.d[0] !== null ? interp(data.keys, data.d, te) : NaN;
      el("uavland-d").textContent = isNaN(d) ? "n/a" : (d >= 0 ? "+" : "") + d.toFixed(3) + " m";
      el("uavland-swatch").style.background = css(colour(d));
      el("uavland-contacts").textContent =
        "footpads in contact: " + contacts(te) + " of " + data.n_footpads;
    }
    if (!dragging) slider.value = String(te);
  }
  function seek(te) {
    te = Math.max(0, Math.min(data.duration, te));
    anim.actions.forEach(function (a) {
      a.time = Math.min(a._clip.duration, te / data.speed);
    });
    anim.mixer.update(0);
    anim.display_progress(te / data.speed);
    viewer.set_dirty();
    show(te);
    return te;
  }
  // Hold the last frame at the end (Meshcat's own loop goes back to the first).
  anim.update = function () {
    if (!this.playing) return;
    this.mixer.update(this.clock.getDelta());
    this.viewer.set_dirty();
    this.display_progress(clipTime());
    if (this.actions.every(function (a) { return a.paused || !a.enabled; })) this.pause();
  };
  function play(te) {
    if (te >= data.duration) te = 0;
    anim.actions.forEach(function (a) {
      a.enabled = true;
      a.time = Math.min(a._clip.duration, te / data.speed);
      a.paused = a.time >= a._clip.duration;
    });
    anim.mixer.update(0);
    anim.play();
  }
  button.addEventListener("click", function () {
    if (anim.playing) anim.pause(); else play(elapsed());
  });
  slider.addEventListener("input", function () {
    dragging = true;
    anim.pause();
    seek(parseFloat(slider.value));
  });
  slider.addEventListener("change", function () { dragging = false; });
  function frame() {
    show(elapsed());
    button.textContent = anim.playing ? "pause" : "play";
    requestAnimationFrame(frame);
  }
  function rendered() {
    return new Promise(function (resolve) {
      requestAnimationFrame(function () { requestAnimationFrame(function () { resolve(true); }); });
    });
  }
  el("uavland-legend").innerHTML = data.legend;
  // Hooks: seek to a simulated time since the first sample [s] (pauses; resolves once the
  // frame is drawn), and hide the controls for a video.
  window.uavlandSeek = function (te) { anim.pause(); seek(te); return rendered(); };
  window.uavlandVideoMode = function () {
    document.body.classList.add("uavland-video");
    return rendered();
  };
  window.uavlandData = data;
  var match = /(?:^#|&)t=([0-9.eE+-]+)/.exec(window.location.hash);
  if (match) { anim.pause(); seek(parseFloat(match[1])); }
  if (/(?:^#|&)video(?:&|$)/.test(window.location.hash)) {
    document.body.classList.add("uavland-video");
  }
  window.uavlandReady = rendered();
  requestAnimationFrame(frame);
})();
    </script>"""


class SceneRecorder:
    """A stand-in for Meshcat's ``ViewerWindow`` that needs no server.

    ``meshcat.Visualizer(window=SceneRecorder())`` sends its commands here; the recorder keeps
    the scene tree as Meshcat's server does and :meth:`get_scene` (what
    ``Visualizer.static_html()`` calls) writes the same kind of self-contained page: Meshcat's
    JavaScript bundle and the msgpack-encoded commands inlined. The commands are decoded and
    handled synchronously, in order (objects before their transforms, the animation last).

    Args:
        title: The page's title.
        overlay: The readout of a :class:`Replay` (its :meth:`Replay.overlay_data`), drawn
            over the viewer with a time slider; None for the viewer alone.
    """

    def __init__(self, title: str = "uavland replay", overlay: dict[str, Any] | None = None):
        """Start with an empty scene."""
        self.title = title
        self.overlay = overlay
        self.web_url: str | None = None
        self._tree = _Node()
        self._animation: bytes | None = None

    def send(self, command: Any) -> None:
        """Record a Meshcat command (``set_object``, ``set_transform``, ...)."""
        import umsgpack

        data = command.lower()
        packed = umsgpack.packb(data)
        kind = data["type"]
        path = [p for p in str(data.get("path", "")).split("/") if p]
        if kind == "set_animation":
            self._animation = packed
        elif kind == "delete":
            if not path:
                self._tree = _Node()
            else:
                self._tree.find(path[:-1]).children.pop(path[-1], None)
        elif kind == "set_object":
            node = self._tree.find(path)
            node.object = packed
            node.properties = []
        elif kind == "set_transform":
            self._tree.find(path).transform = packed
        elif kind == "set_property":
            self._tree.find(path).properties.append(packed)
        else:
            raise ParameterError("command", f"unsupported Meshcat command {kind!r}")

    def commands(self) -> list[bytes]:
        """The recorded commands in the order the page replays them."""
        out: list[bytes] = []
        for node in self._tree.walk():
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
        if self._animation is not None:
            out.append(self._animation)
        return out

    def get_scene(self) -> str:
        """The self-contained HTML page of the scene (``Visualizer.static_html``)."""
        meshcat = import_meshcat()
        bundle_path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
        bundle = bundle_path.read_text(encoding="utf-8")
        lines = [
            f'      uavlandCommand("{base64.b64encode(c).decode("ascii")}");'
            for c in self.commands()
        ]
        overlay = script = ""
        if self.overlay is not None:
            # JSON inside <script>: "</" would end the element, so it is escaped.
            data = json.dumps(self.overlay, separators=(",", ":")).replace("</", "<\\/")
            overlay = _OVERLAY_HTML.format(data=data)
            script = _OVERLAY_SCRIPT
        return _HTML.format(
            title=html.escape(self.title),
            overlay=overlay,
            bundle=bundle,
            commands="\n".join(lines),
            script=script,
        )

    def close(self) -> None:
        """Nothing to close (no server)."""


# --------------------------------------------------------------------------------------------
# Keyframes
# --------------------------------------------------------------------------------------------


def _slerp(
    qa: NDArray[np.float64], qb: NDArray[np.float64], w: NDArray[np.float64]
) -> NDArray[np.float64]:
    """three.js's quaternion interpolation: the shortest arc, (..., 4) with weights (..., 1)."""
    dot = np.sum(qa * qb, axis=-1, keepdims=True)
    qb = np.where(dot < 0.0, -qb, qb)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    s = np.sin(theta)
    tiny = s < 1e-9  # nearly equal: linear interpolation is exact to rounding
    safe = np.where(tiny, 1.0, s)
    wa = np.where(tiny, 1.0 - w, np.sin((1.0 - w) * theta) / safe)
    wb = np.where(tiny, w, np.sin(w * theta) / safe)
    q = wa * qa + wb * qb
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def interpolation_errors(
    times: NDArray[np.float64],
    keys: NDArray[np.int64],
    linear: Sequence[NDArray[np.float64]] = (),
    rotations: Sequence[tuple[NDArray[np.float64], NDArray[np.float64] | float]] = (),
) -> NDArray[np.float64]:
    """Largest distance, at each sample, between the interpolated and the logged values [m].

    The viewer interpolates between keyframes as three.js does: linearly for positions and
    lengths, along the shortest arc for quaternions.

    Args:
        times: Sample times, increasing (m,) [s].
        keys: Indices of the keyframes among the samples, increasing, first and last included.
        linear: Arrays (m, k, dim) of points or lengths [m], interpolated linearly.
        rotations: ``(quaternions, lever)``: quaternions (m, k, 4) (x, y, z, w) and the lever
            arm [m] (scalar or (m, k)) that turns an angle error [rad] into a distance [m].

    Returns:
        The error at each sample (m,) [m]; 0 at the keyframes.
    """
    m = times.size
    error = np.zeros(m)
    if keys.size < 2:
        return error
    j = np.clip(np.searchsorted(keys, np.arange(m), side="right") - 1, 0, keys.size - 2)
    a, b = keys[j], keys[j + 1]
    span = times[b] - times[a]
    w = np.where(span > 0.0, (times - times[a]) / np.where(span > 0.0, span, 1.0), 0.0)
    w3 = w[:, None, None]
    for values in linear:
        between = (1.0 - w3) * values[a] + w3 * values[b]
        error = np.maximum(error, np.linalg.norm(between - values, axis=-1).max(axis=1))
    for quat, lever in rotations:
        between = _slerp(quat[a], quat[b], w3)
        cos_half = np.clip(np.abs(np.sum(between * quat, axis=-1)), 0.0, 1.0)
        angle = 2.0 * np.arccos(cos_half)
        error = np.maximum(error, (angle * np.asarray(lever)).max(axis=1))
    return error


def select_keyframes(
    times: ArrayLike,
    step: float,
    tolerance: float,
    linear: Sequence[NDArray[np.float64]] = (),
    rotations: Sequence[tuple[NDArray[np.float64], NDArray[np.float64] | float]] = (),
) -> NDArray[np.int64]:
    """Keyframes at a display rate, plus the samples that keep the interpolation within tolerance.

    Starts from the first and last samples and one sample per ``step`` (the display rate), then
    adds, in each interval between keyframes where some sample is further than ``tolerance``
    from its interpolated value (:func:`interpolation_errors`), its worst sample, until none
    is.

    Args:
        times: Sample times, increasing (m,) [s].
        step: Time between display frames [s] (0: no display-rate keyframes).
        tolerance: Largest error allowed [m]; 0 keeps every sample.
        linear: As :func:`interpolation_errors`.
        rotations: As :func:`interpolation_errors`.

    Returns:
        Indices of the keyframes among the samples, increasing.
    """
    t = np.asarray(times, dtype=float)
    m = t.size
    if m <= 2 or tolerance <= 0.0:
        return np.arange(m)
    chosen = np.zeros(m, dtype=bool)
    chosen[[0, m - 1]] = True
    if step > 0.0:
        grid = np.arange(t[0], t[-1], step)
        chosen[np.clip(np.searchsorted(t, grid), 0, m - 1)] = True
    while True:
        keys = np.flatnonzero(chosen)
        error = interpolation_errors(t, keys, linear, rotations)
        bad = error > tolerance
        if not bad.any():
            return keys
        interval = np.searchsorted(keys, np.arange(m), side="right") - 1
        order = np.lexsort((-error, interval))  # by interval, worst first
        first = np.r_[True, interval[order][1:] != interval[order][:-1]]
        worst = order[first]
        chosen[worst[bad[worst]]] = True


# --------------------------------------------------------------------------------------------
# The replay
# --------------------------------------------------------------------------------------------


def _node_name(name: str) -> str:
    """A Meshcat path element ('/' separates elements)."""
    return name.replace("/", "_") or "_"


def _rgba_to_hex(rgba: ArrayLike) -> tuple[int, float]:
    r, g, b, a = (float(x) for x in np.clip(np.asarray(rgba, dtype=float), 0.0, 1.0))
    return (round(r * 255) << 16) | (round(g * 255) << 8) | round(b * 255), a


def _rgb_to_hex(rgb: ArrayLike) -> int:
    return _rgba_to_hex([*np.asarray(rgb, dtype=float)[:3], 1.0])[0]


#: Rotation taking three.js's cylinder axis (y) to Pinocchio's (z): +90 deg about x.
_Y_TO_Z = _placement(((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0)))


def _quaternions_continuous(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """Flip signs along axis 0 so consecutive quaternions are in the same hemisphere."""
    out = quat.copy()
    for i in range(1, out.shape[0]):
        flip = np.sum(out[i] * out[i - 1], axis=-1) < 0.0
        out[i][flip] *= -1.0
    return out


def _rotation_y_to(direction: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quaternions (x, y, z, w) of the shortest rotations taking +y to unit ``direction``."""
    dx, dy, dz = direction[..., 0], direction[..., 1], direction[..., 2]
    quat = np.stack([dz, np.zeros_like(dy), -dx, 1.0 + dy], axis=-1)
    norm = np.linalg.norm(quat, axis=-1, keepdims=True)
    # Pointing down (dy = -1): half a turn about x.
    opposite = norm[..., 0] < 1e-9
    quat[opposite] = (1.0, 0.0, 0.0, 0.0)
    norm[opposite] = 1.0
    return quat / norm


def _matrix_quaternions(rotations: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quaternions (x, y, z, w) of rotation matrices (..., 3, 3), as Pinocchio's ``coeffs``."""
    from scipy.spatial.transform import Rotation

    shape = rotations.shape[:-2]
    quat = Rotation.from_matrix(rotations.reshape(-1, 3, 3)).as_quat()
    return np.asarray(quat, dtype=float).reshape(*shape, 4)


def _float32(values: ArrayLike) -> Any:
    import umsgpack

    array = np.ascontiguousarray(np.asarray(values, dtype=np.float32).ravel())
    return umsgpack.Ext(_FLOAT32_EXT, array.tobytes())


class _Track:
    """An animation track in three.js's ``KeyframeTrack`` JSON: times and flat values.

    Meshcat's own track writes one ``{time, value}`` map per key in float64; three.js reads
    ``times`` and ``values`` arrays as well, and keeps them as float32: so they are packed as
    float32 arrays (a quarter of the size, nothing lost). Booleans stay a list (three.js keeps
    them as JavaScript booleans, which ``visible`` needs).
    """

    __slots__ = ("jstype", "name", "times", "values")

    def __init__(self, name: str, jstype: str, times: ArrayLike, values: ArrayLike) -> None:
        self.name = name
        self.jstype = jstype
        self.times = np.asarray(times, dtype=float)
        self.values = np.asarray(values)

    def lower(self) -> dict[str, Any]:
        values: Any
        if self.jstype == "bool":
            values = [bool(v) for v in self.values.ravel()]
        else:
            values = _float32(self.values)
        return {
            "name": self.name,
            "type": self.jstype,
            "times": _float32(self.times),
            "values": values,
        }


def _deterministic_uuid(path: str) -> str:
    """A fixed UUID for a scene object that a track names (the same in every page)."""
    return str(uuid.uuid5(uuid.NAMESPACE_URL, f"uavland:{path}"))


@dataclass(frozen=True, slots=True)
class SupportPolygon:
    """One drawn support polygon: the hull of the soles in contact over a stretch of samples.

    Attributes:
        start: Index of its first sample among the replay's candidate samples.
        stop: Index after its last one (the next polygon's start, or the number of samples).
        footpads: Indices of the footpads in contact.
        hull: The convex hull of their soles in the xy plane, counter-clockwise, (n, 2) [m].
        pieces: The hull laid on the ground: flat convex pieces (a step's two treads cut at
            its edge; one piece otherwise), each (k, 3) [m], :data:`GROUND_LIFT_M` above it.
    """

    start: int
    stop: int
    footpads: tuple[int, ...]
    hull: NDArray[np.float64]
    pieces: tuple[NDArray[np.float64], ...]


def _clip_half_plane(
    polygon: NDArray[np.float64], normal: NDArray[np.float64], offset: float
) -> NDArray[np.float64]:
    """The part of a convex polygon (n, 2) where ``xy . normal <= offset`` (Sutherland-Hodgman)."""
    out: list[NDArray[np.float64]] = []
    n = len(polygon)
    for i in range(n):
        a, b = polygon[i], polygon[(i + 1) % n]
        sa, sb = float(a @ normal) - offset, float(b @ normal) - offset
        if sa <= 0.0:
            out.append(a)
        if (sa < 0.0 < sb) or (sb < 0.0 < sa):
            out.append(a + (b - a) * (sa / (sa - sb)))
    return np.array(out).reshape(-1, 2)


class Replay:
    """A recorded trajectory as a Meshcat scene and animation.

    Args:
        trajectory: The recorded run.
        vehicle: Its vehicle; default rebuilt from the metadata (:func:`vehicle_from_meta`;
            required for a vehicle loaded from another URDF).
        terrain: Its terrain; default rebuilt from ``meta["terrain_spec"]``
            (:func:`terrain_from_meta`); no ground is drawn when there is none.
        forces: Draw the contact-force arrows.
        stability: Draw the stability criterion: the support polygon, the centre of mass and
            its ground projection, the stability distance (readout and colour).
        force_scale: Arrow length per newton [m/N]; default the longest arrow is
            :data:`DEFAULT_LONGEST_ARROW_M`.
        stride: Consider every ``stride``-th logged sample (the last one always) for the
            keyframes; 1 considers every sample.
        speed: Playback speed, 1 for real time, 0.1 for ten times slower (the viewer's
            ``timeScale`` control changes it too).
        fps: Display rate [frames per second of playback]: one keyframe per frame at least.
        tolerance: Largest distance between any animated point and its logged position
            between keyframes [m] (:func:`select_keyframes`); 0 makes every considered sample
            a keyframe.
        title: The HTML page's title.

    Raises:
        ParameterError: An argument is out of range, or the trajectory does not fit the
            vehicle.
        ModelError: The vehicle has no URDF text to take its visual model from.
    """

    def __init__(
        self,
        trajectory: Trajectory,
        vehicle: Vehicle | None = None,
        terrain: Terrain | None = None,
        *,
        forces: bool = True,
        stability: bool = True,
        force_scale: float | None = None,
        stride: int = 1,
        speed: float = 1.0,
        fps: float = DEFAULT_FPS,
        tolerance: float = DEFAULT_TOLERANCE_M,
        title: str | None = None,
    ) -> None:
        """Prepare the replay (see the class docstring)."""
        if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
            raise ParameterError("stride", f"must be an integer >= 1, got {stride!r}")
        for name, value, allow_zero, unit in (
            ("speed", speed, False, ""),
            ("fps", fps, False, " [1/s]"),
            ("tolerance", tolerance, True, " [m]"),
        ):
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            ok = ok and math.isfinite(value) and (value >= 0.0 if allow_zero else value > 0.0)
            if not ok:
                bound = ">= 0" if allow_zero else "> 0"
                raise ParameterError(name, f"must be {bound}{unit}, got {value!r}")
        if force_scale is not None and not (
            isinstance(force_scale, (int, float)) and math.isfinite(force_scale) and force_scale > 0
        ):
            raise ParameterError("force_scale", f"must be > 0 [m/N] or None, got {force_scale!r}")
        if len(trajectory) == 0:
            raise ParameterError("trajectory", "has no samples")
        self.trajectory = trajectory
        self.vehicle = vehicle if vehicle is not None else vehicle_from_meta(trajectory.meta)
        self.terrain = terrain if terrain is not None else terrain_from_meta(trajectory.meta)
        self.forces = bool(forces)
        self.stability = bool(stability)
        self.speed = float(speed)
        #: Display rate [frames per second of playback].
        self.fps = float(fps)
        #: Largest interpolation error of the animation [m].
        self.tolerance = float(tolerance)
        self.stride = stride
        n = len(trajectory)
        nf = trajectory.contact.shape[1]
        if (self.forces or self.stability) and nf != self.vehicle.n_footpads:
            raise ParameterError(
                "trajectory",
                f"logs {nf} footpads but vehicle {self.vehicle.name!r} has "
                f"{self.vehicle.n_footpads}",
            )
        self.force_scale = force_scale
        self.title = title or (
            f"uavland replay: {self.vehicle.name} ({self.vehicle.gear} gear), "
            f"{trajectory.meta.get('terrain', 'no terrain')}"
        )
        self.visual_model = self._build_visual_model()
        self._viewer: Any = None
        self._server: subprocess.Popen[bytes] | None = None

        candidates = np.arange(0, n, stride)
        if candidates[-1] != n - 1:
            candidates = np.append(candidates, n - 1)
        candidates.setflags(write=False)
        #: Indices of the samples considered for keyframes (every ``stride``-th, the last).
        self.candidate_index = candidates
        t_all = np.asarray(trajectory.time, dtype=float)
        self._t = t_all[candidates]
        q = full_configurations(trajectory, self.vehicle)[candidates]
        self._placements = self._forward_kinematics(q)
        self._soles, self._force = self._contact_at(candidates)
        self._scale = self._arrow_scale(self._force)
        self._com = np.asarray(trajectory.com, dtype=float)[candidates]
        self._ground = self._ground_height(self._com[:, 0], self._com[:, 1])
        self._d = self._stability_distances(candidates)
        finite = self._d[np.isfinite(self._d)]
        #: The stability distance shown green: the run's largest [m].
        self.stability_reference = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
        keys = select_keyframes(
            self._t, self.speed / self.fps, self.tolerance, *self._error_channels()
        )
        self._keys = keys
        index = candidates[keys]
        index.setflags(write=False)
        #: Indices of the keyframes' samples in the trajectory.
        self.sample_index = index
        times = t_all[index]
        times.setflags(write=False)
        #: Times of the keyframes [s].
        self.times = times
        q_keys = q[keys]
        q_keys.setflags(write=False)
        #: Full-vehicle configurations at the keyframes, (n_frames, vehicle.nq).
        self.configurations = q_keys
        placements = self._placements[keys]
        placements.setflags(write=False)
        self._joint_placements = placements
        self._polygons: list[SupportPolygon] | None = None

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_file(cls, path: str | os.PathLike[str], **kwargs: Any) -> Replay:
        """A replay of a trajectory file (:func:`load_trajectory`); ``kwargs`` as the class.

        Raises:
            ParameterError: As the class, with the file's name in front of the message.
        """
        trajectory = load_trajectory(path)
        try:
            return cls(trajectory, **kwargs)
        except ParameterError as exc:
            raise ParameterError(str(Path(path)), str(exc)) from exc

    def _build_visual_model(self) -> pin.GeometryModel:
        text = self.vehicle.urdf_text
        if not text:
            raise ModelError(
                f"vehicle {self.vehicle.name!r} has no URDF text: its visual model comes from it"
            )
        try:
            # package:// meshes are looked for in the vehicle's package_dirs (then on
            # ROS_PACKAGE_PATH, as Pinocchio always does)
            return pin.buildGeomFromUrdfString(
                self.vehicle.model,
                text,
                pin.GeometryType.VISUAL,
                package_dirs=list(getattr(self.vehicle, "package_dirs", ())),
            )
        except (RuntimeError, ValueError) as exc:
            raise ModelError(
                f"Pinocchio cannot build the visual model of {self.vehicle.name!r}: {exc}"
            ) from exc

    def _forward_kinematics(self, configurations: NDArray[np.float64]) -> NDArray[np.float64]:
        model = self.vehicle.model
        data = model.createData()
        out = np.empty((len(configurations), model.njoints, 4, 4))
        for k, q in enumerate(configurations):
            pin.forwardKinematics(model, data, q)
            for j in range(model.njoints):
                out[k, j] = data.oMi[j].homogeneous
        return out

    def _contact_at(
        self, index: NDArray[np.int64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        tr = self.trajectory
        nf = tr.contact.shape[1]
        if nf != self.vehicle.n_footpads:
            return np.zeros((index.size, 0, 3)), np.zeros((index.size, 0, 3))
        normals = np.asarray(tr.contact_normal, dtype=float)[index]
        length = np.linalg.norm(normals, axis=-1, keepdims=True)
        up = np.zeros_like(normals)
        up[..., 2] = 1.0
        # Not in contact: the logged normal may be unset; the sole is then straight down.
        normals = np.where(length > 0.5, normals / np.where(length > 0.5, length, 1.0), up)
        radii = np.array([f.radius for f in self.vehicle.footpads])
        centres = np.asarray(tr.footpad_positions, dtype=float)[index]
        soles = centres - radii[None, :, None] * normals
        return soles, np.asarray(tr.contact_force, dtype=float)[index]

    def _arrow_scale(self, forces: NDArray[np.float64]) -> float:
        if self.force_scale is not None:
            return float(self.force_scale)
        peak = float(np.max(np.linalg.norm(forces, axis=-1), initial=0.0))
        return DEFAULT_LONGEST_ARROW_M / peak if peak > 0.0 else 0.0

    def _ground_height(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
        """Height of the ground under points [m]: the terrain's, or z = 0 without one."""
        if self.terrain is None:
            return np.zeros_like(x)
        return np.asarray(self.terrain.height(x, y), dtype=float) * np.ones_like(x)

    def _stability_distances(self, index: NDArray[np.int64]) -> NDArray[np.float64]:
        """The paper's stability distance d_min at the samples [m] (NaN where undefined)."""
        from uavland.stability import stability_history

        tr = self.trajectory
        feet = np.asarray(tr.footpad_positions, dtype=float)[index]
        if feet.shape[1] < 3:
            return np.full(index.size, np.nan)
        d = np.array(stability_history(tr.time[index], feet, self._com).d_min, dtype=float)
        return np.where(np.isfinite(d), d, np.nan)

    # ------------------------------------------------------------------ what is shown
    @property
    def n_frames(self) -> int:
        """Number of keyframes."""
        return int(self.sample_index.size)

    @property
    def keyframe_times(self) -> NDArray[np.float64]:
        """Keyframe times of the animation: simulated time since the first sample [s].

        The clips' ``fps`` is :attr:`speed`: three.js divides the keyframe times by it, so
        that the viewer plays them at ``speed`` times real time.
        """
        return self.times - self.times[0]

    @property
    def animated_joints(self) -> tuple[int, ...]:
        """Ids of the joints whose nodes are animated: the moving joints carrying geometry."""
        return tuple(sorted({int(g.parentJoint) for g in self.visual_model.geometryObjects} - {0}))

    def joint_path(self, joint_id: int) -> str:
        """Meshcat path of a joint's node."""
        return f"{ROOT_PATH}/vehicle/{_node_name(self.vehicle.model.names[joint_id])}"

    def geometry_path(self, geometry_id: int) -> str:
        """Meshcat path of a visual geometry's node (a child of its joint's)."""
        g = self.visual_model.geometryObjects[geometry_id]
        return f"{self.joint_path(int(g.parentJoint))}/{_node_name(g.name)}"

    def joint_placements(self) -> NDArray[np.float64]:
        """World placements ``oMi`` of every joint at the keyframes, (n, njoints, 4, 4).

        From :func:`pinocchio.forwardKinematics`; the array is read-only.
        """
        return self._joint_placements

    def geometry_placements(self) -> NDArray[np.float64]:
        """World placements ``oMg`` of the visual geometries at the keyframes, (n, ngeoms, 4, 4).

        Pinocchio's :func:`~pinocchio.updateGeometryPlacements`, which the animation
        reproduces as joint placement times the geometry's placement on its joint.
        """
        model, gmodel = self.vehicle.model, self.visual_model
        data, gdata = model.createData(), gmodel.createData()
        out = np.empty((self.n_frames, gmodel.ngeoms, 4, 4))
        for k, q in enumerate(self.configurations):
            pin.updateGeometryPlacements(model, data, gmodel, gdata, q)
            for g in range(gmodel.ngeoms):
                out[k, g] = gdata.oMg[g].homogeneous
        return out

    def contact_forces(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Soles and applied contact forces at the keyframes.

        Returns:
            ``(soles, forces)``, both (n, n_footpads, 3): the lowest point of each contact
            sphere along the terrain normal [m] and the contact force (normal + friction)
            on the footpad, world frame [N].
        """
        return self._soles[self._keys].copy(), self._force[self._keys].copy()

    def stability_distances(self) -> NDArray[np.float64]:
        """The stability distance d_min at the keyframes [m] (paper eq. 5, all footpads).

        :func:`uavland.stability.stability_history`, as ``uavland drop`` reports it; NaN
        where it is undefined (fewer than three footpads).
        """
        return self._d[self._keys].copy()

    @property
    def arrow_scale(self) -> float:
        """Length of the force arrows per newton [m/N]."""
        return self._scale

    def _arrows(
        self, index: NDArray[np.int64] | slice
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Arrow origins (n, nf, 3) [m], quaternions (n, nf, 4) and lengths (n, nf) [m]."""
        soles, forces = self._soles[index], self._force[index]
        magnitude = np.linalg.norm(forces, axis=-1)
        direction = np.where(
            magnitude[..., None] > 0.0,
            forces / np.where(magnitude > 0.0, magnitude, 1.0)[..., None],
            np.array([0.0, 0.0, 1.0]),
        )
        quat = _rotation_y_to(direction)
        for i in range(quat.shape[1]):
            quat[:, i] = _quaternions_continuous(quat[:, i])
        return soles, quat, magnitude * self._scale

    def _joint_quaternions(self, index: NDArray[np.int64] | slice) -> NDArray[np.float64]:
        joints = list(self.animated_joints)
        quat = _matrix_quaternions(self._placements[index][:, joints, :3, :3])
        for i in range(quat.shape[1]):
            quat[:, i] = _quaternions_continuous(quat[:, i])
        return quat

    def _lever(self) -> float:
        """Lever arm of the vehicle's rotations [m]: its footpads' reach from the base."""
        feet = np.asarray(self.trajectory.footpad_positions, dtype=float)[0]
        base = np.asarray(self.trajectory.q, dtype=float)[0, :3]
        reach = float(np.max(np.linalg.norm(feet - base, axis=-1), initial=0.0))
        return max(reach, MIN_LEVER_M)

    def _error_channels(
        self,
    ) -> tuple[
        list[NDArray[np.float64]], list[tuple[NDArray[np.float64], NDArray[np.float64] | float]]
    ]:
        """What the keyframes must reproduce within the tolerance, at the candidate samples."""
        joints = list(self.animated_joints)
        linear: list[NDArray[np.float64]] = [self._placements[:, joints][:, :, :3, 3]]
        rotations: list[tuple[NDArray[np.float64], NDArray[np.float64] | float]] = [
            (self._joint_quaternions(slice(None)), self._lever())
        ]
        if self.forces and self._soles.shape[1]:
            soles, quat, length = self._arrows(slice(None))
            linear += [soles, length[..., None]]
            rotations.append((quat, length))
        if self.stability:
            ground = np.column_stack([self._com[:, :2], self._ground])
            linear += [self._com[:, None, :], ground[:, None, :]]
            linear.append(np.nan_to_num(self._d, nan=0.0)[:, None, None])
        return linear, rotations

    def support_polygons(self) -> list[SupportPolygon]:
        """The support polygons drawn, in time order (:class:`SupportPolygon`).

        A polygon holds while the same footpads are in contact and their soles stay within
        the tolerance (at least :data:`SUPPORT_MIN_DRIFT_M`) of where they were at its
        start; its vertices are the convex hull of those soles, on the ground (the terrain's
        height under them, plus :data:`GROUND_LIFT_M`). One or two footpads in contact give a
        small quad around their soles (a point, or a strip).
        """
        if self._polygons is not None:
            return self._polygons
        if self._soles.shape[1] == 0:
            self._polygons = []
            return self._polygons
        active = np.asarray(self.trajectory.contact_active, dtype=bool)[self.candidate_index]
        drift = max(self.tolerance, SUPPORT_MIN_DRIFT_M)
        xy = self._soles[..., :2]
        polygons: list[SupportPolygon] = []
        start = 0
        m = active.shape[0]
        for i in range(1, m + 1):
            if i < m:
                same = bool(np.array_equal(active[i], active[start]))
                feet = active[start]
                moved = float(
                    np.max(np.linalg.norm(xy[i, feet] - xy[start, feet], axis=-1), initial=0.0)
                )
                if same and moved <= drift:
                    continue
            feet_index = tuple(int(f) for f in np.flatnonzero(active[start]))
            if feet_index:
                hull = self._support_hull(start, feet_index)
                pieces = self._drape(hull, float(self._soles[start, list(feet_index), 2].min()))
                polygons.append(SupportPolygon(start, i, feet_index, hull, pieces))
            start = i
        self._polygons = polygons
        return polygons

    def _support_hull(self, sample: int, feet: tuple[int, ...]) -> NDArray[np.float64]:
        from uavland.stability import convex_hull_ccw

        points = self._soles[sample, list(feet), :2]
        hull = convex_hull_ccw(points) if len(points) >= 3 else points
        if len(hull) < 3:
            # A point or a segment: the hull of small squares around them, so it shows.
            half = SUPPORT_POINT_HALF_WIDTH_M
            corners = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
            hull = convex_hull_ccw((points[:, None, :] + corners[None]).reshape(-1, 2))
        return hull

    def _drape(self, hull: NDArray[np.float64], soles_z: float) -> tuple[NDArray[np.float64], ...]:
        """A polygon of the xy plane laid on the ground, as flat or planar pieces (n, 3) [m]."""
        from uavland.terrain import Step

        def on_ground(piece: NDArray[np.float64], z: ArrayLike) -> NDArray[np.float64]:
            heights = np.broadcast_to(np.asarray(z, dtype=float), (len(piece),))
            return np.column_stack([piece, heights + GROUND_LIFT_M])

        terrain = self.terrain
        if terrain is None:  # the soles' plane, when there is no terrain to follow
            return (on_ground(hull, soles_z),)
        if isinstance(terrain, Step):
            # Cut at the edge, each tread's piece flat at its height (a fan over both would
            # run under the raised tread).
            u = np.array(terrain.direction, dtype=float)
            low = _clip_half_plane(hull, u, terrain.edge)
            high = _clip_half_plane(hull, -u, -terrain.edge)
            pieces = []
            for piece, z in (
                (low, terrain.base_height),
                (high, terrain.base_height + terrain.step_height),
            ):
                if len(piece) >= 3:
                    pieces.append(on_ground(piece, z))
            return tuple(pieces)
        return (on_ground(hull, self._ground_height(hull[:, 0], hull[:, 1])),)

    def view(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Centre of the run and camera position relative to it, world frame [m].

        The centre is that of the box bounding every joint and footpad over the run; the
        camera looks at it from :data:`CAMERA_AZIMUTH_DEG`, :data:`CAMERA_ELEVATION_DEG`, at
        the distance at which the box's bounding sphere fills Meshcat's vertical field of
        view (:data:`CAMERA_FOV_DEG`) times :data:`CAMERA_MARGIN`.
        """
        joints = self._placements[:, 1:, :3, 3].reshape(-1, 3)  # not the universe's
        feet = np.asarray(self.trajectory.footpad_positions, dtype=float)[self.candidate_index]
        points = np.concatenate([joints, feet.reshape(-1, 3)])
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre = 0.5 * (lo + hi)
        radii = [f.radius for f in self.vehicle.footpads]
        radius = 0.5 * float(np.linalg.norm(hi - lo)) + max(radii, default=0.0) + 0.05
        distance = CAMERA_MARGIN * radius / math.sin(math.radians(0.5 * CAMERA_FOV_DEG))
        az, el = math.radians(CAMERA_AZIMUTH_DEG), math.radians(CAMERA_ELEVATION_DEG)
        direction = np.array(
            [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]
        )
        return centre, distance * direction

    # ------------------------------------------------------------------ meshcat
    def _tracks(self) -> dict[str, list[_Track]]:
        """Per animated node path, its tracks (times: simulated seconds since the start)."""
        keys = self._keys
        times = self._t[keys] - self._t[0]
        tracks: dict[str, list[_Track]] = {}
        placements = self._joint_placements
        quat = self._joint_quaternions(keys)
        for i, j in enumerate(self.animated_joints):
            tracks[self.joint_path(j)] = [
                _Track(".position", "vector3", times, placements[:, j, :3, 3]),
                _Track(".quaternion", "quaternion", times, quat[:, i]),
            ]
        if self.forces and self._soles.shape[1]:
            soles, arrow_quat, length = self._arrows(keys)
            shown = length > 0.0
            sizes = np.where(
                shown[..., None],
                np.stack([np.ones_like(length), length, np.ones_like(length)], axis=-1),
                _HIDDEN_SCALE,
            )
            for i, footpad in enumerate(self.vehicle.footpads):
                tracks[f"{ROOT_PATH}/forces/{_node_name(footpad.name)}"] = [
                    _Track(".position", "vector3", times, soles[:, i]),
                    _Track(".quaternion", "quaternion", times, arrow_quat[:, i]),
                    _Track(".scale", "vector3", times, sizes[:, i]),
                ]
        if self.stability:
            com = self._com[keys]
            ground = np.column_stack([com[:, :2], self._ground[keys] + GROUND_LIFT_M])
            height = np.maximum(com[:, 2] - ground[:, 2], _HIDDEN_SCALE)
            ones = np.ones_like(height)
            tracks[f"{ROOT_PATH}/com/marker"] = [_Track(".position", "vector3", times, com)]
            tracks[f"{ROOT_PATH}/com/plumb"] = [
                _Track(".position", "vector3", times, ground),
                _Track(".scale", "vector3", times, np.column_stack([ones, height, ones])),
            ]
            colors = stability_color(self._d, self.stability_reference)
            end = self._t[-1] - self._t[0]
            for k, polygon in enumerate(self.support_polygons()):
                path = f"{ROOT_PATH}/support/{k}"
                t_on = self._t[polygon.start] - self._t[0]
                if polygon.stop < self._t.size:
                    t_off = self._t[polygon.stop] - self._t[0]
                    shown_at = [0.0, t_on, t_off] if t_on > 0.0 else [0.0, t_off]
                    values = [False, True, False] if t_on > 0.0 else [True, False]
                else:
                    shown_at = [0.0, t_on] if t_on > 0.0 else [0.0, end]
                    values = [False, True] if t_on > 0.0 else [True, True]
                inside = keys[(keys > polygon.start) & (keys < polygon.stop - 1)]
                samples = np.unique(np.r_[polygon.start, inside, polygon.stop - 1])
                tracks[path] = [
                    _Track(".visible", "bool", shown_at, values),
                    _Track(
                        f"{_deterministic_uuid(path + '/fill')}.material.color",
                        "color",
                        self._t[samples] - self._t[0],
                        colors[samples],
                    ),
                ]
        return tracks

    def animation(self) -> Any:
        """The ``meshcat.animation.Animation`` of the replay.

        One clip per animated node, its keyframe times in simulated seconds since the first
        sample (:attr:`keyframe_times`), its ``fps`` the playback :attr:`speed`.
        """
        meshcat = import_meshcat()
        anim_mod, path_mod = meshcat.animation, meshcat.path
        animation = anim_mod.Animation(default_framerate=self.speed)
        for path, tracks in self._tracks().items():
            clip = anim_mod.AnimationClip(fps=self.speed)
            for track in tracks:
                clip.tracks[track.name] = track
            entries = tuple(p for p in path.split("/") if p)
            animation.clips[path_mod.Path(entries)] = clip
        return animation

    def _shape(self, mg: Any, g: Any) -> tuple[Any, NDArray[np.float64]] | None:
        """Meshcat geometry of a visual object, and the correction placed after ``oMg``."""
        shape = g.geometry
        kind = type(shape).__name__
        if kind == "Box":
            return mg.Box((2.0 * np.asarray(shape.halfSide)).tolist()), np.eye(4)
        if kind == "Sphere":
            return mg.Sphere(float(shape.radius)), np.eye(4)
        if kind == "Cylinder":
            return mg.Cylinder(2.0 * float(shape.halfLength), float(shape.radius)), _Y_TO_Z
        if kind == "Cone":
            geometry = mg.Cylinder(
                2.0 * float(shape.halfLength), radiusTop=0.0, radiusBottom=float(shape.radius)
            )
            return geometry, _Y_TO_Z
        mesh_path = Path(str(g.meshPath)) if g.meshPath else None
        if mesh_path is not None and mesh_path.is_file():
            loaders = {
                ".stl": mg.StlMeshGeometry,
                ".obj": mg.ObjMeshGeometry,
                ".dae": mg.DaeMeshGeometry,
            }
            loader = loaders.get(mesh_path.suffix.lower())
            if loader is not None:
                return loader.from_file(str(mesh_path)), np.diag([*np.asarray(g.meshScale), 1.0])
        return None

    def draw(self, viewer: Any) -> None:
        """Draw the scene and set the animation on a ``meshcat.Visualizer``."""
        meshcat = import_meshcat()
        mg = meshcat.geometry
        viewer[ROOT_PATH].delete()
        skipped: list[str] = []
        placements = self._joint_placements[0]
        for gid, g in enumerate(self.visual_model.geometryObjects):
            converted = self._shape(mg, g)
            if converted is None:
                skipped.append(g.name)
                continue
            geometry, correction = converted
            color, alpha = _rgba_to_hex(g.meshColor)
            material = mg.MeshPhongMaterial(color=color, opacity=alpha)
            node = viewer[self.geometry_path(gid)]
            node.set_object(geometry, material)
            node.set_transform(g.placement.homogeneous @ correction)
        if skipped:
            warnings.warn(
                f"not drawn (only primitives and existing .stl/.obj/.dae meshes): {skipped}",
                stacklevel=2,
            )
        # Geometry on the universe joint is static; moving joints start at the first sample.
        for j in self.animated_joints:
            viewer[self.joint_path(j)].set_transform(placements[j])
        if self.terrain is not None:
            for part in self._terrain_parts(self.terrain):
                node = viewer[f"{ROOT_PATH}/terrain/{part.name}"]
                material = mg.MeshLambertMaterial(color=_TERRAIN_COLOR)
                if part.box is not None:
                    node.set_object(mg.Box(part.box.tolist()), material)
                else:
                    node.set_object(_mesh_geometry(mg, part), material)
                node.set_transform(part.transform)
            # The terrain replaces Meshcat's grid (which would cut through it at z = 0).
            viewer["/Grid"].set_property("visible", False)
        if self.forces and self._soles.shape[1]:
            self._draw_arrows(mg, viewer)
        if self.stability:
            self._draw_criterion(mg, viewer)
        self._draw_view(viewer)
        viewer.set_animation(self.animation(), play=True, repetitions=1)

    def _draw_arrows(self, mg: Any, viewer: Any) -> None:
        # Drawn over everything (no depth test, after the vehicle), unlit: they stay visible
        # where they run along or inside a leg.
        head = ARROW_HEAD_FRACTION
        shaft = mg.Cylinder(1.0 - head, ARROW_RADIUS_M)
        cone = mg.Cylinder(head, radiusTop=0.0, radiusBottom=ARROW_HEAD_RADIUS_M)
        for footpad in self.vehicle.footpads:
            node = viewer[f"{ROOT_PATH}/forces/{_node_name(footpad.name)}"]
            # A unit arrow from the node's origin along +y; the node's scale stretches it.
            for name, geometry, y in (
                ("shaft", shaft, 0.5 * (1.0 - head)),
                ("head", cone, 1.0 - 0.5 * head),
            ):
                node[name].set_object(_overlay_mesh(mg, geometry, _ARROW_COLOR, order=2))
                node[name].set_transform(_placement(translation=(0.0, y, 0.0)))
            node.set_transform(np.diag([_HIDDEN_SCALE] * 3 + [1.0]))

    def _draw_criterion(self, mg: Any, viewer: Any) -> None:
        com = self._com[self._keys[0]]
        marker = viewer[f"{ROOT_PATH}/com/marker"]
        marker["sphere"].set_object(_overlay_mesh(mg, mg.Sphere(COM_RADIUS_M), _COM_COLOR, order=3))
        marker.set_transform(_placement(translation=com))
        plumb = viewer[f"{ROOT_PATH}/com/plumb"]
        # Along the node's +y (turned to +z), from the ground (y = 0) to the centre of mass
        # (y = 1 once the node's scale stretches it to the height).
        plumb["line"].set_object(
            _overlay_mesh(mg, mg.Cylinder(1.0, PLUMB_RADIUS_M), _COM_COLOR, order=3)
        )
        plumb["line"].set_transform(_placement(translation=(0.0, 0.5, 0.0)))
        plumb["foot"].set_object(
            _overlay_mesh(mg, mg.Cylinder(1e-3, PLUMB_FOOT_RADIUS_M), _COM_COLOR, order=3)
        )
        ground = float(self._ground[self._keys[0]]) + GROUND_LIFT_M
        plumb.set_transform(_placement(_Y_TO_Z[:3, :3], (com[0], com[1], ground)))
        colors = stability_color(self._d, self.stability_reference)
        for k, polygon in enumerate(self.support_polygons()):
            path = f"{ROOT_PATH}/support/{k}"
            vertices: list[NDArray[np.float64]] = []
            edges: list[NDArray[np.float64]] = []
            faces: list[list[int]] = []
            for piece in polygon.pieces:
                first = sum(len(v) for v in vertices)
                vertices.append(piece)
                faces += [[first, first + i, first + i + 1] for i in range(1, len(piece) - 1)]
                edges.append(np.column_stack([piece, np.roll(piece, -1, axis=0)]).reshape(-1, 3))
            fill = mg.TriangularMeshGeometry(np.concatenate(vertices), np.array(faces))
            material = mg.MeshBasicMaterial(
                color=_rgb_to_hex(colors[polygon.start]),
                opacity=0.85,
                polygonOffset=True,
                polygonOffsetFactor=-2.0,
                polygonOffsetUnits=-4.0,
            )
            mesh = mg.Mesh(fill, material)
            mesh.uuid = _deterministic_uuid(path + "/fill")
            viewer[path]["fill"].set_object(mesh)
            outline = mg.LineSegments(
                mg.PointsGeometry(np.concatenate(edges).T.astype(np.float32)),
                mg.LineBasicMaterial(color=_OUTLINE_COLOR),
            )
            viewer[path]["outline"].set_object(outline)
            viewer[path].set_property("visible", polygon.start == 0)

    def _draw_view(self, viewer: Any) -> None:
        centre, camera = self.view()
        # The scene moves so that the run's centre is the viewer's origin, the point the
        # camera orbits (Meshcat's orbit controls look at the origin).
        shift = _placement(translation=-centre)
        viewer[ROOT_PATH].set_transform(shift)
        viewer["/Grid"].set_transform(shift)
        viewer["/Axes"].set_property("visible", False)
        # The camera sits in Meshcat's y-up frame (x, z, -y of the world).
        viewer["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(camera[0]), float(camera[2]), float(-camera[1])]
        )

    def _terrain_parts(self, terrain: Terrain) -> list[TerrainPart]:
        """The ground under the footpads' footprint over the run, with a margin."""
        feet = np.asarray(self.trajectory.footpad_positions, dtype=float)[..., :2].reshape(-1, 2)
        base = np.asarray(self.trajectory.q, dtype=float)[:, :2]
        points = np.concatenate([feet, base])
        lo, hi = points.min(axis=0), points.max(axis=0)
        center = 0.5 * (lo + hi)
        half = 0.5 * float(np.max(hi - lo)) + TERRAIN_MARGIN_M
        return terrain_parts(terrain, (float(center[0]), float(center[1])), half)

    # ------------------------------------------------------------------ outputs
    def overlay_data(self) -> dict[str, Any]:
        """What the offline page's readout shows, as JSON-ready numbers.

        Times are simulated seconds since the first sample: ``keys`` (the keyframes) with
        ``d`` (the stability distance [m], None where undefined), ``support`` (``[start,
        stop, footpads in contact]`` per support polygon), ``duration``; ``t0`` is the first
        sample's time [s], ``speed`` the playback speed, ``d_ref`` the distance shown green.
        """
        t = self._t - self._t[0]
        keys = self._keys
        d = [None if not math.isfinite(x) else round(float(x), 6) for x in self._d[keys]]
        support = [
            [
                round(float(t[p.start]), 6),
                round(float(t[p.stop]) if p.stop < t.size else float(t[-1]) + 1.0, 6),
                len(p.footpads),
            ]
            for p in (self.support_polygons() if self.stability else [])
        ]
        return {
            "t0": float(self._t[0]),
            "duration": float(t[-1]),
            "speed": self.speed,
            "fps": self.fps,
            "keys": [round(float(x), 6) for x in t[keys]],
            "d": d,
            "d_ref": self.stability_reference,
            "colors": [list(c) for c in STABILITY_COLORS],
            "undefined_rgb": list(_UNDEFINED_RGB),
            "support": support,
            "n_footpads": int(self._soles.shape[1]),
            "stability": self.stability,
            "legend": self._legend(),
        }

    def _legend(self) -> str:
        lines = []
        if self.stability:
            green = html.escape(f"{self.stability_reference:.3f}")
            lines.append(
                "support polygon (footpads in contact): green at d = "
                f"{green} m, yellow at half, red at d &le; 0"
            )
            lines.append("white: centre of mass and its projection along gravity")
        if self.forces and self._scale > 0.0:
            per = 0.1 / self._scale  # [N] per 0.1 m of arrow
            lines.append(f"magenta arrows: contact forces, 0.1 m = {per:.0f} N")
        return "<br>".join(lines)

    def static_html(self) -> str:
        """The replay as one self-contained HTML page (no server, no network needed)."""
        meshcat = import_meshcat()
        viewer = meshcat.Visualizer(window=SceneRecorder(self.title, self.overlay_data()))
        self.draw(viewer)
        return str(viewer.static_html())

    def save_html(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`static_html` to a file and return its path."""
        p = Path(path)
        text = self.static_html()
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")
        return p

    def _repr_html_(self) -> str:
        """The replay inline in Jupyter: an ``<iframe>`` whose ``srcdoc`` is the static page.

        As Meshcat's ``Visualizer.render_static``: the page plays inside the notebook, with no
        server, also when the kernel runs on another machine.
        """
        srcdoc = html.escape(self.static_html(), quote=True)
        return (
            f'<div style="height: {NOTEBOOK_HEIGHT_PX}px; width: 100%; overflow-x: auto; '
            'overflow-y: hidden; resize: both">'
            f'<iframe srcdoc="{srcdoc}" style="width: 100%; height: 100%; border: none">'
            "</iframe></div>"
        )

    def save_video(
        self,
        path: str | os.PathLike[str],
        *,
        size: tuple[int, int] = (1280, 720),
        fps: float | None = None,
        chromium: str | None = None,
    ) -> Path:
        """Render the replay as a video (.mp4 or .gif) with headless Chromium.

        See :func:`uavland.viz.video.render_video`; ``fps`` defaults to :attr:`fps`.
        """
        from uavland.viz.video import render_video

        return render_video(
            self, path, size=size, fps=self.fps if fps is None else fps, chromium=chromium
        )

    def open(self, zmq_url: str | None = None, *, host: str = LOOPBACK) -> str:
        """Show the replay in a live Meshcat viewer and return the viewer's URL.

        The live viewer is Meshcat's own page: the scene and its animation, without the
        offline page's readout and slider (Meshcat's *Animations* panel scrubs the time).

        Args:
            zmq_url: A running Meshcat server's ZMQ address; default start one (a subprocess
                that :meth:`close` stops, and that ends by itself when this process ends).
                No browser is started: open the URL.
            host: Address the started server listens on [IP]: 127.0.0.1 (this machine only)
                by default; another address (``0.0.0.0``: every interface) serves the replay
                to anyone who can reach it, with a warning.

        Raises:
            UavlandError: The Meshcat server did not start.
        """
        meshcat = import_meshcat()
        if zmq_url is None:
            if host not in (LOOPBACK, "localhost", "::1"):
                warnings.warn(
                    f"the replay server listens on {host}: anyone who can reach this machine "
                    "on that address can watch the replay and send the viewer commands",
                    UserWarning,
                    stacklevel=2,
                )
            self._server, zmq_url = _start_server(host)
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                viewer = meshcat.Visualizer(zmq_url=zmq_url)
        except Exception as exc:  # meshcat raises RuntimeError, zmq errors, OSError, ...
            self.close()
            raise UavlandError(f"the Meshcat server did not start: {exc}") from exc
        self._viewer = viewer
        self.draw(viewer)
        return str(viewer.url())

    @property
    def viewer(self) -> Any:
        """The live ``meshcat.Visualizer`` of :meth:`open`, or None."""
        return self._viewer

    def close(self) -> None:
        """Stop the Meshcat server that :meth:`open` started (if any)."""
        viewer, self._viewer = self._viewer, None
        if viewer is not None:
            socket = getattr(viewer.window, "zmq_socket", None)
            if socket is not None:
                socket.close(linger=0)
        process, self._server = self._server, None
        if process is not None and process.poll() is None:
            process.kill()
            process.wait(timeout=10)

    def __enter__(self) -> Replay:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _overlay_mesh(mg: Any, geometry: Any, color: int, *, order: int) -> Any:
    """An unlit mesh drawn over the scene (no depth test), after lower ``order`` objects."""

    class _OnTop(mg.Mesh):
        def lower(self) -> Any:
            data = super().lower()
            data["object"]["renderOrder"] = order
            return data

    # Transparent (at full opacity) so that three.js draws it with the transparent objects,
    # which it sorts by render order: after the support polygons.
    material = mg.MeshBasicMaterial(
        color=color, transparent=True, opacity=1.0, depthTest=False, depthWrite=False
    )
    return _OnTop(geometry, material)


def _mesh_geometry(mg: Any, part: TerrainPart) -> Any:
    """A Meshcat triangle mesh with vertex normals (for lit shading)."""
    normals = np.asarray(part.normals, dtype=np.float32)

    class _LitMesh(mg.TriangularMeshGeometry):
        def lower(self, object_data: Any) -> Any:
            data = super().lower(object_data)
            data["data"]["attributes"]["normal"] = mg.pack_numpy_array(normals.T)
            return data

    return _LitMesh(part.vertices, part.faces)


def save_html(
    trajectory: Trajectory | str | os.PathLike[str], path: str | os.PathLike[str], **kwargs: Any
) -> Path:
    """Write the replay of a trajectory (or of a trajectory file) as a self-contained HTML file.

    ``kwargs`` are those of :class:`Replay`.
    """
    if not isinstance(trajectory, Trajectory):
        trajectory = load_trajectory(trajectory)
    return Replay(trajectory, **kwargs).save_html(path)


#: How long to wait for the replay server to say where it serves [s].
SERVER_START_S = 30.0


def _start_server(host: str) -> tuple[subprocess.Popen[bytes], str]:
    """Start :mod:`uavland.viz.meshcat_server` on ``host``; the process and its ZMQ URL."""
    command = [sys.executable, "-u", "-m", "uavland.viz.meshcat_server"]
    # Its log goes to a file, never to a pipe that nobody reads once it runs (a full pipe
    # would stall the server).
    log = tempfile.TemporaryFile()
    process = subprocess.Popen(
        [*command, "--host", host, "--parent", str(os.getpid())],
        stdout=subprocess.PIPE,
        stderr=log,
        # Its own session, so that Ctrl-C in a terminal or a notebook reaches the replay's
        # owner (which then stops it) and not the server directly.
        start_new_session=True,
    )
    deadline = time.monotonic() + SERVER_START_S
    assert process.stdout is not None
    while time.monotonic() < deadline:
        line = process.stdout.readline().decode(errors="replace").strip()
        if line.startswith("zmq_url="):
            return process, line.split("=", 1)[1]
        if not line and process.poll() is not None:
            break
    process.kill()
    process.wait(timeout=10)
    log.seek(0)
    reason = log.read().decode(errors="replace").strip().splitlines()
    raise UavlandError(
        f"the Meshcat server did not start on {host}: {reason[-1] if reason else 'no output'}"
    )


def wait_for_interrupt(poll_s: float = 1.0) -> None:
    """Block until Ctrl-C, SIGTERM or SIGHUP (keeps a live viewer's server running meanwhile).

    The termination signals are turned into a KeyboardInterrupt while waiting
    (:func:`uavland._status.interruptible`, the command line's own rule), so that the caller's
    cleanup (:meth:`Replay.close`) runs.
    """
    from uavland._status import interruptible

    with interruptible(), contextlib.suppress(KeyboardInterrupt):
        while True:
            time.sleep(poll_s)
