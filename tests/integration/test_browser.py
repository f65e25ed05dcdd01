"""Replay pages rendered by a real browser (headless Chromium): what the pixels show.

Skipped when no Chromium is installed (``.ci/run`` installs Debian's ``chromium``). The pages
are the self-contained HTML of ``Replay.save_html``: three.js draws them with WebGL, here
through Chromium's software rasteriser (SwiftShader), so no GPU is needed. A page is seeked
with its URL fragment (``#t=0.17``: simulated time since the first sample [s]; ``&video``
hides the controls, as in a video), and the screenshot's pixels are counted by colour: the
force arrows are magenta, the support polygon green while the vehicle is stable, the fuselage
and motors dark, colours found nowhere else in the scene (the ground is grey-green, the sky
blue, the legs light grey, the footpads blue, the absorbers orange).
"""

from __future__ import annotations

import base64
import re
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

from uavland.scenarios import LandingResult, drop_test
from uavland.terrain import Flat, Slope, Step

pytest.importorskip("meshcat")
mpimg = pytest.importorskip("matplotlib.image")
umsgpack = pytest.importorskip("umsgpack")

from uavland.viz.video import find_chromium  # noqa: E402

WIDTH, HEIGHT = 800, 600  # [px]
# What a broken page shows: the viewer's background alone, or a blank page. A rendered scene
# covers 42 % of the frame with the slope and the vehicle (seen; the camera frames the run); 5 %
# leaves room for camera and driver differences and is still far above what the readout and
# the controls alone cover.
MIN_SCENE_FRACTION = 0.05
COLOUR_THRESHOLD = 30  # [0-255] per channel, against the background of the same row
# The fuselage and the motors are the only dark objects (max channel < 90 of 255) near the
# image centre: 24 to 27 % of the central box seen; 1 % leaves room and still needs the
# vehicle in the middle of the view.
MIN_DARK_CENTRE_FRACTION = 0.01
# At 0.17 s the four footpads stand on the step: the four arrows cover 1.3 % of the frame and
# the polygon 4.3 % (seen); a quarter of that is still far above anything else of those
# colours (0 pixels of either in the page drawn without them).
MIN_ARROW_FRACTION = 0.003
MIN_POLYGON_FRACTION = 0.01
# Solo12's light grey meshes cover 25 % of the central quarter of the frame (seen).
MIN_SOLO_FRACTION = 0.05
#: Time of the check [s]: after touchdown (0.153 s), all four footpads on the step.
T_CHECK_S = 0.17
#: Longest a Chromium screenshot may take [s] (about 2 s seen).
CHROMIUM_TIMEOUT_S = 120

CHROMIUM = find_chromium()
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="no Chromium (apt-get install chromium)"
)

_FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    f"--window-size={WIDTH},{HEIGHT}",
    "--virtual-time-budget=3000",
)


def _screenshot(url: str, shot: Path) -> np.ndarray:
    done = subprocess.run(
        [str(CHROMIUM), *_FLAGS, f"--screenshot={shot}", url],
        capture_output=True,
        text=True,
        timeout=CHROMIUM_TIMEOUT_S,
    )
    assert done.returncode == 0 and shot.is_file(), done.stderr[-2000:]
    image = mpimg.imread(shot)[..., :3] * 255.0
    assert image.shape[:2] == (HEIGHT, WIDTH)
    return image


