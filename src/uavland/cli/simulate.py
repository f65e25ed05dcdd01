"""Running and replaying the engine: ``uavland drop``, ``uavland replay``, ``uavland warmup``."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from uavland._outputs import check_output, plot_formats
from uavland._status import EXIT_OK, emit_json
from uavland.cli._args import HTML_SUFFIXES, positive_int
from uavland.constants import DEFAULT_DT
from uavland.errors import ParameterError


def _cmd_drop(args: argparse.Namespace) -> int:
    from uavland.scenarios import drop_test
    from uavland.terrain import parse_terrain

    for name, value, lo in (("--duration", args.duration, 0.0), ("--dt", args.dt, 0.0)):
        if not (math.isfinite(value) and value > lo):
            raise ParameterError(name, f"must be > 0 [s], got {value!r}")
    if not (math.isfinite(args.vz) and args.vz >= 0.0):
        raise ParameterError("--vz", f"must be a descent speed >= 0 [m/s], got {args.vz!r}")
    terrain = parse_terrain(args.terrain)
    # Every output is checked before the simulation (a bad path is exit 2, not a traceback
    # after the work).
    if args.save:
        check_output(args.save, "--save", (".npz",))
    if args.plot:
        check_output(args.plot, "--plot", plot_formats())
    if args.html:
        from uavland.viz.meshcat import import_meshcat

        import_meshcat()  # fail before the simulation when meshcat is missing
        check_output(args.html, "--html", HTML_SUFFIXES)
    result = drop_test(
        None,
        terrain,
        vz=args.vz,
        vy=args.vy,
        gear=args.gear,
        duration=args.duration,
        dt=args.dt,
        start=args.start,
        log_rate=args.log_rate,
    )
    if args.save:
        result.trajectory.save(args.save)
    if args.plot:
        from uavland.viz.plots import plot_drop

        plot_drop(result, args.plot)
    if args.html:
        from uavland.viz.meshcat import Replay

        replay = Replay(
            result.trajectory,
            vehicle=result.vehicle,
            terrain=result.terrain,
            stride=args.html_stride,
        )
        html_path = replay.save_html(args.html)
        if not args.json:
            print(f"replay: {html_path}")
    m = result.metrics
    payload = {**result.settings, **m}
    if args.json:
        emit_json(payload)
        return EXIT_OK
    print(
        f"{args.gear} gear, {terrain.describe()}, descent {args.vz} m/s, horizontal "
        f"{args.vy} m/s, start: {args.start}"
    )
    td = m["touchdown_time_s"]
    print(f"  touchdown at {td:.3f} s" if td is not None else "  no touchdown")
    for i, (f, t) in enumerate(
        zip(m["peak_normal_force_n"], m["peak_normal_force_time_s"], strict=True)
    ):
        print(f"  leg {i + 1}: peak normal force {f:8.1f} N at {t:.3f} s")
    print(f"  lowest vertical velocity (paper sign) {m['min_vertical_velocity_mps']:+.3f} m/s")
    print(
        f"  steady roll {m['steady_roll_deg']:+.3f} deg, strokes "
        f"{[round(x, 4) for x in m['steady_stroke_m']]} m"
    )
    print(f"  steady total normal force {m['steady_total_normal_force_n']:.1f} N")
    verdict = f"OVERTURNED at {m['overturn_time_s']:.3f} s" if m["overturned"] else "stable"
    print(f"  {verdict}; minimum stability distance {m['min_stability_distance_m']:+.4f} m")
    print(
        f"  {m['steps']} steps in {m['wall_time_s']:.2f} s; energy balance error "
        f"{m['energy_balance_error_j']:.3g} J"
    )
    return EXIT_OK


def _cmd_replay(args: argparse.Namespace) -> int:
    from uavland.viz.meshcat import Replay, import_meshcat, wait_for_interrupt

    import_meshcat()
    if args.html is not None:
        check_output(args.html, "--html", HTML_SUFFIXES)
    chromium = size = None
    if args.video is not None:
        from uavland.viz.video import check_video_output, parse_size

        size = parse_size(args.video_size)
        chromium = check_video_output(args.video, size)  # before the work: path, tools
    replay = Replay.from_file(
        args.trajectory,
        stride=args.stride,
        speed=args.speed,
        fps=args.fps,
        tolerance=args.tolerance,
        forces=not args.no_forces,
        stability=not args.no_stability,
    )
    html = args.html
    if html is None and not args.open and args.video is None:
        html = args.trajectory.with_suffix(".html")
    if html is not None:
        print(replay.save_html(html))
    if args.video is not None and size is not None:
        print(replay.save_video(args.video, size=size, fps=args.fps, chromium=chromium))
    if args.open:
        with replay:
            print(replay.open(host=args.host), flush=True)
            print("serving the replay; Ctrl-C stops the viewer", file=sys.stderr)
            wait_for_interrupt()
    return EXIT_OK


def _compile_engine() -> float:
    """Compile (or load) every compiled function of the engine; return the time taken [s].

    Runs a short drop of the paper's UAV on a step and the stability criterion, so that later
    runs (and worker processes) load them from the cache.
    """
    import time

    import numpy as np

    from uavland import _jitcache
    from uavland.scenarios import drop_test
    from uavland.stability import stability_distance_fast
    from uavland.terrain import Step

    start = time.perf_counter()
    _jitcache.announce_if_cold()
    drop_test(None, Step(step_height=0.05), duration=0.01)
    square = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])  # [m]
    stability_distance_fast(square, 0.0, 0.0)
    return time.perf_counter() - start


def _cmd_warmup(args: argparse.Namespace) -> int:
    from uavland import _jitcache

    cold = _jitcache.is_cold()
    seconds = _compile_engine()
    state = "compiled" if cold else "already compiled; loaded from the cache"
    if args.json:
        emit_json({"cold": cold, "wall_time_s": seconds})
    else:
        print(f"engine {state} in {seconds:.1f} s")
    return EXIT_OK


def add_commands(sub: Any) -> None:
    """Register ``drop``, ``replay`` and ``warmup`` on uavland's subparsers."""
    p = sub.add_parser("drop", help="drop test / landing of the paper's UAV (section 3.2)")
    p.add_argument("--terrain", default="step:0.05", help="flat | step:H | slope:DEG | ...")
    p.add_argument("--vz", type=float, default=1.5, help="descent speed at touchdown [m/s]")
    p.add_argument("--vy", type=float, default=0.0, help="horizontal speed along +y [m/s]")
    p.add_argument(
        "--gear", choices=("adaptive", "conventional"), default="adaptive", help="landing gear"
    )
    p.add_argument("--duration", type=float, default=2.0, help="simulated time [s]")
    p.add_argument("--dt", type=float, default=DEFAULT_DT, help="time step [s]")
    p.add_argument(
        "--start",
        choices=("drop", "touchdown"),
        default="drop",
        help="free fall from h = vz^2/(2g), or footpads on the surface",
    )
    p.add_argument(
        "--log-rate",
        type=float,
        default=None,
        help="logging rate [Hz]; default 1 kHz, or the nearest rate below it that is a whole "
        "number of steps",
    )
    p.add_argument("--save", type=Path, help="save the trajectory (.npz)")
    p.add_argument("--plot", type=Path, help="save Figure 7-style curves (.png, .pdf)")
    p.add_argument("--html", type=Path, help="save a browser replay (self-contained .html)")
    p.add_argument(
        "--html-stride",
        type=positive_int,
        default=1,
        metavar="N",
        help="animate every N-th logged sample in the --html replay (a smaller page)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_drop)

    p = sub.add_parser("replay", help="replay a saved trajectory in a browser (Meshcat)")
    p.add_argument("trajectory", type=Path, help="a trajectory saved with --save (.npz)")
    p.add_argument(
        "--html", type=Path, help="write a self-contained .html file (default: next to the .npz)"
    )
    p.add_argument("--open", action="store_true", help="start a Meshcat server and print its URL")
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address the --open server listens on (another than 127.0.0.1 serves the replay "
        "to anyone who can reach it, with a warning; 0.0.0.0: every interface)",
    )
    p.add_argument(
        "--stride",
        type=positive_int,
        default=1,
        metavar="N",
        help="animate every N-th logged sample: N times fewer keyframes",
    )
    p.add_argument(
        "--speed",
        type=float,
        default=1.0,
        help="playback speed: 1 real time, 0.1 ten times slower",
    )
    p.add_argument(
        "--fps",
        type=float,
        default=30.0,
        help="display rate [frames per second of playback]: keyframes of the page, frames of "
        "the --video",
    )
    p.add_argument(
        "--tolerance",
        type=float,
        default=1e-3,
        metavar="M",
        help="largest distance of an animated point from its logged position between "
        "keyframes [m]; 0 keeps every sample",
    )
    p.add_argument("--no-forces", action="store_true", help="do not draw the contact forces")
    p.add_argument(
        "--no-stability",
        action="store_true",
        help="do not draw the support polygon, the centre of mass and the stability distance",
    )
    p.add_argument(
        "--video",
        type=Path,
        help="render a video (.mp4 or .gif) in headless Chromium (needs uavland[video])",
    )
    p.add_argument(
        "--video-size",
        default="1280x720",
        metavar="WxH",
        help="size of the --video [px] (even sides for .mp4)",
    )
    p.set_defaults(func=_cmd_replay)

    p = sub.add_parser(
        "warmup", help="compile the engine ahead of time (about 20 s once, then cached)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_warmup)
