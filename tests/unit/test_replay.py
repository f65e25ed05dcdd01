"""Unit tests of uavland.viz.meshcat: browser replays of recorded trajectories.

The HTML pages are decoded (base64 + msgpack, as Meshcat's viewer reads them) and their
transforms compared with Pinocchio's placements. No browser is started; the live-server test
is skipped when no local port can be opened.
"""

from __future__ import annotations

import base64
import json
import math
import re
import shutil
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

umsgpack = pytest.importorskip("umsgpack")
meshcat = pytest.importorskip("meshcat")

from uavland.actuators import ServoParams  # noqa: E402
from uavland.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, main  # noqa: E402
from uavland.errors import ModelError, ParameterError, UavlandError  # noqa: E402
from uavland.physics import Physics  # noqa: E402
from uavland.scenarios import LandingResult, drop_test  # noqa: E402
from uavland.terrain import Compound, Flat, Heightfield, Slope, Step  # noqa: E402
from uavland.trajectory import Trajectory  # noqa: E402
from uavland.vehicle.model import Vehicle  # noqa: E402
from uavland.viz import meshcat as replay_mod  # noqa: E402
from uavland.viz.meshcat import (  # noqa: E402
    INSTALL_HINT,
    ROOT_PATH,
    Replay,
    full_configurations,
    import_meshcat,
    terrain_from_meta,
    terrain_parts,
    vehicle_from_meta,
)

# Placements go through forward kinematics twice (ours and Pinocchio's): a few ulp of the ~1 m
# lever arms; 1e-12 leaves room and still catches any wrong frame.
PLACEMENT_TOL = 1e-12
# The animation's values are float32 (what three.js keeps): 6e-8 relative on ~1 m positions and
# unit quaternions, composed with a static float64 placement; 1e-6 m leaves room.
FLOAT32_TOL = 1e-6
# Terrain geometry: sums and products of a few O(1) numbers.
GEOMETRY_TOL = 1e-12
DURATION_S = 0.2  # a short drop: touchdown at ~0.15 s, so the forces are on too
N_SAMPLES = 201  # 0.2 s at the default 1 kHz log rate, both ends included
VEHICLE_LINKS = (
    "hip_arm",
    "femur",
    "tibia",
    "metatarsus",
    "footpad",
    "shock_absorber",
    "knee_motor",
)
# The logged arrays of a trajectory (Trajectory's constructor requires them).
ARRAYS = (
    "time",
    "q",
    "v",
    "contact",
    "absorber",
    "energy",
    "footpad_positions",
    "kinetic_energy",
    "potential_energy",
    "com",
)
BUNDLE = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
# three.js cylinders lie along y, Pinocchio's along z: the drawn shape is oMg times +90 deg
# about x (y -> z).
Y_TO_Z = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


# ------------------------------------------------------------------------------------------
# fixtures and helpers
# ------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def drop() -> LandingResult:
    return drop_test(None, Step(step_height=0.05), vz=1.5, duration=DURATION_S)


@pytest.fixture(scope="module")
def locked_drop() -> LandingResult:
    physics = Physics.paper().replace(servo=ServoParams(mode="locked"))
    return drop_test(None, Step(step_height=0.05), vz=1.5, duration=DURATION_S, physics=physics)


