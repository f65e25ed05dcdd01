"""Browser replays of recorded trajectories with Meshcat (``pip install 'uavland[viz]'``).

A :class:`Replay` takes a :class:`~uavland.trajectory.Trajectory`, never the simulation loop
(as Pinocchio's ``BaseVisualizer.play`` does): it rebuilds the vehicle's visual model from the
URDF (Pinocchio's ``GeometryType.VISUAL`` geometry), the terrain from the trajectory's metadata,
and turns the logged samples into a Meshcat animation. Two outputs:

* a self-contained HTML file (:meth:`Replay.save_html`) with Meshcat's JavaScript viewer and
  the scene inlined: it plays in a browser from disk, without a server or a network;
* a live viewer (:meth:`Replay.open`): a Meshcat server in a subprocess, its URL returned.

The Meshcat scene under ``/meshcat/uavland``:

* ``vehicle/<joint>``: one node per joint of the full vehicle's Pinocchio model that carries
  geometry, animated with the joint's world placement ``oMi`` at each sample;
  ``vehicle/<joint>/<geometry>`` holds a visual primitive (box, cylinder, sphere, cone) or mesh,
  placed on its joint as in Pinocchio's ``GeometryModel``. So a geometry's world placement is
  Pinocchio's ``oMg`` (:func:`pinocchio.updateGeometryPlacements`).
* ``terrain/...``: the ground, static: a slab for :class:`~uavland.terrain.Flat`, two slabs
  for :class:`~uavland.terrain.Step`, a tilted slab for :class:`~uavland.terrain.Slope`, a
  triangle mesh for :class:`~uavland.terrain.Heightfield` and any other terrain.
* ``forces/<footpad>``: optional arrows of the applied contact force (normal + friction, world
  frame) on each footpad, from the sole, of length proportional to the force.

Meshcat is imported only when a scene is drawn; without it the functions raise a
:class:`~uavland.errors.ParameterError` that says what to install.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from uavland.errors import ModelError, ParameterError, TerrainError, UavlandError
from uavland.trajectory import Trajectory
from uavland.viz.meshcat_server import LOOPBACK

if TYPE_CHECKING:
    from uavland.terrain import Terrain
    from uavland.vehicle.model import Vehicle

__all__ = [
    "INSTALL_HINT",
    "Replay",
    "SceneRecorder",
    "TerrainPart",
    "full_configurations",
    "import_meshcat",
    "load_trajectory",
    "save_html",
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
#: Radius of the contact-force arrows [m].
ARROW_RADIUS_M = 0.008
#: Scale of an arrow without force: three.js needs an invertible matrix, so not exactly 0.
_HIDDEN_SCALE = 1e-6

_TERRAIN_COLOR = 0x8A9A7B
_ARROW_COLOR = 0xD62728


# --------------------------------------------------------------------------------------------
# Optional dependency, inputs
# --------------------------------------------------------------------------------------------


def import_meshcat() -> Any:
    """Import and return the ``meshcat`` package (with its geometry and animation modules).

    Raises:
        ParameterError: Meshcat is not installed (the message says what to install).
    """
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        import meshcat.path
        import umsgpack  # noqa: F401  (meshcat's wire format, used by the HTML writer)
    except ImportError as exc:
        raise ParameterError(
            "meshcat", f"is not installed; the replays need it: {INSTALL_HINT}"
        ) from exc
    return meshcat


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
    from uavland.vehicle.params import VehicleParams

    gear = meta.get("gear")
    if gear not in ("adaptive", "conventional"):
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
    <style>
      body {{ margin: 0; }}
      #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
    </style>
  </body>
</html>
"""


class SceneRecorder:
    """A stand-in for Meshcat's ``ViewerWindow`` that needs no server.

    ``meshcat.Visualizer(window=SceneRecorder())`` sends its commands here; the recorder keeps
    the scene tree as Meshcat's server does and :meth:`get_scene` (what
    ``Visualizer.static_html()`` calls) writes the same kind of self-contained page: Meshcat's
    JavaScript bundle and the msgpack-encoded commands inlined. The commands are decoded and
    handled synchronously, in order (objects before their transforms, the animation last).
    """

    def __init__(self, title: str = "uavland replay") -> None:
        """Start with an empty scene; ``title`` is the page's title."""
        self.title = title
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
        return _HTML.format(title=html.escape(self.title), bundle=bundle, commands="\n".join(lines))

    def close(self) -> None:
        """Nothing to close (no server)."""


