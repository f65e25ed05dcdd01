"""Unit tests of uavland.viz.video: what a video needs is checked before any work.

No browser is started here (tests/integration/test_browser.py renders videos): the checks of
the output path, the size, the encoder and Chromium, the frame times, and the command line's
refusals, which come before the replay is even built.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("meshcat")

from uavland.cli import EXIT_BAD_INPUT, main  # noqa: E402
from uavland.errors import ParameterError  # noqa: E402
from uavland.scenarios import drop_test  # noqa: E402
from uavland.terrain import Flat  # noqa: E402
from uavland.viz import meshcat as replay_mod  # noqa: E402
from uavland.viz import video  # noqa: E402


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> Path:
    result = drop_test(None, Flat(), vz=1.0, duration=0.05)
    return result.trajectory.save(tmp_path_factory.mktemp("video") / "run.npz")


def test_parse_size() -> None:
    assert video.parse_size("1280x720") == (1280, 720)
    assert video.parse_size("320X240") == (320, 240)
    for bad in ("1280", "axb", "1280x720x3", "8x8", "10000x100", "-640x480"):
        with pytest.raises(ParameterError) as info:
            video.parse_size(bad)
        assert info.value.field == "--video-size"


def test_frame_times() -> None:
    np.testing.assert_allclose(video.frame_times(0.11, 1.0, 30.0), np.r_[np.arange(4) / 30, 0.11])
    np.testing.assert_allclose(video.frame_times(0.1, 1.0, 30.0), np.arange(4) / 30)
    np.testing.assert_allclose(video.frame_times(0.1, 0.5, 10.0), [0.0, 0.05, 0.1])  # exact end
    assert video.frame_times(2.0, 1.0, 30.0).size == 61
    assert video.frame_times(2.0, 0.25, 30.0).size == 241  # slow motion: 8 s of video
    with pytest.raises(ParameterError, match="--fps"):
        video.frame_times(1.0, 1.0, 0.0)


@pytest.mark.parametrize(
    ("name", "size", "message"),
    [
        ("clip.avi", (640, 480), "must end in one of .mp4, .gif"),
        ("clip.mp4", (641, 480), "even sides"),
        ("clip.gif", (8, 480), "16 to 4096"),
    ],
)
def test_bad_outputs_are_refused(
    tmp_path: Path, name: str, size: tuple[int, int], message: str
) -> None:
    with pytest.raises(ParameterError, match=message):
        video.check_video_output(tmp_path / name, size)


def test_an_odd_gif_is_fine(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(video, "find_chromium", lambda name=None: "/usr/bin/chromium")
    assert video.check_video_output(tmp_path / "clip.gif", (321, 241)) == "/usr/bin/chromium"


@pytest.mark.parametrize(("module", "suffix"), [("imageio", ".mp4"), ("imageio_ffmpeg", ".mp4")])
def test_a_missing_encoder_says_what_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, module: str, suffix: str
) -> None:
    monkeypatch.setitem(sys.modules, module, None)
    if module == "imageio":
        monkeypatch.setitem(sys.modules, "imageio.v2", None)
    with pytest.raises(ParameterError, match=r"uavland\[video\]"):
        video.check_video_output(tmp_path / f"clip{suffix}")


def test_a_missing_chromium_says_what_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("imageio_ffmpeg")
    monkeypatch.setenv("UAVLAND_CHROMIUM", str(tmp_path / "no-such-chromium"))
    monkeypatch.setenv("PATH", str(tmp_path))  # no chromium on it
    assert video.find_chromium() is None
    with pytest.raises(ParameterError, match="apt-get install chromium"):
        video.check_video_output(tmp_path / "clip.mp4")


def test_find_chromium_takes_the_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fake = tmp_path / "my-chromium"
    fake.write_text("#!/bin/sh\n")
    fake.chmod(0o755)
    monkeypatch.setenv("UAVLAND_CHROMIUM", str(fake))
    assert video.find_chromium() == str(fake)
    assert video.find_chromium(str(fake)) == str(fake)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--video", "out.webm"], "must end in one of .mp4, .gif"),
        (["--video", "out.mp4", "--video-size", "640"], "WIDTHxHEIGHT"),
        (["--video", "out.mp4", "--video-size", "641x480"], "even sides"),
    ],
)
def test_cli_refuses_a_bad_video_before_the_work(
    saved: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    argv: list[str],
    message: str,
) -> None:
    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("the replay was built before the video's checks")

    monkeypatch.setattr(replay_mod.Replay, "__init__", never)
    monkeypatch.chdir(tmp_path)
    assert main(["replay", str(saved), *argv]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert err.startswith("uavland: ") and message in err and len(err.splitlines()) == 1
    assert not list(tmp_path.glob("out.*"))
    assert not saved.with_suffix(".html").exists()


def test_cli_without_chromium_is_bad_input(
    saved: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(video, "find_chromium", lambda name=None: None)
    monkeypatch.setattr(video, "import_imageio", lambda suffix=".mp4": None)
    target = tmp_path / "out.mp4"
    assert main(["replay", str(saved), "--video", str(target)]) == EXIT_BAD_INPUT
    assert "apt-get install chromium" in capsys.readouterr().err
    assert not target.exists()