@pytest.fixture(scope="module")
def saved(drop: LandingResult, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return drop.trajectory.save(tmp_path_factory.mktemp("replay") / "run.npz")


@pytest.fixture(scope="module")
def page(saved: Path) -> str:
    return Replay.from_file(saved).save_html(saved.with_name("page.html")).read_text()


def _commands(text: str) -> list[dict[str, Any]]:
    blobs = re.findall(r'uavlandCommand\("([A-Za-z0-9+/=]+)"\);', text)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def _matrix(command: dict[str, Any]) -> np.ndarray:
    # Meshcat sends matrices column-major (three.js's Matrix4.fromArray).
    return np.array(command["matrix"], dtype=float).reshape(4, 4).T


def _of_type(commands: list[dict[str, Any]], kind: str) -> list[dict[str, Any]]:
    return [c for c in commands if c["type"] == kind]


def _clips(commands: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    (animation,) = _of_type(commands, "set_animation")
    return {a["path"]: a["clip"] for a in animation["animations"]}


def _float32(ext: Any) -> np.ndarray:
    assert isinstance(ext, umsgpack.Ext) and ext.type == 0x17  # a Float32Array
    return np.frombuffer(ext.data, dtype=np.float32).astype(float)


def _times(clip: dict[str, Any], name: str) -> np.ndarray:
    """A track's keyframe times (simulated seconds since the first sample)."""
    return _float32(next(t for t in clip["tracks"] if t["name"] == name)["times"])


def _track(clip: dict[str, Any], name: str) -> np.ndarray:
    """A track's values, one row per keyframe (three.js's ``times``/``values`` arrays)."""
    track = next(t for t in clip["tracks"] if t["name"].endswith(f".{name}"))
    times = _float32(track["times"])
    if track["type"] == "bool":
        return np.array(track["values"], dtype=bool)
    return _float32(track["values"]).reshape(times.size, -1)


def _keyframe(clip: dict[str, Any], k: int) -> np.ndarray:
    """The node's placement at keyframe k, from its position and quaternion tracks."""
    x, y, z, w = _track(clip, "quaternion")[k]
    out = np.eye(4)
    out[:3, :3] = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    out[:3, 3] = _track(clip, "position")[k]
    return out


# ------------------------------------------------------------------------------------------
# the HTML page
# ------------------------------------------------------------------------------------------


def test_page_is_self_contained(page: str) -> None:
    assert page.startswith("<!DOCTYPE html>")
    assert BUNDLE.read_text(encoding="utf-8") in page  # Meshcat's viewer, inlined
    assert "new MeshCat.Viewer" in page
    assert not re.search(r"<script[^>]*\bsrc\s*=", page, re.IGNORECASE)
    assert not re.search(r"<link\b", page, re.IGNORECASE)
    assert not re.search(r"""(src|href)\s*=\s*["']?https?:""", page, re.IGNORECASE)
    assert "fetch(" not in page.split("var viewer =", 1)[1]  # commands decoded inline


def test_page_names_the_vehicle_frames(page: str, drop: LandingResult) -> None:
    commands = _commands(page)
    drawn = {c["path"] for c in _of_type(commands, "set_object")}
    for link in ("fuselage", *(f"leg{leg}_{p}" for leg in range(1, 5) for p in VEHICLE_LINKS)):
        assert any(p.rsplit("/", 1)[-1].startswith(link) for p in drawn), link
    model = drop.vehicle.model
    animated = set(_clips(commands))
    for joint in model.names[1:]:  # root_joint and the 16 leg joints
        assert f"{ROOT_PATH}/vehicle/{joint}" in animated
    for footpad in drop.vehicle.footpads:
        assert f"{ROOT_PATH}/forces/{footpad.name}" in animated
    assert any(p.startswith(f"{ROOT_PATH}/terrain/") for p in drawn)


def test_page_keyframes_are_the_replays(page: str, saved: Path) -> None:
    replay = Replay.from_file(saved)
    assert 2 < replay.n_frames < N_SAMPLES  # display rate plus what the tolerance needs
    for clip in _clips(_commands(page)).values():
        assert clip["fps"] == pytest.approx(1.0)  # the playback speed: real time
    clip = _clips(_commands(page))[f"{ROOT_PATH}/vehicle/root_joint"]
    np.testing.assert_allclose(_times(clip, ".position"), replay.keyframe_times, rtol=0, atol=1e-7)
    np.testing.assert_allclose(
        replay.keyframe_times, replay.times - replay.times[0], rtol=0, atol=1e-12
    )


def test_page_transforms_match_pinocchio(page: str, saved: Path, drop: LandingResult) -> None:
    commands = _commands(page)
    clips = _clips(commands)
    static = {c["path"]: _matrix(c) for c in _of_type(commands, "set_transform")}
    vehicle = drop.vehicle
    model, data = vehicle.model, vehicle.model.createData()
    gmodel = pin.buildGeomFromUrdfString(model, vehicle.urdf_text, pin.GeometryType.VISUAL)
    gdata = gmodel.createData()
    names = ("fuselage_0", "leg1_tibia_0", "leg2_shock_absorber_0", "leg3_footpad_0")
    q_log = drop.trajectory.q
    index = Replay.from_file(saved).sample_index
    for k in (0, index.size // 2, index.size - 1):
        pin.updateGeometryPlacements(model, data, gmodel, gdata, q_log[index[k]])
        for name in names:
            gid = gmodel.getGeometryId(name)
            geometry = gmodel.geometryObjects[gid]
            joint = model.names[geometry.parentJoint]
            node = f"{ROOT_PATH}/vehicle/{joint}"
            drawn = _keyframe(clips[node], k) @ static[f"{node}/{name}"]
            expected = gdata.oMg[gid].homogeneous
            if type(geometry.geometry).__name__ == "Cylinder":
                expected[:3, :3] = expected[:3, :3] @ Y_TO_Z
            np.testing.assert_allclose(drawn, expected, rtol=0, atol=FLOAT32_TOL)


def test_joint_placements_match_frames_forward_kinematics(drop: LandingResult) -> None:
    replay = Replay(drop.trajectory, tolerance=0.0)  # every sample a keyframe
    np.testing.assert_array_equal(replay.sample_index, np.arange(N_SAMPLES))
    placements = replay.joint_placements()
    geometries = replay.geometry_placements()
    model = drop.vehicle.model
    data = model.createData()
    gdata = replay.visual_model.createData()
    for k in (0, 77, N_SAMPLES - 1):
        pin.framesForwardKinematics(model, data, drop.trajectory.q[k])
        for joint in ("root_joint", "leg1_hip1", "leg2_knee", "leg4_ankle"):
            frame = data.oMf[model.getFrameId(joint)].homogeneous
            np.testing.assert_allclose(
                placements[k, model.getJointId(joint)], frame, rtol=0, atol=PLACEMENT_TOL
            )
        pin.updateGeometryPlacements(model, data, replay.visual_model, gdata, drop.trajectory.q[k])
        for g in range(replay.visual_model.ngeoms):
            np.testing.assert_allclose(
                geometries[k, g], gdata.oMg[g].homogeneous, rtol=0, atol=PLACEMENT_TOL
            )


def test_force_arrows_follow_the_contact_forces(drop: LandingResult) -> None:
    replay = Replay(drop.trajectory, tolerance=0.0)  # every sample a keyframe
    clips = _clips(_commands(replay.static_html()))
    tr = drop.trajectory
    forces = tr.contact_force
    magnitude = np.linalg.norm(forces, axis=-1)
    scale = replay_mod.DEFAULT_LONGEST_ARROW_M / magnitude.max()
    assert replay.arrow_scale == pytest.approx(scale, rel=1e-12)
    k_peak = int(np.argmax(magnitude[:, 0]))
    assert magnitude[0].max() == 0.0 and magnitude[k_peak, 0] > 0.0  # in the air, then landed
    clip = clips[f"{ROOT_PATH}/forces/{drop.vehicle.footpads[0].name}"]
    sizes = _track(clip, "scale")
    assert sizes[:, 1].max() == pytest.approx(scale * magnitude[:, 0].max(), rel=1e-6)
    np.testing.assert_allclose(sizes[0], [replay_mod._HIDDEN_SCALE] * 3, rtol=1e-6)
    sx, sy, sz = sizes[k_peak]
    assert (sx, sz) == (1.0, 1.0) and sy == pytest.approx(scale * magnitude[k_peak, 0], rel=1e-6)
    arrow = _keyframe(clip, k_peak)
    np.testing.assert_allclose(
        arrow[:3, 1], forces[k_peak, 0] / magnitude[k_peak, 0], rtol=0, atol=FLOAT32_TOL
    )
    # The arrow starts on the sole: the sphere's centre minus its radius along the normal.
    radius = drop.vehicle.footpads[0].radius
    sole = tr.footpad_positions[k_peak, 0] - radius * tr.contact_normal[k_peak, 0]
    np.testing.assert_allclose(arrow[:3, 3], sole, rtol=0, atol=FLOAT32_TOL)
    # Drawn over the legs: unlit, no depth test, in a colour of their own.
    shapes = [c for c in _of_type(_commands(replay.static_html()), "set_object")]
    heads = [c for c in shapes if c["path"].startswith(f"{ROOT_PATH}/forces/")]
    assert len(heads) == 2 * drop.vehicle.n_footpads  # shaft and head
    for command in heads:
        (material,) = command["object"]["materials"]
        assert material["type"] == "MeshBasicMaterial" and material["depthTest"] is False
        assert material["color"] == 0xFF00FF


def test_html_javascript_parses(page: str, tmp_path: Path) -> None:
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    scripts = [part.split("</script>")[0] for part in page.split("<script>")[2:]]
    assert len(scripts) == 2  # the commands, the readout
    for i, script in enumerate(scripts):
        (tmp_path / f"page{i}.js").write_text(script)
        subprocess.run([node, "--check", str(tmp_path / f"page{i}.js")], check=True, timeout=60)


# ------------------------------------------------------------------------------------------
# other trajectories and options
# ------------------------------------------------------------------------------------------


def test_locked_trajectory_replays(locked_drop: LandingResult, tmp_path: Path) -> None:
    tr = locked_drop.trajectory
    assert tr.meta["locked"] and tr.q.shape[1] == 7 + 4  # the ankles only
    vehicle = locked_drop.vehicle
    q = full_configurations(tr, vehicle)
    assert q.shape == (len(tr), vehicle.nq)
    model = vehicle.model
    np.testing.assert_array_equal(q[:, :7], tr.q[:, :7])
    for leg in vehicle.legs:
        for name, idx in zip(leg.joint_names[:3], leg.motor_idx_q, strict=True):
            np.testing.assert_array_equal(q[:, idx], tr.meta["joint_targets"][idx - 7], name)
        ankle = tr.meta["joint_names"].index(leg.joint_names[3])
        np.testing.assert_array_equal(q[:, leg.ankle_idx_q], tr.q[:, 7 + ankle])
    # The full model at the rebuilt q puts every frame where the simulated reduced model had it.
    motors = [model.getJointId(n) for leg in vehicle.legs for n in leg.joint_names[:3]]
    reduced = pin.buildReducedModel(model, motors, np.r_[q[0, :7], tr.meta["joint_targets"]])
    full_data, reduced_data = model.createData(), reduced.createData()
    for k in (0, len(tr) // 2, len(tr) - 1):
        pin.framesForwardKinematics(model, full_data, q[k])
        pin.framesForwardKinematics(reduced, reduced_data, tr.q[k])
        for frame in ("fuselage", "leg1_footpad_contact", "leg3_tibia", "leg4_absorber_lower"):
            np.testing.assert_allclose(
                full_data.oMf[model.getFrameId(frame)].homogeneous,
                reduced_data.oMf[reduced.getFrameId(frame)].homogeneous,
                rtol=0,
                atol=PLACEMENT_TOL,
            )
    path = tr.save(tmp_path / "locked.npz")
    replay = Replay.from_file(path)
    clips = _clips(_commands(replay.save_html(tmp_path / "locked.html").read_text()))
    knee = clips[f"{ROOT_PATH}/vehicle/leg2_knee"]
    assert len(_track(knee, "position")) == replay.n_frames


def test_conventional_gear_animates_the_base_only(tmp_path: Path) -> None:
    result = drop_test(None, Flat(), vz=1.0, gear="conventional", duration=0.05)
    path = result.trajectory.save(tmp_path / "conventional.npz")
    replay = Replay.from_file(path)
    assert replay.vehicle.gear == "conventional" and replay.animated_joints == (1,)
    clips = _clips(_commands(replay.static_html()))
    assert sorted(p for p in clips if "/support/" not in p) == sorted(
        [f"{ROOT_PATH}/vehicle/root_joint", f"{ROOT_PATH}/com/marker", f"{ROOT_PATH}/com/plumb"]
        + [f"{ROOT_PATH}/forces/{f.name}" for f in replay.vehicle.footpads]
    )


def test_stride_keeps_the_last_sample(drop: LandingResult) -> None:
    replay = Replay(drop.trajectory, stride=7, speed=0.5, forces=False, tolerance=0.0)
    expected = np.r_[np.arange(0, N_SAMPLES, 7), N_SAMPLES - 1]
    np.testing.assert_array_equal(replay.candidate_index, expected)
    np.testing.assert_array_equal(replay.sample_index, expected)  # tolerance 0: all of them
    np.testing.assert_allclose(replay.keyframe_times, expected * 1e-3, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(replay.times, drop.trajectory.time[expected])
    clips = _clips(_commands(replay.static_html()))
    assert not any("/forces/" in path for path in clips)
    for path, clip in clips.items():
        assert clip["fps"] == pytest.approx(0.5)  # half speed: three.js divides times by it
        if "/support/" not in path:
            assert len(_track(clip, "position")) == expected.size
    # With a tolerance, the keyframes are among the considered samples.
    decimated = Replay(drop.trajectory, stride=7)
    assert set(decimated.sample_index) <= set(expected)
    assert decimated.sample_index[-1] == N_SAMPLES - 1


def test_a_given_force_scale_is_used(drop: LandingResult) -> None:
    replay = Replay(drop.trajectory, force_scale=1e-3, tolerance=0.0)
    clip = _clips(_commands(replay.static_html()))[f"{ROOT_PATH}/forces/leg2_footpad_contact"]
    lengths = _track(clip, "scale")[:, 1]
    peak = np.linalg.norm(drop.trajectory.contact_force[:, 1], axis=-1).max()
    assert max(lengths) == pytest.approx(1e-3 * peak, rel=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"stride": 0}, "stride"),
        ({"stride": 1.5}, "stride"),
        ({"speed": 0.0}, "speed"),
        ({"speed": math.nan}, "speed"),
        ({"force_scale": -1.0}, "force_scale"),
        ({"fps": 0.0}, "fps"),
        ({"fps": math.inf}, "fps"),
        ({"tolerance": -1e-3}, "tolerance"),
        ({"tolerance": math.nan}, "tolerance"),
        ({"speed": True}, "speed"),
    ],
)
def test_bad_options_are_rejected(drop: LandingResult, kwargs: dict[str, Any], field: str) -> None:
    with pytest.raises(ParameterError) as info:
        Replay(drop.trajectory, **kwargs)
    assert info.value.field == field


def test_a_vehicle_that_does_not_fit_is_rejected(drop: LandingResult, saved: Path) -> None:
    conventional = Vehicle.conventional()
    with pytest.raises(ParameterError, match="'leg1_hip1' is not in vehicle"):
        Replay(drop.trajectory, vehicle=conventional)
    unnamed = Trajectory.load(saved)
    del unnamed.meta["joint_names"]
    with pytest.raises(ParameterError, match="23 coordinates"):
        Replay(unnamed, vehicle=conventional)
    Replay(unnamed)  # the same nq as the logged model: the joints are taken in order


def test_a_vehicle_without_urdf_text_is_rejected(drop: LandingResult) -> None:
    v = drop.vehicle
    bare = Vehicle(v.model, name="bare", footpads=v.footpads, nominal_q=v.nominal_configuration())
    with pytest.raises(ModelError, match="URDF"):
        Replay(drop.trajectory, vehicle=bare)


def test_vehicle_and_terrain_from_metadata(drop: LandingResult) -> None:
    meta = drop.trajectory.meta
    vehicle = vehicle_from_meta(meta)
    assert vehicle.urdf_text == drop.vehicle.urdf_text
    assert terrain_from_meta(meta) == Step(step_height=0.05)
    assert terrain_from_meta({**meta, "terrain_spec": None}) is None
    with pytest.warns(UserWarning, match="terrain not drawn"):
        assert terrain_from_meta({"terrain_spec": "heightfield:/no/such/grid.npz"}) is None
    with pytest.raises(ParameterError, match="pass the Vehicle"):
        vehicle_from_meta({**meta, "gear": "custom", "vehicle": "box4"})


def test_without_terrain_the_grid_stays(saved: Path) -> None:
    tr = Trajectory.load(saved)
    tr.meta["terrain_spec"] = None
    commands = _commands(Replay(tr).static_html())
    assert not any("/terrain/" in c["path"] for c in _of_type(commands, "set_object"))
    assert not any(c["path"] == "/Grid" for c in _of_type(commands, "set_property"))


# ------------------------------------------------------------------------------------------
# keyframes: display rate, tolerance, file size
# ------------------------------------------------------------------------------------------


def _interpolate_like_threejs(times: np.ndarray, values: np.ndarray, t: float) -> np.ndarray:
    """Linear interpolation between keyframes (three.js's LinearInterpolant)."""
    return np.array([np.interp(t, times, values[:, i]) for i in range(values.shape[1])])


def _slerp_like_threejs(times: np.ndarray, quats: np.ndarray, t: float) -> pin.Quaternion:
    j = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2))
    w = float(np.clip((t - times[j]) / (times[j + 1] - times[j]), 0.0, 1.0))
    qa = pin.Quaternion(*np.roll(quats[j], 1)).normalized()  # (w, x, y, z)
    qb = pin.Quaternion(*np.roll(quats[j + 1], 1)).normalized()
    return qa.slerp(w, qb)


