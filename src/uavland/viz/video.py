"""Videos of replays for talks: the offline page's frames rendered by headless Chromium.

:func:`render_video` writes a :class:`~uavland.viz.meshcat.Replay`'s self-contained page to a
temporary folder, opens it in headless Chromium (WebGL through its software rasteriser, so no
GPU or display is needed), and for each video frame seeks the animation with the page's
``uavlandSeek(t)`` hook, waits until the frame is drawn and takes a screenshot, through the
DevTools protocol over a pipe (``--remote-debugging-pipe``: no port, no extra package). The
screenshots are encoded with imageio: .mp4 (H.264) with its ffmpeg plugin, .gif with Pillow.

Needs Chromium (``apt-get install chromium``; or name it in ``UAVLAND_CHROMIUM``) and imageio
with its ffmpeg plugin (``pip install 'uavland[video]'``); without them the functions raise a
:class:`~uavland.errors.ParameterError` saying what to install.
"""

from __future__ import annotations

import base64
import json
import math
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from uavland._outputs import check_output
from uavland.errors import ParameterError, UavlandError

if TYPE_CHECKING:
    from uavland.viz.meshcat import Replay

__all__ = [
    "CHROMIUM_HINT",
    "VIDEO_HINT",
    "VIDEO_SUFFIXES",
    "check_video_output",
    "find_chromium",
    "frame_times",
    "import_imageio",
    "parse_size",
    "render_video",
]

#: What to install for the encoder.
VIDEO_HINT = "pip install 'uavland[video]' (imageio with its ffmpeg plugin)"
#: What to install for the renderer.
CHROMIUM_HINT = "apt-get install chromium (or set UAVLAND_CHROMIUM to a Chromium executable)"
#: The video formats written.
VIDEO_SUFFIXES = (".mp4", ".gif")
#: Longest wait for Chromium to answer one DevTools command [s] (a loaded machine renders a
#: frame in well under a second; the page's first load parses 1 MB of script).
COMMAND_TIMEOUT_S = 120.0
#: Size limits of a video [px].
MIN_SIDE_PX, MAX_SIDE_PX = 16, 4096

#: Chromium's options: headless, WebGL in software (SwiftShader), a throw-away profile.
_CHROMIUM_FLAGS = (
    "--headless=new",
    "--no-sandbox",  # root in containers and CI
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--hide-scrollbars",
    "--mute-audio",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-extensions",
    "--remote-debugging-pipe",
)


#: Run as ``python -c``: puts the pipes' ends (its first two arguments) on fds 3 and 4, then
#: runs the rest of its arguments in its place.
_TRAMPOLINE = (
    "import fcntl, os, sys\n"
    "r, w = (fcntl.fcntl(int(fd), fcntl.F_DUPFD_CLOEXEC, 10) for fd in sys.argv[1:3])\n"
    "os.dup2(r, 3, inheritable=True)\n"
    "os.dup2(w, 4, inheritable=True)\n"
    "os.execv(sys.argv[3], sys.argv[3:])\n"
)


def find_chromium(name: str | None = None) -> str | None:
    """The Chromium executable: ``name``, ``$UAVLAND_CHROMIUM``, ``chromium`` or None."""
    for candidate in (name, os.environ.get("UAVLAND_CHROMIUM"), "chromium", "chromium-browser"):
        if candidate:
            found = shutil.which(candidate)
            if found:
                return found
    return None


def import_imageio(suffix: str = ".mp4") -> Any:
    """Import imageio (``imageio.v2``) and check its encoder for ``suffix``.

    Raises:
        ParameterError: imageio, its ffmpeg plugin (.mp4) or Pillow (.gif) is missing.
    """
    try:
        import imageio.v2 as imageio
    except ImportError as exc:
        raise ParameterError("--video", f"needs imageio: {VIDEO_HINT}") from exc
    try:
        if suffix == ".mp4":
            import imageio_ffmpeg

            imageio_ffmpeg.get_ffmpeg_exe()
        else:
            import PIL  # noqa: F401  (imageio writes GIFs with Pillow)
    except (ImportError, RuntimeError) as exc:
        what = "imageio's ffmpeg plugin" if suffix == ".mp4" else "Pillow"
        raise ParameterError("--video", f"needs {what}: {VIDEO_HINT}") from exc
    return imageio


def parse_size(text: str) -> tuple[int, int]:
    """``"1280x720"`` as ``(1280, 720)`` [px].

    Raises:
        ParameterError: Not WxH with both sides in [:data:`MIN_SIDE_PX`, :data:`MAX_SIDE_PX`].
    """
    parts = text.lower().split("x")
    try:
        width, height = (int(p) for p in parts)
    except ValueError:
        raise ParameterError(
            "--video-size", f"must be WIDTHxHEIGHT in pixels, got {text!r}"
        ) from None
    _check_size((width, height))
    return width, height


