"""A replay page rendered by a real browser (headless Chromium): the vehicle and the ground show.

Skipped when no Chromium is installed (``.ci/run`` installs Debian's ``chromium``). The page is
the self-contained HTML of ``Replay.save_html``: three.js draws it with WebGL, here through
Chromium's software rasteriser (SwiftShader), so no GPU is needed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from uavland.scenarios import drop_test
from uavland.terrain import Slope

pytest.importorskip("meshcat")
mpimg = pytest.importorskip("matplotlib.image")

WIDTH, HEIGHT = 800, 600  # [px]
# What a broken page shows: the viewer's background alone, or a blank page. A rendered scene
# covers 12 % of the frame with the slope and the vehicle (seen); 5 % leaves room for camera
# and driver differences and is still far above what the viewer's control bar alone covers
# (about 1 %).
MIN_SCENE_FRACTION = 0.05
# The fuselage and the motors are the only dark objects (max channel < 90 of 255) near the
# image centre, where the default camera looks: 5.6 % of the central box seen; the slope and
# the sky are bright.
MIN_DARK_CENTRE_FRACTION = 0.01
COLOUR_THRESHOLD = 30  # [0-255] per channel, against the background of the same row


def _chromium() -> str | None:
    for name in (os.environ.get("UAVLAND_CHROMIUM"), "chromium", "chromium-browser"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


@pytest.mark.skipif(_chromium() is None, reason="no Chromium (apt-get install chromium)")
def test_the_replay_page_draws_the_vehicle_on_its_terrain(tmp_path: Path) -> None:
    from uavland.viz.meshcat import Replay

    result = drop_test(None, Slope(angle_deg=10.0), vz=1.5, duration=0.4)
    page = Replay(result.trajectory, stride=10).save_html(tmp_path / "replay.html")
    shot = tmp_path / "shot.png"
    done = subprocess.run(
        [
            str(_chromium()),
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--use-angle=swiftshader",
            f"--window-size={WIDTH},{HEIGHT}",
            "--virtual-time-budget=3000",
            f"--screenshot={shot}",
            page.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0 and shot.is_file(), done.stderr[-2000:]
    image = mpimg.imread(shot)[..., :3] * 255.0
    assert image.shape[:2] == (HEIGHT, WIDTH)
    background = image[:, :1, :]  # the left edge: the viewer's sky gradient, row by row
    scene = np.abs(image - background).max(axis=2) > COLOUR_THRESHOLD
    assert scene.mean() > MIN_SCENE_FRACTION, f"scene covers {scene.mean():.3%}"
    centre = image[HEIGHT // 3 : 2 * HEIGHT // 3, WIDTH // 3 : 2 * WIDTH // 3]
    dark = centre.max(axis=2) < 90
    assert dark.mean() > MIN_DARK_CENTRE_FRACTION, f"dark centre {dark.mean():.3%}"