def test_keyframes_reproduce_every_sample_within_tolerance(page: str, drop: LandingResult) -> None:
    """No visible loss: between keyframes, the viewer's interpolation stays within 1 mm."""
    clips = _clips(_commands(page))
    tr = drop.trajectory
    model = drop.vehicle.model
    data = model.createData()
    # Rotations count with the vehicle's reach (footpads from the base, 0.53 m) as lever arm.
    lever = np.linalg.norm(tr.footpad_positions[0] - tr.q[0, :3], axis=-1).max()
    t_rel = tr.time - tr.time[0]
    worst = 0.0
    joints = list(model.names[1:])  # the base and the 16 leg joints
    for k in range(N_SAMPLES):
        pin.forwardKinematics(model, data, tr.q[k])
        for joint in joints:
            clip = clips[f"{ROOT_PATH}/vehicle/{joint}"]
            times = _times(clip, ".position")
            position = _interpolate_like_threejs(times, _track(clip, "position"), t_rel[k])
            quat = _slerp_like_threejs(times, _track(clip, "quaternion"), t_rel[k])
            oMi = data.oMi[model.getJointId(joint)]
            angle = np.linalg.norm(pin.log3(quat.toRotationMatrix().T @ oMi.rotation))
            worst = max(worst, np.linalg.norm(position - oMi.translation), angle * lever)
        com_clip = clips[f"{ROOT_PATH}/com/marker"]
        com = _interpolate_like_threejs(
            _times(com_clip, ".position"), _track(com_clip, "position"), t_rel[k]
        )
        worst = max(worst, np.linalg.norm(com - tr.com[k]))
    assert worst <= replay_mod.DEFAULT_TOLERANCE_M + FLOAT32_TOL, worst