def _check_size(size: tuple[int, int]) -> None:
    for side in size:
        if not (isinstance(side, int) and MIN_SIDE_PX <= side <= MAX_SIDE_PX):
            raise ParameterError(
                "--video-size",
                f"sides must be {MIN_SIDE_PX} to {MAX_SIDE_PX} px, got {size[0]}x{size[1]}",
            )


def check_video_output(
    path: str | os.PathLike[str], size: tuple[int, int] = (1280, 720), chromium: str | None = None
) -> str:
    """Refuse, before any work, a video that could not be made; the Chromium executable.

    Checks the path (:func:`uavland._outputs.check_output`, .mp4 or .gif), the size (H.264's
    usual pixel format needs even sides), the encoder and Chromium.

    Raises:
        ParameterError: What is wrong, and for a missing program what to install.
    """
    p = check_output(path, "--video", VIDEO_SUFFIXES)
    _check_size(size)
    suffix = p.suffix.lower()
    if suffix == ".mp4" and (size[0] % 2 or size[1] % 2):
        raise ParameterError(
            "--video-size", f"must have even sides for .mp4 (H.264), got {size[0]}x{size[1]}"
        )
    import_imageio(suffix)
    found = find_chromium(chromium)
    if found is None:
        raise ParameterError("--video", f"needs Chromium to render the frames: {CHROMIUM_HINT}")
    return found


def frame_times(duration: float, speed: float, fps: float) -> np.ndarray:
    """Simulated times of a video's frames since the first sample [s].

    One frame every ``speed / fps`` simulated seconds (``fps`` frames per second of video,
    played at ``speed`` times real time), the last at ``duration``.
    """
    if not (math.isfinite(fps) and fps > 0.0):
        raise ParameterError("--fps", f"must be > 0 [1/s], got {fps!r}")
    step = speed / fps
    count = int(math.floor(duration / step + 1e-9))
    times = np.arange(count + 1) * step
    if duration - times[-1] > 1e-9:
        times = np.append(times, duration)
    return np.minimum(times, duration)


class _DevTools:
    """Chromium's DevTools protocol over ``--remote-debugging-pipe`` (fds 3 and 4).

    Messages are JSON objects, each followed by a NUL byte; replies carry the request's id.
    """

    def __init__(self, executable: str, size: tuple[int, int], profile: Path) -> None:
        to_browser_r, self._write = os.pipe()
        self._read, from_browser_w = os.pipe()
        self._log = tempfile.TemporaryFile()
        command = [
            executable,
            *_CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            "about:blank",
        ]
        # Chromium reads commands on fd 3 and writes replies on fd 4: a small Python
        # trampoline moves the pipes there and becomes Chromium (no pre-exec hook here). It
        # stays in this process group (Ctrl-C ends it too), and it ends when this process
        # does, however that happens: its end of the pipe closes.
        try:
            self.process = subprocess.Popen(
                [sys.executable, "-c", _TRAMPOLINE, str(to_browser_r), str(from_browser_w)]
                + command,
                stdin=subprocess.DEVNULL,
                stdout=self._log,
                stderr=self._log,
                pass_fds=(to_browser_r, from_browser_w),
            )
        finally:
            os.close(to_browser_r)
            os.close(from_browser_w)
        self._buffer = b""
        self._next_id = 0
        self.events: list[dict[str, Any]] = []

    def send(
        self, method: str, params: dict[str, Any] | None = None, session: str | None = None
    ) -> dict[str, Any]:
        """Run one command and return its result (raises UavlandError on an error)."""
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method, "params": params or {}}
        if session is not None:
            message["sessionId"] = session
        os.write(self._write, json.dumps(message).encode() + b"\0")
        while True:
            reply = self._receive()
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise UavlandError(f"Chromium refused {method}: {reply['error']}")
                return dict(reply.get("result", {}))
            self.events.append(reply)

    def wait_event(self, method: str, session: str | None = None) -> dict[str, Any]:
        """Wait for an event (kept ones first)."""
        while True:
            for i, event in enumerate(self.events):
                if event.get("method") == method and event.get("sessionId") == session:
                    return self.events.pop(i)
            self.events.append(self._receive())

    def _receive(self) -> dict[str, Any]:
        deadline = time.monotonic() + COMMAND_TIMEOUT_S
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            ready, _, _ = select.select([self._read], [], [], max(left, 0.0))
            if not ready:
                raise UavlandError(
                    f"Chromium did not answer within {COMMAND_TIMEOUT_S:.0f} s{self._reason()}"
                )
            chunk = os.read(self._read, 1 << 20)
            if not chunk:
                raise UavlandError(f"Chromium ended{self._reason()}")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return dict(json.loads(message))

    def _reason(self) -> str:
        self._log.seek(0)
        lines = self._log.read().decode(errors="replace").strip().splitlines()
        errors = [line for line in lines if "ERROR" in line or "FATAL" in line] or lines
        return f": {errors[-1][-300:]}" if errors else ""

    def close(self) -> None:
        """End Chromium (politely, then by its process id)."""
        if self.process.poll() is None:
            try:
                message = {"id": self._next_id + 1, "method": "Browser.close", "params": {}}
                os.write(self._write, json.dumps(message).encode() + b"\0")
                self.process.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                self.process.kill()
                self.process.wait(timeout=10)
        for fd in (self._read, self._write):
            try:
                os.close(fd)
            except OSError:
                pass
        self._log.close()