# --------------------------------------------------------------------------------------------
# The replay
# --------------------------------------------------------------------------------------------


def _node_name(name: str) -> str:
    """A Meshcat path element ('/' separates elements)."""
    return name.replace("/", "_") or "_"


def _rgba_to_hex(rgba: ArrayLike) -> tuple[int, float]:
    r, g, b, a = (float(x) for x in np.clip(np.asarray(rgba, dtype=float), 0.0, 1.0))
    return (round(r * 255) << 16) | (round(g * 255) << 8) | round(b * 255), a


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


class Replay:
    """A recorded trajectory as a Meshcat scene and animation.

    Args:
        trajectory: The recorded run.
        vehicle: Its vehicle; default rebuilt from the metadata (:func:`vehicle_from_meta`;
            required for a vehicle loaded from another URDF).
        terrain: Its terrain; default rebuilt from ``meta["terrain_spec"]``
            (:func:`terrain_from_meta`); no ground is drawn when there is none.
        forces: Draw the contact-force arrows.
        force_scale: Arrow length per newton [m/N]; default the longest arrow is
            :data:`DEFAULT_LONGEST_ARROW_M`.
        stride: Animate every ``stride``-th logged sample (the last one always); 1 animates
            every sample.
        speed: Playback speed, 1 for real time, 0.1 for ten times slower (the viewer's
            ``timeScale`` control changes it too).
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
        force_scale: float | None = None,
        stride: int = 1,
        speed: float = 1.0,
        title: str | None = None,
    ) -> None:
        """Prepare the replay (see the class docstring)."""
        if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
            raise ParameterError("stride", f"must be an integer >= 1, got {stride!r}")
        if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0.0):
            raise ParameterError("speed", f"must be > 0, got {speed!r}")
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
        self.speed = float(speed)
        self.stride = stride
        n = len(trajectory)
        index = np.arange(0, n, stride)
        if index[-1] != n - 1:
            index = np.append(index, n - 1)
        #: Indices of the animated samples in the trajectory.
        self.sample_index = index
        index.setflags(write=False)
        t = np.asarray(trajectory.time, dtype=float)
        #: Logging rate [samples/s]: the animation's keyframe times are in logged samples.
        self.sample_rate = float((n - 1) / (t[-1] - t[0])) if n > 1 and t[-1] > t[0] else 1.0
        times = t[index]
        times.setflags(write=False)
        #: Times of the animated samples [s].
        self.times = times
        q = full_configurations(trajectory, self.vehicle)[index]
        q.setflags(write=False)
        #: Full-vehicle configurations at the animated samples, (n_frames, vehicle.nq).
        self.configurations = q
        nf = trajectory.contact.shape[1]
        if self.forces and nf != self.vehicle.n_footpads:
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
        self._joint_placements: NDArray[np.float64] | None = None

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
            return pin.buildGeomFromUrdfString(self.vehicle.model, text, pin.GeometryType.VISUAL)
        except (RuntimeError, ValueError) as exc:
            raise ModelError(
                f"Pinocchio cannot build the visual model of {self.vehicle.name!r}: {exc}"
            ) from exc

    # ------------------------------------------------------------------ what is shown
    @property
    def n_frames(self) -> int:
        """Number of animated samples."""
        return int(self.sample_index.size)

    @property
    def frame_rate(self) -> float:
        """Keyframes per second of playback: the logging rate times the speed [1/s]."""
        return self.sample_rate * self.speed

    @property
    def keyframe_times(self) -> NDArray[np.float64]:
        """Keyframe times of the animation, in logged samples since the first (frames)."""
        return (self.times - self.times[0]) * self.sample_rate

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
        """World placements ``oMi`` of every joint at the animated samples, (n, njoints, 4, 4).

        Computed once (:func:`pinocchio.forwardKinematics`); the array is read-only.
        """
        if self._joint_placements is None:
            model = self.vehicle.model
            data = model.createData()
            out = np.empty((self.n_frames, model.njoints, 4, 4))
            for k, q in enumerate(self.configurations):
                pin.forwardKinematics(model, data, q)
                for j in range(model.njoints):
                    out[k, j] = data.oMi[j].homogeneous
            out.setflags(write=False)
            self._joint_placements = out
        return self._joint_placements

    def geometry_placements(self) -> NDArray[np.float64]:
        """World placements ``oMg`` of the visual geometries, (n, ngeoms, 4, 4).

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
        """Soles and applied contact forces at the animated samples.

        Returns:
            ``(soles, forces)``, both (n, n_footpads, 3): the lowest point of each contact
            sphere along the terrain normal [m] and the contact force (normal + friction)
            on the footpad, world frame [N].
        """
        tr = self.trajectory
        index = self.sample_index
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

    # ------------------------------------------------------------------ meshcat
    def _tracks(self) -> dict[str, dict[str, tuple[str, list[list[float]]]]]:
        """Per animated node path: property -> (three.js type, one value per keyframe)."""
        tracks: dict[str, dict[str, tuple[str, list[list[float]]]]] = {}
        placements = self.joint_placements()
        for j in self.animated_joints:
            position = placements[:, j, :3, 3]
            quat = np.array(
                [pin.Quaternion(placements[k, j, :3, :3]).coeffs() for k in range(self.n_frames)]
            )
            tracks[self.joint_path(j)] = {
                "position": ("vector3", position.tolist()),
                "quaternion": ("quaternion", _quaternions_continuous(quat).tolist()),
            }
        if self.forces:
            soles, forces = self.contact_forces()
            magnitude = np.linalg.norm(forces, axis=-1)
            scale = self._arrow_scale(forces)
            direction = np.where(
                magnitude[..., None] > 0.0,
                forces / np.where(magnitude > 0.0, magnitude, 1.0)[..., None],
                np.array([0.0, 0.0, 1.0]),
            )
            length = magnitude * scale
            shown = length > 0.0
            sizes = np.where(
                shown[..., None],
                np.stack([np.ones_like(length), length, np.ones_like(length)], axis=-1),
                _HIDDEN_SCALE,
            )
            quat = _rotation_y_to(direction)
            for i, footpad in enumerate(self.vehicle.footpads):
                tracks[f"{ROOT_PATH}/forces/{_node_name(footpad.name)}"] = {
                    "position": ("vector3", soles[:, i].tolist()),
                    "quaternion": ("quaternion", _quaternions_continuous(quat[:, i]).tolist()),
                    "scale": ("vector3", sizes[:, i].tolist()),
                }
        return tracks

    def animation(self) -> Any:
        """The ``meshcat.animation.Animation`` of the animated samples.

        One clip per animated node, its keyframes at :attr:`keyframe_times` (logged samples
        since the first) played at :attr:`frame_rate` keyframes per second.
        """
        meshcat = import_meshcat()
        anim_mod, path_mod = meshcat.animation, meshcat.path
        frames = self.keyframe_times.tolist()
        animation = anim_mod.Animation(default_framerate=self.frame_rate)
        for path, props in self._tracks().items():
            clip = anim_mod.AnimationClip(fps=self.frame_rate)
            for name, (jstype, values) in props.items():
                clip.tracks[name] = anim_mod.AnimationTrack(name, jstype, list(frames), values)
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
        placements = self.joint_placements()[0]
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
        if self.forces:
            arrow = mg.Cylinder(1.0, ARROW_RADIUS_M)
            for footpad in self.vehicle.footpads:
                node = viewer[f"{ROOT_PATH}/forces/{_node_name(footpad.name)}"]
                # A unit shaft from the node's origin along +y; the node's scale stretches it.
                node["arrow"].set_object(arrow, mg.MeshPhongMaterial(color=_ARROW_COLOR))
                node["arrow"].set_transform(_placement(translation=(0.0, 0.5, 0.0)))
                node.set_transform(np.diag([_HIDDEN_SCALE] * 3 + [1.0]))
        viewer.set_animation(self.animation(), play=True, repetitions=1)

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
    def static_html(self) -> str:
        """The replay as one self-contained HTML page (no server, no network needed)."""
        meshcat = import_meshcat()
        viewer = meshcat.Visualizer(window=SceneRecorder(self.title))
        self.draw(viewer)
        return str(viewer.static_html())

    def save_html(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`static_html` to a file and return its path."""
        p = Path(path)
        text = self.static_html()
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")
        return p

    def open(self, zmq_url: str | None = None, *, host: str = LOOPBACK) -> str:
        """Show the replay in a live Meshcat viewer and return the viewer's URL.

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
    """Block until Ctrl-C or SIGTERM (keeps a live viewer's server running meanwhile).

    SIGTERM is turned into a KeyboardInterrupt while waiting, so that the caller's cleanup
    (:meth:`Replay.close`) runs: Meshcat's server lives in a session of its own and would
    otherwise outlive a terminated command.
    """

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, interrupt) if in_main else None
    try:
        with contextlib.suppress(KeyboardInterrupt):
            while True:
                time.sleep(poll_s)
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, previous)