def test_arrow_lengths_within_tolerance(page: str, drop: LandingResult) -> None:
    clips = _clips(_commands(page))
    tr = drop.trajectory
    magnitude = np.linalg.norm(tr.contact_force, axis=-1)
    scale = replay_mod.DEFAULT_LONGEST_ARROW_M / magnitude.max()
    t_rel = tr.time - tr.time[0]
    for i, footpad in enumerate(drop.vehicle.footpads):
        clip = clips[f"{ROOT_PATH}/forces/{footpad.name}"]
        times, sizes = _times(clip, ".scale"), _track(clip, "scale")
        drawn = np.interp(t_rel, times, sizes[:, 1])
        logged = np.where(magnitude[:, i] > 0, scale * magnitude[:, i], replay_mod._HIDDEN_SCALE)
        assert np.abs(drawn - logged).max() <= replay_mod.DEFAULT_TOLERANCE_M + FLOAT32_TOL


@pytest.mark.parametrize(("speed", "fps"), [(1.0, 30.0), (0.25, 60.0)])
def test_keyframes_at_the_display_rate(drop: LandingResult, speed: float, fps: float) -> None:
    replay = Replay(drop.trajectory, speed=speed, fps=fps)
    gaps = np.diff(replay.keyframe_times)
    # At least one keyframe per display frame of playback: speed / fps simulated seconds,
    # rounded to the logged samples (1 ms).
    assert gaps.max() <= speed / fps + 1e-3 + 1e-9
    assert replay.n_frames < N_SAMPLES