def render_video(
    replay: Replay,
    path: str | os.PathLike[str],
    *,
    size: tuple[int, int] = (1280, 720),
    fps: float = 30.0,
    chromium: str | None = None,
) -> Path:
    """Render a replay's page frame by frame in headless Chromium and encode the video.

    The video plays the run at the replay's :attr:`~uavland.viz.meshcat.Replay.speed`: a frame
    every ``speed / fps`` simulated seconds (:func:`frame_times`). Each frame shows the page
    as a browser does, with the readout (time, playback speed, stability distance) and without
    the controls.

    Args:
        replay: The replay.
        path: The video file: ``.mp4`` (H.264, even sides) or ``.gif``.
        size: Width and height [px].
        fps: Frames per second of video [1/s].
        chromium: Chromium's executable; default :func:`find_chromium`.

    Returns:
        The path written.

    Raises:
        ParameterError: A bad path, size or rate, or a missing program (what to install).
        UavlandError: Chromium failed to render the page.
    """
    out = Path(path)
    executable = check_video_output(out, size, chromium)
    times = frame_times(float(replay.keyframe_times[-1]), replay.speed, fps)
    imageio = import_imageio(out.suffix.lower())
    with tempfile.TemporaryDirectory(prefix="uavland-video-") as folder:
        page = replay.save_html(Path(folder) / "replay.html")
        browser = _DevTools(executable, size, Path(folder) / "profile")
        try:
            frames = _screenshots(browser, page, size, times)
            out.parent.mkdir(parents=True, exist_ok=True)
            if out.suffix.lower() == ".mp4":
                writer = imageio.get_writer(
                    str(out),
                    format="FFMPEG",
                    mode="I",
                    fps=fps,
                    codec="libx264",
                    pixelformat="yuv420p",
                    quality=8,
                    macro_block_size=2,
                    ffmpeg_log_level="error",
                )
                try:
                    for frame in frames:
                        writer.append_data(frame)
                finally:
                    writer.close()
            else:
                # Pillow's GIF frames last whole hundredths of a second.
                images = list(frames)
                imageio.mimwrite(str(out), images, format="GIF", duration=1000.0 / fps, loop=0)
        finally:
            browser.close()
    return out


def _screenshots(browser: _DevTools, page: Path, size: tuple[int, int], times: np.ndarray) -> Any:
    """Yield the frames (h, w, 3) uint8 at the simulated times."""
    import imageio.v2 as imageio

    targets = browser.send("Target.getTargets")["targetInfos"]
    target = next((t["targetId"] for t in targets if t.get("type") == "page"), None)
    if target is None:
        target = browser.send("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = browser.send("Target.attachToTarget", {"targetId": target, "flatten": True})[
        "sessionId"
    ]
    width, height = size
    browser.send(
        "Emulation.setDeviceMetricsOverride",
        {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
        session,
    )
    browser.send("Page.enable", {}, session)
    browser.send("Page.navigate", {"url": page.as_uri() + "#video"}, session)
    browser.wait_event("Page.loadEventFired", session)
    _evaluate(browser, session, "window.uavlandReady")
    _evaluate(browser, session, "window.uavlandVideoMode()")
    for t in times:
        _evaluate(browser, session, f"window.uavlandSeek({float(t)!r})")
        shot = browser.send("Page.captureScreenshot", {"format": "png"}, session)
        image = imageio.imread(base64.b64decode(shot["data"]), format="PNG")
        yield np.ascontiguousarray(np.asarray(image)[:height, :width, :3])


def _evaluate(browser: _DevTools, session: str, expression: str) -> Any:
    result = browser.send(
        "Runtime.evaluate",
        {"expression": expression, "awaitPromise": True, "returnByValue": True},
        session,
    )
    if "exceptionDetails" in result:
        details = result["exceptionDetails"]
        text = details.get("exception", {}).get("description") or details.get("text")
        raise UavlandError(f"the replay page failed in Chromium: {text}")
    return result.get("result", {}).get("value")
