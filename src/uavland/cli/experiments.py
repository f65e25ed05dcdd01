"""The paper's figures: ``uavland calibrate``, ``uavland validate``, ``uavland sensitivity``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from uavland._outputs import check_output
from uavland._status import EXIT_FAILED, EXIT_OK, emit_json
from uavland.cli._args import positive_int
from uavland.errors import ParameterError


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


def add_commands(sub: Any) -> None:
    """Register ``calibrate``, ``validate`` and ``sensitivity`` on uavland's subparsers."""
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
    p.add_argument("--workers", type=positive_int, help="worker processes (default: all cores)")
    p.add_argument("--csv", type=Path, help="also write the rows as CSV")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_sensitivity)