def test_select_keyframes_bounds_the_error() -> None:
    rng = np.random.default_rng(12)
    times = np.linspace(0.0, 1.0, 1001)  # [s]
    spike = np.exp(-(((times - 0.4123) / 0.004) ** 2))  # a 4 ms force peak
    values = np.stack(
        [0.3 * np.sin(2 * np.pi * times), 0.05 * spike, 0.01 * rng.standard_normal(1) * times],
        axis=-1,
    )[:, None, :]  # [m]
    tolerance = 1e-3
    keys = replay_mod.select_keyframes(times, 0.1, tolerance, [values])
    assert keys[0] == 0 and keys[-1] == times.size - 1 and np.all(np.diff(keys) > 0)
    for i in range(3):
        drawn = np.interp(times, times[keys], values[keys, 0, i])
        assert np.abs(drawn - values[:, 0, i]).max() <= tolerance
    assert int(np.argmax(spike)) in set(keys)  # the peak is kept
    assert set(np.searchsorted(times, np.arange(0.0, 1.0, 0.1))) <= set(keys)  # display rate
    assert keys.size < 100
    np.testing.assert_array_equal(
        replay_mod.select_keyframes(times, 0.1, 0.0, [values]), range(1001)
    )
    np.testing.assert_array_equal(replay_mod.select_keyframes(times[:2], 0.1, 1e-3), [0, 1])


#: The issue's bound for the default page of a 2 s drop [bytes].
MAX_PAGE_BYTES = 1_500_000


def test_the_page_of_a_two_second_drop_is_at_most_1_5_mb(tmp_path: Path) -> None:
    """What ``uavland drop --terrain step:0.05 --duration 2 --save`` then ``replay`` writes."""
    result = drop_test(None, Step(step_height=0.05), vz=1.5, duration=2.0)
    path = Replay(result.trajectory, result.vehicle, result.terrain).save_html(tmp_path / "r.html")
    assert path.stat().st_size <= MAX_PAGE_BYTES, path.stat().st_size
    exact = Replay(result.trajectory, result.vehicle, result.terrain, stride=10, tolerance=0.0)
    assert exact.n_frames == 201  # stride 10 of 2001 samples: what 1.59 MB held before


# ------------------------------------------------------------------------------------------
# the stability criterion
# ------------------------------------------------------------------------------------------


def test_stability_color_runs_red_yellow_green() -> None:
    red, yellow, green = (np.array(c) for c in replay_mod.STABILITY_COLORS)
    colors = replay_mod.stability_color([-0.1, 0.0, 0.1, 0.2, 0.3, math.nan], 0.2)
    np.testing.assert_allclose(colors[:2], [red, red])
    np.testing.assert_allclose(colors[2], yellow)
    np.testing.assert_allclose(colors[3:5], [green, green])
    np.testing.assert_allclose(colors[5], replay_mod._UNDEFINED_RGB)
    np.testing.assert_allclose(replay_mod.stability_color(0.05, 0.2), 0.5 * (red + yellow))
    with pytest.raises(ParameterError, match="full_scale"):
        replay_mod.stability_color(0.1, 0.0)


def test_stability_distance_is_the_drop_metric(drop: LandingResult) -> None:
    from uavland.stability import stability_history

    replay = Replay(drop.trajectory)
    tr = drop.trajectory
    history = stability_history(tr.time, tr.footpad_positions, tr.com)
    np.testing.assert_allclose(
        replay.stability_distances(), history.d_min[replay.sample_index], rtol=0, atol=1e-15
    )
    assert replay.stability_reference == pytest.approx(history.d_min.max(), rel=1e-12)
    assert history.d_min.min() == pytest.approx(drop.metrics["min_stability_distance_m"])


def test_support_polygons_follow_the_contacts(drop: LandingResult) -> None:
    from uavland.stability import convex_hull_ccw

    replay = Replay(drop.trajectory)
    tr = drop.trajectory
    active = tr.contact_active
    polygons = replay.support_polygons()
    assert polygons and polygons[0].start > 0  # in the air first: no polygon
    step = drop.terrain
    assert isinstance(step, Step)
    radii = np.array([f.radius for f in drop.vehicle.footpads])
    for polygon in polygons:
        feet = list(polygon.footpads)
        assert np.all(active[polygon.start : polygon.stop, feet])
        assert not np.any(np.delete(active[polygon.start : polygon.stop], feet, axis=1))
        soles = (
            tr.footpad_positions[polygon.start] - radii[:, None] * tr.contact_normal[polygon.start]
        )
        if len(feet) >= 3:
            np.testing.assert_allclose(
                polygon.hull, convex_hull_ccw(soles[feet, :2]), rtol=0, atol=1e-12
            )
        # On the ground: the step cuts the polygon at its edge, each piece flat on its tread.
        area = 0.0
        for piece in polygon.pieces:
            z = piece[:, 2] - replay_mod.GROUND_LIFT_M
            np.testing.assert_allclose(z, z[0], atol=1e-12)
            s = step.signed_distance(piece[:, 0], piece[:, 1])
            assert z[0] == pytest.approx(0.05 if s.mean() > 0 else 0.0)
            x, y = piece[:, 0], piece[:, 1]
            area += 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        x, y = polygon.hull[:, 0], polygon.hull[:, 1]
        hull_area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        assert area == pytest.approx(hull_area, rel=1e-9)
    k_017 = 170  # t = 0.17 s: all four footpads on the ground
    (shown,) = [p for p in polygons if p.start <= k_017 < p.stop]
    assert shown.footpads == (0, 1, 2, 3) and len(shown.pieces) == 2


