"""The ``uavland`` command line.

One command with subcommands; ``--json`` makes the last line printed one JSON object. Bad
input exits with status 2 and a one-line message naming the parameter, its value and the
allowed range; a failure of the work itself exits with status 1 and says why.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uavland._outputs import check_output, plot_formats
from uavland._status import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_UNSAFE,
    emit_json,
    exit_status,
    interruptible,
)
from uavland._version import __version__
from uavland.constants import DEFAULT_DT
from uavland.errors import AdaptationError, ModelError, ParameterError, UavlandError

#: Suffixes of a browser replay page.
HTML_SUFFIXES = (".html", ".htm")

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_UNSAFE",
    "build_parser",
    "main",
]


class _DefaultsFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows each option's default, except where there is none to show (None, a flag's False)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.default is False or action.help is None:
            return action.help
        return super()._get_help_string(action)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2.

    Its help shows every option's default (``uavland boundary --help`` documents them all).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", _DefaultsFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        """Print a one-line usage error and exit with status 2."""
        sys.stderr.write(f"uavland: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def _load_vehicle(args: argparse.Namespace) -> Any:
    from uavland.vehicle import Vehicle

    urdf = getattr(args, "urdf", None)
    if urdf:
        frames = [f for f in (args.contact_frames or "").split(",") if f]
        if not frames:
            raise ParameterError("--contact-frames", "is required with --urdf (comma-separated)")
        return Vehicle.from_urdf(urdf, contact_frames=frames, contact_radius=args.contact_radius)
    return Vehicle.paper(gear=args.gear)


def _cmd_info(args: argparse.Namespace) -> int:
    vehicle = _load_vehicle(args)
    info = vehicle.summary()
    if args.json:
        emit_json(info)
        return EXIT_OK
    print(f"{vehicle.name}  ({vehicle.gear} gear)   uavland {__version__}")
    print(f"nq = {vehicle.nq}, nv = {vehicle.nv}, total mass = {vehicle.total_mass:.6g} kg")
    print()
    print(f"{'Component':<16}{'Number':>8}{'Mass (each)/kg':>16}{'Total/kg':>10}")
    for row in info["mass_table"]:
        print(
            f"{row['component']:<16}{row['number']:>8}{row['mass_each_kg']:>16.4g}"
            f"{row['mass_total_kg']:>10.4g}"
        )
    print(f"{'Total':<16}{'':>8}{'':>16}{vehicle.total_mass:>10.4g}")
    print()
    print("Footpads at the nominal pose, paper body axes (X_b = -x, Y_b = y, Z_b down) [m]:")
    for name, pos in zip(info["footpads"], info["footpad_positions_body_m"], strict=True):
        print(f"  {name:<24} ({pos[0]:+.4f}, {pos[1]:+.4f}, {pos[2]:+.4f})")
    com = info["center_of_mass_body_m"]
    print(f"Centre of mass, uavland body axes [m]: ({com[0]:+.4f}, {com[1]:+.4f}, {com[2]:+.4f})")
    print(f"Joints ({len(info['joint_names'])}): {', '.join(info['joint_names']) or '(none)'}")
    return EXIT_OK


def _cmd_urdf(args: argparse.Namespace) -> int:
    from uavland.vehicle import save_urdf

    check_output(args.out, "--out", (".urdf",))
    path = save_urdf(args.out, gear=args.gear)
    print(f"wrote {path} ({args.gear} gear)")
    return EXIT_OK


def _cmd_adapt(args: argparse.Namespace) -> int:
    from uavland.gear import adapt
    from uavland.terrain import parse_terrain
    from uavland.vehicle import Vehicle

    terrain = parse_terrain(args.terrain)
    vehicle = Vehicle.paper()
    touchdown = _pair("--at", args.at)
    result = adapt(vehicle, terrain, touchdown)
    payload = {
        "terrain": args.terrain,
        "touchdown_xy_m": list(result.touchdown_xy),
        "base_height_m": result.base_height,
        "depth_changes_m": result.depth_changes.tolist(),
        "joint_targets_deg": np.degrees(result.joint_targets).tolist(),
        "slope_deg": result.slope_deg,
    }
    if args.json:
        emit_json(payload)
        return EXIT_OK
    print(f"Adaptive gear on {terrain.describe()}, touchdown at {touchdown} m:")
    print(f"  fuselage height {result.base_height:.4f} m, level")
    for i, (dh, q) in enumerate(zip(result.depth_changes, result.joint_targets, strict=True)):
        deg = np.degrees(q)
        print(
            f"  leg {i + 1}: H {'+' if dh >= 0 else '-'} {abs(dh):.4f} m   hip1 {deg[0]:+7.2f}  "
            f"hip2 {deg[1]:+7.2f}  knee {deg[2]:+7.2f} deg"
        )
    return EXIT_OK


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


def _cmd_warmup(args: argparse.Namespace) -> int:
    from uavland import _jitcache

    cold = _jitcache.is_cold()
    seconds = _jitcache.warmup()
    state = "compiled" if cold else "already compiled; loaded from the cache"
    if args.json:
        emit_json({"cold": cold, "wall_time_s": seconds})
    else:
        print(f"engine {state} in {seconds:.1f} s")
    return EXIT_OK


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from uavland.calibration import calibrate

    quiet = args.json or args.quiet
    result = calibrate(rounds=args.rounds, progress=None if quiet else print)
    payload = result.to_dict()
    if args.json:
        emit_json(payload)
        return EXIT_OK if result.converged else EXIT_FAILED
    print("fitted:")
    for name, value in result.fitted.items():
        print(f"  {name:<18} {value:.6g}")
    print("fitting set (model vs paper):")
    for name, value in result.figures.items():
        print(f"  {name:<34} {value:10.4g}  paper {payload['targets'][name]:g}")
    for note in result.notes:
        print(f"  note: {note}")
    print(
        f"{'converged' if result.converged else 'NOT converged'} after "
        f"{payload['evaluations']} evaluations in {result.wall_time_s:.1f} s"
    )
    return EXIT_OK if result.converged else EXIT_FAILED


def _cmd_validate(args: argparse.Namespace) -> int:
    from uavland.validation import format_rst, format_table, report, validate

    quiet = args.json or args.quiet
    if args.rst:
        check_output(args.rst, "--rst", (".rst", ".txt"))
    rows = validate(boundaries=not args.no_boundaries, progress=None if quiet else print)
    if args.rst:
        args.rst.parent.mkdir(parents=True, exist_ok=True)
        args.rst.write_text(format_rst(rows))
    payload = report(rows)
    if args.json:
        emit_json(payload)
        return EXIT_OK
    print(format_table(rows))
    print(
        f"held-out figures within the paper's 7 %: {payload['held_out_within_7_percent']} of "
        f"{payload['held_out']}"
    )
    return EXIT_OK


def _cmd_sensitivity(args: argparse.Namespace) -> int:
    import csv

    from uavland.sensitivity import boundary_sensitivity, format_sensitivity, parse_variation

    variations: dict[str, list[float]] = {}
    for text in args.vary:
        name, values = parse_variation(text)
        variations.setdefault(name, []).extend(values)

    def show(row: Any) -> None:
        found = "none" if row.boundary_mps is None else f"{row.boundary_mps:+.3f} m/s"
        what = "baseline" if row.parameter is None else f"{row.parameter} = {row.value:g}"
        print(f"  {what}: {found} ({row.wall_time_s:.1f} s)", file=sys.stderr, flush=True)

    baseline: dict[str, float] = {}
    for text in args.set:
        name, values = parse_variation(text)
        if len(values) != 1:
            raise ParameterError(name, f"--set takes one value, got {len(values)}")
        baseline[name] = values[0]
    if args.csv:
        check_output(args.csv, "--csv")
    rows = boundary_sensitivity(
        variations,
        baseline=baseline,
        slope_deg=args.slope,
        sign=-1 if args.negative else 1,
        gear=args.gear,
        vy_max=args.vy_max,
        resolution=args.resolution,
        workers=args.workers,
        progress=None if args.json else show,
    )
    # The table first (stdout), the optional file after it.
    if args.json:
        emit_json(
            {
                "slope_deg": args.slope,
                "baseline": baseline,
                "sign": -1 if args.negative else 1,
                "gear": args.gear,
                "vy_max_mps": args.vy_max,
                "resolution_mps": args.resolution,
                "rows": [row.to_dict() for row in rows],
            }
        )
    else:
        print(format_sensitivity(rows, args.vy_max, baseline))
    if args.csv:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        with args.csv.open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["parameter", "value", "boundary_mps", "adjusted", "wall_time_s"])
            for row in rows:
                writer.writerow(
                    [
                        row.parameter or "",
                        "" if row.value is None else row.value,
                        "" if row.boundary_mps is None else row.boundary_mps,
                        ";".join(f"{k}={v:g}" for k, v in row.adjusted.items()),
                        f"{row.wall_time_s:.3f}",
                    ]
                )
    return EXIT_OK


def _pair(name: str, text: str) -> tuple[float, float]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 2 or not all(math.isfinite(v) for v in values):
        raise ParameterError(name, f"must be 'X,Y' with finite numbers [m], got {text!r}")
    return values[0], values[1]


def _positive_int(text: str) -> int:
    """An argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``uavland`` command."""
    parser = _Parser(
        prog="uavland",
        description="Landing dynamics of multirotor UAVs with legged, adaptive landing gear.",
    )
    parser.add_argument("--version", action="version", version=f"uavland {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("info", help="print a summary of the vehicle model")
    p.add_argument(
        "--gear", choices=("adaptive", "conventional"), default="adaptive", help="landing gear"
    )
    p.add_argument("--urdf", help="summarise this URDF instead of the paper's UAV")
    p.add_argument("--contact-frames", help="comma-separated contact frame names (with --urdf)")
    p.add_argument("--contact-radius", type=float, default=0.0, help="contact sphere radius [m]")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_info)

    p = sub.add_parser("urdf", help="write the URDF of the paper's UAV")
    p.add_argument("--out", required=True, type=Path, help="output file")
    p.add_argument(
        "--gear", choices=("adaptive", "conventional"), default="adaptive", help="landing gear"
    )
    p.set_defaults(func=_cmd_urdf)

    p = sub.add_parser("adapt", help="leg adjustment for a terrain (paper section 3.1)")
    p.add_argument("--terrain", default="flat", help="flat | step:H | slope:DEG | ...")
    p.add_argument("--at", default="0,0", help="touchdown point X,Y of the body origin [m]")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_adapt)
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
        type=_positive_int,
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
        type=_positive_int,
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
    p = sub.add_parser("calibrate", help="fit the unknown parameters to the paper's fitting set")
    p.add_argument("--rounds", type=int, default=2, help="alternations of the 1-D fits")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_calibrate)

    p = sub.add_parser("validate", help="the paper's figures beside uavland's (the report)")
    p.add_argument("--no-boundaries", action="store_true", help="skip the boundary searches")
    p.add_argument("--rst", type=Path, help="also write the table as reStructuredText")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser(
        "sensitivity",
        help="the stability boundary at one slope, each parameter varied from the baseline",
    )
    p.add_argument(
        "--vary",
        action="append",
        required=True,
        metavar="NAME=V1,V2,...",
        help="a parameter (vehicle.<field>, friction.<field>, contact.<field>, absorber.<field>, "
        "servo.<field> or gravity) and its values; repeat for more parameters",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=V",
        help="set a parameter on the baseline first (the same names); repeat for more",
    )
    p.add_argument("--slope", type=float, default=0.0, help="slope [deg]")
    p.add_argument(
        "--negative", action="store_true", help="search towards negative vy instead of positive"
    )
    p.add_argument(
        "--gear", choices=("adaptive", "conventional"), default="adaptive", help="landing gear"
    )
    p.add_argument("--vy-max", type=float, default=6.0, help="highest |vy| searched [m/s]")
    p.add_argument("--resolution", type=float, default=0.01, help="bisection resolution [m/s]")
    p.add_argument("--workers", type=_positive_int, help="worker processes (default: all cores)")
    p.add_argument("--csv", type=Path, help="also write the rows as CSV")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_sensitivity)
    _add_sweep_commands(sub)
    return parser


def _add_sweep_commands(sub: Any) -> None:
    """``uavland boundary`` and ``uavland envelope`` (in :mod:`uavland.sweep.cli`)."""
    from uavland.sweep.cli import add_commands

    add_commands(sub)


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    """A warning as the command line shows it: one line, no source location."""
    print(f"uavland: warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] | None = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        with interruptible(), warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return func(args)
    except (ParameterError, AdaptationError, ModelError) as exc:
        # Out-of-range input, including a terrain beyond the gear's adaptation limits.
        print(f"uavland: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except UavlandError as exc:
        print(f"uavland: failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt as exc:
        # Ctrl-C, SIGTERM or SIGHUP (uavland._status): no traceback, 128 + the signal.
        print(f"uavland: {str(exc) or 'interrupted'}", file=sys.stderr)
        return exit_status(exc)
    except BrokenPipeError:
        # The reader of stdout went away (``uavland ... | head``): nothing more to say to it.
        # Point stdout at /dev/null so that the interpreter's final flush does not fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_FAILED


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