def _dom(url: str) -> str:
    done = subprocess.run(
        [str(CHROMIUM), *_FLAGS, "--dump-dom", url],
        capture_output=True,
        text=True,
        timeout=CHROMIUM_TIMEOUT_S,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def _magenta(image: np.ndarray) -> np.ndarray:
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (r > 180) & (b > 180) & (g < 100)


def _green(image: np.ndarray) -> np.ndarray:
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (g > 120) & (g - r > 60) & (g - b > 60)


def _dark_centre(image: np.ndarray) -> float:
    centre = image[HEIGHT // 3 : 2 * HEIGHT // 3, WIDTH // 3 : 2 * WIDTH // 3]
    return float((centre.max(axis=2) < 90).mean())


def _shows_the_criterion(image: np.ndarray) -> tuple[bool, str]:
    """Whether a frame shows the vehicle, the arrows and the support polygon (and the counts)."""
    arrows, polygon, dark = _magenta(image).mean(), _green(image).mean(), _dark_centre(image)
    counts = f"arrows {arrows:.3%}, polygon {polygon:.3%}, dark centre {dark:.3%}"
    ok = (
        arrows > MIN_ARROW_FRACTION
        and polygon > MIN_POLYGON_FRACTION
        and dark > MIN_DARK_CENTRE_FRACTION
    )
    return ok, counts


@pytest.fixture(scope="module")
def step_drop() -> LandingResult:
    return drop_test(None, Step(step_height=0.05), vz=1.5, duration=0.3)


@needs_chromium
def test_the_replay_page_draws_the_vehicle_on_its_terrain(tmp_path: Path) -> None:
    from uavland.viz.meshcat import Replay

    result = drop_test(None, Slope(angle_deg=10.0), vz=1.5, duration=0.4)
    page = Replay(result.trajectory, stride=10).save_html(tmp_path / "replay.html")
    image = _screenshot(page.as_uri(), tmp_path / "shot.png")
    background = image[:, :1, :]  # the left edge: the viewer's sky gradient, row by row
    scene = np.abs(image - background).max(axis=2) > COLOUR_THRESHOLD
    assert scene.mean() > MIN_SCENE_FRACTION, f"scene covers {scene.mean():.3%}"
    assert _dark_centre(image) > MIN_DARK_CENTRE_FRACTION, f"dark centre {_dark_centre(image):.3%}"


@needs_chromium
def test_at_0_17_s_the_vehicle_the_polygon_and_the_arrows_show(
    step_drop: LandingResult, tmp_path: Path
) -> None:
    from uavland.viz.meshcat import Replay

    replay = Replay(step_drop.trajectory, step_drop.vehicle, step_drop.terrain)
    page = replay.save_html(tmp_path / "replay.html")
    image = _screenshot(f"{page.as_uri()}#t={T_CHECK_S}&video", tmp_path / "shot.png")
    ok, counts = _shows_the_criterion(image)
    assert ok, counts
    # In the air (0.05 s) no footpad touches: no polygon, no force.
    air = _screenshot(f"{page.as_uri()}#t=0.05&video", tmp_path / "air.png")
    assert _magenta(air).mean() < MIN_ARROW_FRACTION / 10
    assert _green(air).mean() < MIN_POLYGON_FRACTION / 10
    # A page without the arrows and the criterion fails the same check.
    bare = Replay(
        step_drop.trajectory, step_drop.vehicle, step_drop.terrain, forces=False, stability=False
    ).save_html(tmp_path / "bare.html")
    image = _screenshot(f"{bare.as_uri()}#t={T_CHECK_S}&video", tmp_path / "bare.png")
    ok, counts = _shows_the_criterion(image)
    assert not ok, counts
    assert _magenta(image).mean() == 0.0 and _green(image).mean() == 0.0, counts
    assert _dark_centre(image) > MIN_DARK_CENTRE_FRACTION  # the vehicle is still there


@needs_chromium
def test_the_readout_shows_time_speed_and_stability_distance(
    step_drop: LandingResult, tmp_path: Path
) -> None:
    from uavland.viz.meshcat import Replay

    replay = Replay(step_drop.trajectory, step_drop.vehicle, step_drop.terrain, speed=0.25)
    page = replay.save_html(tmp_path / "replay.html")
    dom = _dom(f"{page.as_uri()}#t={T_CHECK_S}")

    def text(element: str) -> str:
        match = re.search(rf'id="{element}"[^>]*>([^<]*)<', dom)
        assert match is not None, element
        return match.group(1).strip()

    assert text("uavland-time") == f"t = {T_CHECK_S:.3f} s"
    assert text("uavland-speed") == "playback 0.25x (slow motion)"
    d = np.interp(T_CHECK_S, replay.keyframe_times, replay.stability_distances())
    assert text("uavland-d") == f"{d:+.3f} m"
    assert text("uavland-contacts") == "footpads in contact: 4 of 4"


@needs_chromium
def test_the_slider_and_the_play_button(step_drop: LandingResult, tmp_path: Path) -> None:
    """Driven through the DevTools protocol, as the video renderer drives the page."""
    from uavland.viz import video
    from uavland.viz.meshcat import Replay

    # A quarter of real time: the 0.3 s run plays in 1.2 s, slow enough for the clicks below.
    replay = Replay(step_drop.trajectory, step_drop.vehicle, step_drop.terrain, speed=0.25)
    page = replay.save_html(tmp_path / "replay.html")
    assert CHROMIUM is not None
    browser = video._DevTools(CHROMIUM, (WIDTH, HEIGHT), tmp_path / "profile")
    try:
        target = next(
            t["targetId"]
            for t in browser.send("Target.getTargets")["targetInfos"]
            if t["type"] == "page"
        )
        session = browser.send("Target.attachToTarget", {"targetId": target, "flatten": True})[
            "sessionId"
        ]
        browser.send("Page.enable", {}, session)
        browser.send("Page.navigate", {"url": page.as_uri()}, session)
        browser.wait_event("Page.loadEventFired", session)

        def js(expression: str) -> object:
            return video._evaluate(browser, session, expression)

        def readout() -> str:
            return str(js("document.getElementById('uavland-time').textContent"))

        js("window.uavlandReady")
        js(  # until the first playing ends
            "new Promise(function (ok) { var id = setInterval(function () {"
            " if (!viewer.animator.playing) { clearInterval(id); ok(true); } }, 50); })"
        )
        assert readout() == "t = 0.300 s"  # the last frame is held, not the first
        js(
            "(function () { var s = document.getElementById('uavland-slider');"
            " s.value = '0.17'; s.dispatchEvent(new Event('input'));"
            " s.dispatchEvent(new Event('change')); })()"
        )
        assert readout() == f"t = {T_CHECK_S:.3f} s"
        js("document.getElementById('uavland-play').click()")
        assert js("viewer.animator.playing") is True
        js("new Promise(function (ok) { setTimeout(ok, 50); })")
        assert T_CHECK_S < float(readout().split()[2]) <= 0.3  # plays on from the slider
        js("document.getElementById('uavland-play').click()")
        assert js("viewer.animator.playing") is False
    finally:
        browser.close()


@needs_chromium
@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_the_video_of_a_replay(step_drop: LandingResult, tmp_path: Path, suffix: str) -> None:
    imageio = pytest.importorskip("imageio.v2")
    if suffix == ".mp4":
        pytest.importorskip("imageio_ffmpeg")
    from uavland.cli import EXIT_OK, main

    saved = step_drop.trajectory.save(tmp_path / "run.npz")
    target = tmp_path / f"clip{suffix}"
    argv = ["replay", str(saved), "--video", str(target), "--video-size", "480x360"]
    assert main([*argv, "--fps", "10"]) == EXIT_OK
    assert not saved.with_suffix(".html").exists()  # --video alone writes no page
    frames = [np.asarray(f) for f in imageio.get_reader(str(target))]  # (its len is inf)
    assert len(frames) == 4  # 0, 0.1, 0.2, 0.3 s at 10 frames per second of real time
    assert all(np.asarray(f).shape[:2] == (360, 480) for f in frames)
    at_02 = np.asarray(frames[2])[..., :3].astype(float)  # t = 0.2 s: standing on the step
    assert _magenta(at_02).mean() > MIN_ARROW_FRACTION / 2  # lossy: a looser bound
    assert _green(at_02).mean() > MIN_POLYGON_FRACTION / 2


def _example_robot_data_share() -> Path:
    from uavland.errors import ModelError
    from uavland.robots import example_robot_data_dir

    try:
        return example_robot_data_dir().parent.parent  # .../share
    except ModelError:
        pytest.skip("example-robot-data is not installed")


@needs_chromium
def test_a_replay_of_solo12_renders_its_meshes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from uavland.robots import quadruped_urdf
    from uavland.vehicle.model import Vehicle
    from uavland.viz.meshcat import Replay

    # Pinocchio finds package:// meshes on ROS_PACKAGE_PATH (from_urdf has no package_dirs).
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(_example_robot_data_share()))
    path, feet = quadruped_urdf("solo12")
    solo = Vehicle.from_urdf(path, feet, 0.016)
    result = drop_test(solo, Flat(), vz=0.5, duration=0.05, dt=5e-5)  # solo needs < 1e-4 s
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # a mesh not drawn would warn
        replay = Replay(result.trajectory, solo, result.terrain)
        page = replay.save_html(tmp_path / "solo.html")
    meshes = [g for g in replay.visual_model.geometryObjects if str(g.meshPath).endswith(".stl")]
    assert len(meshes) == replay.visual_model.ngeoms == 17
    blobs = re.findall(r'uavlandCommand\("([A-Za-z0-9+/=]+)"\);', page.read_text())
    commands = [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]
    drawn = [c for c in commands if c["type"] == "set_object" and "/vehicle/" in c["path"]]
    kinds = [c["object"]["geometries"][0]["type"] for c in drawn]
    assert kinds == ["_meshfile"] * 17 and all(
        c["object"]["geometries"][0]["format"] == "stl" for c in drawn
    )
    image = _screenshot(f"{page.as_uri()}#t=0&video", tmp_path / "solo.png")
    # Solo's meshes are light grey (0.8 0.8 0.8): near-grey, bright pixels in the middle,
    # which neither the grey-green ground nor the blue sky has.
    centre = image[HEIGHT // 4 : 3 * HEIGHT // 4, WIDTH // 4 : 3 * WIDTH // 4]
    grey = (np.ptp(centre, axis=2) < 12) & (centre.min(axis=2) > 90)
    assert grey.mean() > MIN_SOLO_FRACTION, f"robot covers {grey.mean():.3%} of the centre"