def test_page_shows_each_polygon_while_it_holds(page: str, drop: LandingResult) -> None:
    replay = Replay(drop.trajectory)
    clips = _clips(_commands(page))
    t = drop.trajectory.time - drop.trajectory.time[0]
    colors = replay_mod.stability_color(replay._d, replay.stability_reference)
    for k, polygon in enumerate(replay.support_polygons()):
        clip = clips[f"{ROOT_PATH}/support/{k}"]
        times, shown = _times(clip, ".visible"), _track(clip, "visible")
        for i in (polygon.start, polygon.stop - 1, polygon.start - 1, polygon.stop):
            if 0 <= i < t.size:
                at = int(np.searchsorted(times, t[i] + 1e-9, side="right") - 1)  # discrete
                assert bool(shown[max(at, 0)]) == (polygon.start <= i < polygon.stop), (k, i)
        color_track = next(tr for tr in clip["tracks"] if tr["name"].endswith(".material.color"))
        uuid = color_track["name"].split(".")[0]
        fill = next(
            c
            for c in _of_type(_commands(page), "set_object")
            if c["path"] == f"{ROOT_PATH}/support/{k}/fill"
        )
        assert fill["object"]["object"]["uuid"] == uuid  # the track colours this polygon
        times = _times(clip, uuid + ".material.color")
        samples = np.round(times * 1e3).astype(int)
        np.testing.assert_allclose(_track(clip, "color"), colors[samples], atol=1e-6)


def test_com_marker_and_plumb_line(drop: LandingResult) -> None:
    replay = Replay(drop.trajectory)
    commands = _commands(replay.static_html())
    clips = _clips(commands)
    com = drop.trajectory.com[replay.sample_index]
    np.testing.assert_allclose(_track(clips[f"{ROOT_PATH}/com/marker"], "position"), com, atol=1e-6)
    plumb = clips[f"{ROOT_PATH}/com/plumb"]
    ground = drop.terrain.height(com[:, 0], com[:, 1]) + replay_mod.GROUND_LIFT_M
    np.testing.assert_allclose(
        _track(plumb, "position"), np.column_stack([com[:, :2], ground]), atol=1e-6
    )
    np.testing.assert_allclose(_track(plumb, "scale")[:, 1], com[:, 2] - ground, atol=1e-6)
    static = {c["path"]: _matrix(c) for c in _of_type(commands, "set_transform")}
    # The node's y (the line's axis) is the world's z: the line is vertical (along gravity).
    np.testing.assert_allclose(static[f"{ROOT_PATH}/com/plumb"][:3, 1], [0, 0, 1], atol=1e-15)


def test_camera_frames_the_run(drop: LandingResult) -> None:
    replay = Replay(drop.trajectory)
    commands = _commands(replay.static_html())
    centre, camera = replay.view()
    static = {c["path"]: _matrix(c) for c in _of_type(commands, "set_transform")}
    np.testing.assert_allclose(static[ROOT_PATH][:3, 3], -centre, atol=1e-12)
    (prop,) = [
        c
        for c in _of_type(commands, "set_property")
        if c["path"] == "/Cameras/default/rotated/<object>"
    ]
    np.testing.assert_allclose(prop["value"], [camera[0], camera[2], -camera[1]], atol=1e-12)
    # Every joint over the run is in the view, and the vehicle fills most of its height.
    half_fov = math.radians(replay_mod.CAMERA_FOV_DEG / 2)
    points = replay.joint_placements()[:, 1:, :3, 3].reshape(-1, 3) - centre
    rays = points - camera
    cos = rays @ (-camera) / (np.linalg.norm(rays, axis=1) * np.linalg.norm(camera))
    angles = np.arccos(np.clip(cos, -1, 1))
    assert angles.max() < half_fov
    assert angles.max() > 0.35 * half_fov  # not left small


def test_page_readout(page: str, saved: Path) -> None:
    for element in ("uavland-time", "uavland-speed", "uavland-d", "uavland-slider"):
        assert f'id="{element}"' in page
    text = re.search(r'<script id="uavland-data" type="application/json">(.*?)</script>', page)
    assert text is not None
    data = json.loads(text.group(1))
    replay = Replay.from_file(saved)
    assert data == json.loads(json.dumps(replay.overlay_data()))
    assert data["speed"] == 1.0 and len(data["keys"]) == len(data["d"]) == replay.n_frames
    assert data["duration"] == pytest.approx(DURATION_S)
    assert [s[2] for s in data["support"]] == [len(p.footpads) for p in replay.support_polygons()]
    assert "0.1 m = " in data["legend"]  # the arrows' scale


def test_without_the_criterion(drop: LandingResult) -> None:
    replay = Replay(drop.trajectory, stability=False, forces=False)
    commands = _commands(replay.static_html())
    drawn = {c["path"] for c in _of_type(commands, "set_object")}
    assert not any("/com/" in p or "/support/" in p or "/forces/" in p for p in drawn)
    assert replay.overlay_data()["stability"] is False


def test_without_terrain_the_polygon_lies_on_the_soles(saved: Path) -> None:
    tr = Trajectory.load(saved)
    tr.meta["terrain_spec"] = None
    replay = Replay(tr)
    radii = np.array([f.radius for f in replay.vehicle.footpads])
    for polygon in replay.support_polygons():
        (piece,) = polygon.pieces
        soles = (
            tr.footpad_positions[polygon.start] - radii[:, None] * tr.contact_normal[polygon.start]
        )
        lowest = soles[list(polygon.footpads), 2].min()
        np.testing.assert_allclose(piece[:, 2], lowest + replay_mod.GROUND_LIFT_M, atol=1e-12)


def test_repr_html_is_an_iframe_of_the_page(drop: LandingResult) -> None:
    import html

    replay = Replay(drop.trajectory, stride=10)
    out = replay._repr_html_()
    match = re.fullmatch(r'<div [^>]*><iframe srcdoc="([^"]*)" [^>]*></iframe></div>', out)
    assert match is not None
    page = html.unescape(match.group(1))
    assert page.startswith("<!DOCTYPE html>") and 'id="uavland-readout"' in page
    assert len(_commands(page)) == len(_commands(replay.static_html()))


# ------------------------------------------------------------------------------------------
# terrain geometry
# ------------------------------------------------------------------------------------------


def _top_corners(part: replay_mod.TerrainPart) -> np.ndarray:
    assert part.box is not None
    sx, sy, sz = part.box / 2.0
    local = np.array([[x, y, sz, 1.0] for x in (-sx, sx) for y in (-sy, sy)])
    return (part.transform @ local.T).T[:, :3]


def test_flat_ground_is_a_slab_with_its_top_at_the_height() -> None:
    (part,) = terrain_parts(Flat(base_height=0.3), (1.0, -2.0), 1.5)
    corners = _top_corners(part)
    np.testing.assert_allclose(corners[:, 2], 0.3, rtol=0, atol=GEOMETRY_TOL)
    np.testing.assert_allclose(corners[:, :2].min(axis=0), [-0.5, -3.5], atol=GEOMETRY_TOL)


@pytest.mark.parametrize("direction_deg", [90.0, 30.0])
def test_step_is_two_slabs_meeting_at_the_edge(direction_deg: float) -> None:
    terrain = Step(step_height=0.05, edge=0.2, direction_deg=direction_deg)
    parts = terrain_parts(terrain, (0.1, 0.3), 1.0)
    assert [p.name for p in parts] == ["tread_lower", "tread_upper"]
    for part, height in zip(parts, (0.0, 0.05), strict=True):
        corners = _top_corners(part)
        np.testing.assert_allclose(corners[:, 2], height, rtol=0, atol=GEOMETRY_TOL)
        s = terrain.signed_distance(corners[:, 0], corners[:, 1])
        # Two corners of each top face lie on the edge line; the others on the tread's side.
        assert np.sum(np.abs(s) < 1e-12) == 2
        assert np.all(s <= 1e-12) if height == 0.0 else np.all(s >= -1e-12)
    bottoms = [p.transform[2, 3] - p.box[2] / 2 for p in parts]  # type: ignore[index]
    np.testing.assert_allclose(bottoms, -replay_mod.TERRAIN_THICKNESS_M, atol=GEOMETRY_TOL)


def test_a_step_away_from_the_region_is_one_slab() -> None:
    parts = terrain_parts(Step(step_height=0.1, edge=5.0), (0.0, 0.0), 1.0)
    assert [p.name for p in parts] == ["tread_lower"]


@pytest.mark.parametrize("angle_deg", [10.0, -25.0])
def test_slope_is_a_slab_whose_top_lies_in_the_plane(angle_deg: float) -> None:
    terrain = Slope(angle_deg=angle_deg, direction_deg=60.0, base_height=0.1)
    (part,) = terrain_parts(terrain, (0.3, -0.2), 1.2)
    corners = _top_corners(part)
    heights = terrain.height(corners[:, 0], corners[:, 1])
    np.testing.assert_allclose(corners[:, 2], heights, rtol=0, atol=GEOMETRY_TOL)
    np.testing.assert_allclose(part.transform[:3, 2], terrain.normal(0.0, 0.0), atol=1e-15)


def test_heightfield_and_compound_are_meshes_on_the_height_map() -> None:
    field = Heightfield.random(3, extent_m=1.0, resolution_m=0.05, amplitude_m=0.02)
    compound = Compound.step_on_slope(0.05, 10.0)
    for terrain in (field, compound):
        (part,) = terrain_parts(terrain, (0.0, 0.0), 0.8)
        assert part.vertices is not None and part.faces is not None and part.normals is not None
        v = part.vertices
        np.testing.assert_allclose(v[:, 2], terrain.height(v[:, 0], v[:, 1]), atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(part.normals, axis=1), 1.0, atol=1e-12)
        assert part.faces.min() == 0 and part.faces.max() == len(v) - 1
    (part,) = terrain_parts(field, (0.0, 0.0), 0.8)
    assert part.vertices is not None and len(part.vertices) == field.x.size * field.y.size


def test_terrain_region_must_be_positive() -> None:
    with pytest.raises(ParameterError, match="half_size"):
        terrain_parts(Flat(), (0.0, 0.0), 0.0)


# ------------------------------------------------------------------------------------------
# missing meshcat
# ------------------------------------------------------------------------------------------


def test_missing_meshcat_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(ParameterError, match=re.escape(INSTALL_HINT)):
        import_meshcat()


# ------------------------------------------------------------------------------------------
# command line
# ------------------------------------------------------------------------------------------


def _one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {lines!r}"
    assert lines[0].startswith("uavland: ")
    return lines[0]


def test_cli_replay_writes_the_html_next_to_the_npz(
    saved: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    npz = tmp_path / "copy.npz"
    npz.write_bytes(saved.read_bytes())
    assert main(["replay", str(npz)]) == EXIT_OK
    out = capsys.readouterr().out.strip()
    assert out == str(tmp_path / "copy.html")
    assert len(_clips(_commands(Path(out).read_text()))) > 0


def test_cli_replay_html(saved: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "sub" / "out.html"
    assert main(["replay", str(saved), "--html", str(target)]) == EXIT_OK
    assert capsys.readouterr().out.strip() == str(target)
    assert target.is_file()


def test_cli_replay_stride_speed_and_forces(
    saved: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    full, thin = tmp_path / "full.html", tmp_path / "thin.html"
    assert main(["replay", str(saved), "--html", str(full), "--tolerance", "0"]) == EXIT_OK
    args = ["--stride", "10", "--speed", "0.5", "--no-forces", "--no-stability"]
    assert main(["replay", str(saved), *args, "--tolerance", "0", "--html", str(thin)]) == 0
    capsys.readouterr()
    clips_full = _clips(_commands(full.read_text()))
    clips_thin = _clips(_commands(thin.read_text()))
    n = len(Trajectory.load(saved))
    expected = len(range(0, n, 10)) + (0 if (n - 1) % 10 == 0 else 1)  # the last one always
    body = f"{ROOT_PATH}/vehicle/root_joint"
    assert len(_track(clips_thin[body], "position")) == expected
    assert len(_track(clips_full[body], "position")) == n
    assert clips_thin[body]["fps"] == pytest.approx(0.5 * clips_full[body]["fps"])
    assert not any("/forces/" in k or "/com/" in k or "/support/" in k for k in clips_thin)
    assert any("/forces/" in k for k in clips_full) and any("/support/" in k for k in clips_full)
    # ten times fewer keyframes; the viewer's bundle (~0.9 MB) is in both pages
    assert thin.stat().st_size < full.stat().st_size
    # The default tolerance keeps fewer keyframes than every sample.
    default = tmp_path / "default.html"
    assert main(["replay", str(saved), "--html", str(default), "--fps", "60"]) == EXIT_OK
    clip = _clips(_commands(default.read_text()))[body]
    assert len(_track(clip, "position")) < n
    assert default.stat().st_size < full.stat().st_size


@pytest.mark.parametrize(
    ("option", "value"), [("--fps", "0"), ("--tolerance", "-1"), ("--speed", "nan")]
)
def test_cli_replay_refuses_bad_rates(
    saved: Path, option: str, value: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "never.html"
    assert main(["replay", str(saved), option, value, "--html", str(target)]) == EXIT_BAD_INPUT
    assert option.lstrip("-") in _one_line_error(capsys.readouterr().err)
    assert not target.exists()


@pytest.mark.parametrize("stride", ["0", "-2", "x"])
def test_cli_replay_refuses_a_bad_stride(
    saved: Path, stride: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as info:
        main(["replay", str(saved), "--stride", stride])
    assert info.value.code == EXIT_BAD_INPUT
    assert "--stride" in capsys.readouterr().err


def test_cli_replay_open_prints_the_url(
    saved: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    calls: list[str] = []
    monkeypatch.setattr(
        Replay, "open", lambda self, zmq_url=None, host="": "http://127.0.0.1:7000/static/"
    )
    monkeypatch.setattr(Replay, "close", lambda self: calls.append("close"))
    monkeypatch.setattr(replay_mod, "wait_for_interrupt", lambda: calls.append("wait"))
    assert main(["replay", str(saved), "--open"]) == EXIT_OK
    assert capsys.readouterr().out.strip() == "http://127.0.0.1:7000/static/"
    assert calls == ["wait", "close"]
    assert not saved.with_suffix(".html").exists()  # --open alone writes no file


@pytest.mark.parametrize("content", [b"not a trajectory", None])
def test_cli_replay_of_a_non_trajectory_is_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes | None
) -> None:
    bad = tmp_path / "bogus.npz"
    if content is not None:
        bad.write_bytes(content)
    assert main(["replay", str(bad)]) == EXIT_BAD_INPUT
    assert str(bad) in _one_line_error(capsys.readouterr().err)


def test_cli_replay_of_another_npz_is_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    other = tmp_path / "grid.npz"
    np.savez(other, x=np.arange(3.0))
    assert main(["replay", str(other)]) == EXIT_BAD_INPUT
    assert str(other) in _one_line_error(capsys.readouterr().err)


def test_cli_replay_without_metadata_is_bad_input(
    saved: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    loaded = Trajectory.load(saved)
    bare = Trajectory({k: getattr(loaded, k) for k in ARRAYS}, {}).save(tmp_path / "bare.npz")
    assert main(["replay", str(bare)]) == EXIT_BAD_INPUT
    message = _one_line_error(capsys.readouterr().err)
    assert str(bare) in message and "pass the Vehicle" in message


def test_a_server_that_does_not_start_is_a_failure(
    saved: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def refuse(*args: Any, **kwargs: Any) -> None:
        raise RuntimeError("the meshcat server process exited prematurely")

    monkeypatch.setattr(meshcat, "Visualizer", refuse)
    with pytest.raises(UavlandError, match="did not start"):
        Replay.from_file(saved).open()
    assert main(["replay", str(saved), "--open"]) == EXIT_FAILED
    assert "did not start" in _one_line_error(capsys.readouterr().err)


def test_cli_without_meshcat_is_bad_input(
    saved: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "meshcat", None)
    assert main(["replay", str(saved)]) == EXIT_BAD_INPUT
    assert INSTALL_HINT in _one_line_error(capsys.readouterr().err)
    argv = ["drop", "--terrain", "flat", "--duration", "0.05", "--html", str(tmp_path / "x.html")]
    assert main(argv) == EXIT_BAD_INPUT
    assert INSTALL_HINT in _one_line_error(capsys.readouterr().err)
    assert not (tmp_path / "x.html").exists()


def test_cli_drop_html(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "drop.html"
    argv = ["drop", "--terrain", "slope:5", "--duration", str(DURATION_S), "--html", str(target)]
    assert main([*argv, "--json"]) == EXIT_OK
    out = capsys.readouterr().out
    json.loads(out.strip().splitlines()[-1])  # the last line stays the JSON object
    commands = _commands(target.read_text())
    assert any(c["path"] == f"{ROOT_PATH}/terrain/plane" for c in _of_type(commands, "set_object"))
    clip = _clips(commands)[f"{ROOT_PATH}/vehicle/root_joint"]
    assert 2 < len(_track(clip, "position")) < N_SAMPLES  # decimated within the tolerance
    assert main(argv) == EXIT_OK
    assert f"replay: {target}" in capsys.readouterr().out
    assert main([*argv, "--html-stride", "4"]) == EXIT_OK
    clip = _clips(_commands(target.read_text()))[f"{ROOT_PATH}/vehicle/root_joint"]
    times = np.round(_times(clip, ".position") * 1e3).astype(int)  # [ms] = samples
    assert times[-1] == N_SAMPLES - 1 and set(times[:-1]) <= set(range(0, N_SAMPLES, 4))


# ------------------------------------------------------------------------------------------
# live viewer (optional)
# ------------------------------------------------------------------------------------------


def _can_listen() -> bool:
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.bind(("127.0.0.1", 0))
            s.listen(1)
    except OSError:
        return False
    return True


@pytest.mark.timeout(60)
def test_live_viewer_serves_the_scene(drop: LandingResult) -> None:
    if not _can_listen():
        pytest.skip("cannot open a local port for the Meshcat server")
    replay = Replay(drop.trajectory, stride=20)
    try:
        url = replay.open()
    except UavlandError as exc:
        replay.close()
        pytest.skip(f"the Meshcat server did not start: {exc}")
    with replay:
        assert url.startswith("http://127.0.0.1:")
        served = replay.viewer.static_html()  # Meshcat's own static page, from its server
        assert "MeshCat.Viewer" in served
        blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", served)
        from_server = [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]
        offline = _commands(replay.static_html())
        # The server's scene and the offline page's are the same commands (objects differ
        # only by their fresh UUIDs).
        assert sorted((c["type"], c["path"]) for c in from_server) == sorted(
            (c["type"], c["path"]) for c in offline
        )
        assert _clips(from_server) == _clips(offline)
        process = replay._server
        assert process is not None and process.poll() is None  # uavland's own server runs
    assert process.poll() is not None  # close() stopped the server
