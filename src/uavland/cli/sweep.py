"""The sweep commands: ``uavland boundary`` and ``uavland envelope``.

The sweep machinery (:mod:`uavland.sweep`) is imported when one of them runs, not when the
parser is built.

``uavland boundary --slopes START:STOP:STEP [--vy-range MIN:MAX] [--resolution MPS]
[--db results.sqlite] [--executor processes|dask] [--scheduler ADDRESS] [--json]`` and more:
``--mode grid`` and ``--mode monte-carlo`` for maps, ``--csv``, ``--plot``, ``--envelope``.
``uavland envelope build --db results.sqlite --out envelope.json`` and ``uavland envelope
query envelope.json --slope DEG --vy MPS``.
"""

from __future__ import annotations

import argparse
import logging
import math
import re
import sys
from pathlib import Path
from typing import Any

from uavland._outputs import check_output, plot_formats
from uavland._status import (
    EXIT_FAILED,
    EXIT_OK,
    EXIT_UNSAFE,
    emit_json,
    exit_status,
)
from uavland.cli._args import help_of
from uavland.constants import DEFAULT_DT


def _logging(quiet: bool) -> None:
    """Send the sweep's log to stderr (warnings only when quiet)."""
    logger = logging.getLogger("uavland.sweep")
    ours = [
        h
        for h in logger.handlers
        if getattr(h, "_uavland_cli", False) and isinstance(h, logging.StreamHandler)
    ]
    if ours:
        # This command's stderr, not that of an earlier command in the same process (set, not
        # setStream: that flushes the old stream, which may be closed).
        ours[0].stream = sys.stderr
    else:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("uavland: %(message)s"))
        handler._uavland_cli = True  # type: ignore[attr-defined]
        logger.addHandler(handler)
        logger.propagate = False
    logger.setLevel(logging.WARNING if quiet else logging.INFO)


def _positive(name: str, value: float | None, unit: str, allow_none: bool = False) -> None:
    from uavland.errors import ParameterError

    if value is None and allow_none:
        return
    if value is None or not (math.isfinite(value) and value > 0.0):
        raise ParameterError(name, f"must be > 0 [{unit}], got {value!r}")


def _majority_boundaries(pmap: Any) -> list[dict[str, Any]]:
    """Boundaries of P(stable) >= 0.5 on the Monte Carlo grid."""
    from uavland.sweep.lattice import EXCLUDED
    from uavland.sweep.results import summarise

    vys = pmap.vys_mps
    step = min(b - a for a, b in zip(vys, vys[1:], strict=False)) if len(vys) > 1 else 1.0
    p = pmap.probability
    out = []
    for i, s in enumerate(pmap.slopes_deg):
        known = {}
        for j, v in enumerate(vys):
            if math.isnan(p[i, j]):
                outcome = EXCLUDED if pmap.n_excluded[i, j] else "error"
            else:
                outcome = "stable" if p[i, j] >= 0.5 else "overturned"
            known[int(round(v / step))] = outcome
        out.append(
            summarise(s, known, step, (vys[0], vys[-1]), float(pmap.settings["vz_mps"])).to_dict()
        )
    return out


def cmd_boundary(args: argparse.Namespace) -> int:
    """``uavland boundary`` (Ctrl-C stops it; what was stored stays for the rerun)."""
    try:
        return _boundary(args)
    except KeyboardInterrupt as exc:
        where = (
            f"; the results so far are in {args.db}: rerun the same command to resume"
            if args.db
            else ""
        )
        print(f"uavland: {str(exc) or 'interrupted'}{where}", file=sys.stderr)
        return exit_status(exc)


def _boundary(args: argparse.Namespace) -> int:
    from uavland.errors import ParameterError
    from uavland.landing import LandingSpec
    from uavland.sweep.boundary import stability_boundary
    from uavland.sweep.grid import grid_speeds, stability_grid
    from uavland.sweep.lattice import range_from_spec, slopes_from_spec
    from uavland.sweep.montecarlo import parse_uncertain, stability_probability
    from uavland.sweep.options import SweepOptions

    quiet = args.quiet
    _logging(quiet)
    log = logging.getLogger("uavland.sweep")
    slopes = slopes_from_spec(args.slopes)
    vy_range = range_from_spec(args.vy_range)
    _positive("--resolution", args.resolution, "m/s")
    _positive("--timeout", args.timeout, "s", allow_none=True)
    _positive("--duration", args.duration, "s")
    _positive("--dt", args.dt, "s")
    if args.samples is not None and args.mode != "monte-carlo":
        raise ParameterError("--samples", f"needs --mode monte-carlo, got --mode {args.mode}")
    if args.uncertain and args.mode != "monte-carlo":
        raise ParameterError("--uncertain", f"needs --mode monte-carlo, got --mode {args.mode}")
    if args.envelope and args.mode != "search":
        raise ParameterError("--envelope", "is built from a boundary search (--mode search)")
    # Every output is checked before the sweep: a bad path is exit 2, not a traceback after it.
    if args.csv:
        check_output(args.csv, "--csv")
    if args.plot:
        check_output(args.plot, "--plot", plot_formats())
    if args.envelope:
        check_output(args.envelope, "--envelope", (".json",))
    if args.workers is not None and args.workers < 1:
        raise ParameterError("--workers", f"must be an integer >= 1, got {args.workers!r}")
    if not args.vz >= 0.0:
        raise ParameterError("--vz", f"must be a descent speed >= 0 [m/s], got {args.vz!r}")
    spec = LandingSpec(vz=args.vz, gear=args.gear, dt=args.dt, duration=args.duration)
    options = SweepOptions(
        executor=args.executor,
        workers=args.workers,
        scheduler=args.scheduler,
        db=args.db,
        retry_failed=args.retry_failed,
        timeout=args.timeout,
        progress=False if quiet else None,
    )
    common: dict[str, Any] = {
        "options": options,
        "simulate_excluded": args.simulate_excluded,
    }
    log.info(
        "%s: %d slopes %g to %g deg, vy %g to %g m/s, executor %s%s",
        args.mode,
        len(slopes),
        slopes[0],
        slopes[-1],
        vy_range[0],
        vy_range[1],
        args.executor,
        f", store {args.db}" if args.db else "",
    )
    result: Any
    if args.mode == "search":
        result = stability_boundary(
            spec,
            slopes,
            vy_range=vy_range,
            resolution=args.resolution,
            scan=args.scan,
            **common,
        )
        payload = result.to_dict()
    elif args.mode == "grid":
        step = args.vy_step if args.vy_step is not None else (args.scan or 0.25)
        _positive("--vy-step", step, "m/s")
        result = stability_grid(spec, slopes, grid_speeds(*vy_range, step), **common)
        payload = result.to_dict()
    else:
        step = args.vy_step if args.vy_step is not None else 1.0
        _positive("--vy-step", step, "m/s")
        samples = 32 if args.samples is None else args.samples
        result = stability_probability(
            spec,
            slopes,
            grid_speeds(*vy_range, step),
            uncertain=parse_uncertain(args.uncertain or []),
            samples=samples,
            seed=args.seed,
            **common,
        )
        payload = {"boundaries": _majority_boundaries(result), **result.to_dict()}
    stats = result.stats
    summary = stats.summary() + (f" (store {args.db})" if args.db else "")
    # The table goes to stdout (and is in the store) before any optional file is written.
    if args.json:
        print(summary, file=sys.stderr)
        emit_json(payload)
    elif args.mode == "search":
        print(result.format_table())
    elif args.mode == "grid":
        for b in payload["boundaries"]:
            print(f"{b['slope_deg']:6.2f} deg: stable {b['vy_min_mps']} to {b['vy_max_mps']} m/s")
    else:
        for c in payload["cells"]:
            if c["p_stable"] is not None:
                print(
                    f"{c['slope_deg']:6.2f} deg {c['vy_mps']:+7.2f} m/s: P(stable) "
                    f"{c['p_stable']:.3f} [{c['ci95_low']:.3f}, {c['ci95_high']:.3f}] "
                    f"({c['n_valid']} samples)"
                )
    sys.stdout.flush()
    if args.csv:
        result.to_csv(args.csv)
    if args.plot:
        result.plot(args.plot)
    if args.envelope:
        result.envelope().save(args.envelope)
    if not args.json:
        for name, path in (("csv", args.csv), ("plot", args.plot), ("envelope", args.envelope)):
            if path:
                print(f"{name}: {path}")
        print(summary)
    from uavland.sweep.landing import ERROR, TIMEOUT

    failed = {
        outcome: stats.ran[outcome] + stats.reused[outcome]
        for outcome in (ERROR, TIMEOUT)
        if stats.ran[outcome] + stats.reused[outcome]
    }
    if failed:
        # A sweep with failed tasks is failed work: its boundary may miss a transition.
        counts = ", ".join(f"{n} {outcome}" for outcome, n in failed.items())
        print(
            f"uavland: failed: {counts} of {stats.n_ran + stats.n_reused} tasks; the boundary "
            "may be wrong near them (the messages are in the log above and in the store; "
            "rerun with --retry-failed to run them again)",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return EXIT_OK


def cmd_envelope_build(args: argparse.Namespace) -> int:
    """``uavland envelope build``."""
    from uavland.errors import ParameterError
    from uavland.sweep.envelope import LandingEnvelope

    if not Path(args.db).is_file():
        raise ParameterError("--db", f"no such results store: {str(args.db)!r}")
    check_output(args.out, "--out", (".json",))
    env = LandingEnvelope.from_store(args.db, args.family, mirror=not args.no_mirror)
    env.save(args.out)
    payload = {"envelope": str(args.out), **env.to_dict()}
    if args.json:
        emit_json(payload)
        return EXIT_OK
    print(
        f"wrote {args.out}: {len(env.slopes_deg)} slopes {env.slopes_deg[0]:g} to "
        f"{env.slopes_deg[-1]:g} deg, family {env.meta.get('family', '')[:12]}"
    )
    return EXIT_OK


def cmd_envelope_query(args: argparse.Namespace) -> int:
    """``uavland envelope query``."""
    from uavland.sweep.envelope import LandingEnvelope

    env = LandingEnvelope.load(args.envelope)
    answer = env.query(args.slope, args.vy)
    status = EXIT_OK if answer.safe else EXIT_UNSAFE
    if args.json:
        emit_json(answer.to_dict())
        return status
    margin = "-" if answer.margin_mps is None else f"{answer.margin_mps:+.3f} m/s"
    verdict = "SAFE" if answer.safe else "UNSAFE"
    print(f"{verdict}: slope {args.slope:g} deg, vy {args.vy:+g} m/s; margin {margin}")
    print(f"  {answer.reason}")
    return status


def add_commands(sub: Any) -> None:
    """Register ``boundary`` and ``envelope`` on uavland's subparsers."""
    p = sub.add_parser(
        "boundary",
        help="stability boundary over slope and horizontal speed (paper Figure 10)",
        description="Search the stability boundary (every transition, to --resolution), or "
        "map a grid (--mode grid), or the probability of a stable landing over uncertain "
        "parameters (--mode monte-carlo). With --db the results are stored as they arrive "
        "and a rerun resumes.",
    )
    p.add_argument(
        "--slopes", required=True, help="slopes START:STOP:STEP (STOP included) or A,B,C [deg]"
    )
    p.add_argument("--vy-range", default="-15:15", help="horizontal speeds MIN:MAX [m/s]")
    _accept_negative_ranges(p)
    p.add_argument("--resolution", type=float, default=1e-3, help="bisection resolution [m/s]")
    p.add_argument(
        "--scan",
        type=float,
        default=None,
        help="safety scan step [m/s] (default 3 on three slopes or more, every other slope's "
        "half a step off; 0.25 on fewer): an island narrower than it that no scan point meets "
        "at any slope is missed",
    )
    p.add_argument(
        "--mode", choices=("search", "grid", "monte-carlo"), default="search", help="what to map"
    )
    p.add_argument("--vy-step", type=float, help="speed step of a grid [m/s]")
    p.add_argument("--samples", type=int, help="Monte Carlo parameter sets (default 32)")
    p.add_argument(
        "--uncertain",
        action="append",
        metavar="NAME=DIST",
        help="uncertain parameter, e.g. mu_s=uniform:0.6:1.0, mass=normal:16:1, "
        "vz=uniform:1.2:1.8 (repeatable)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the Monte Carlo draws")
    p.add_argument("--vz", type=float, default=1.5, help="descent speed at touchdown [m/s]")
    p.add_argument(
        "--gear", choices=("adaptive", "conventional"), default="adaptive", help="landing gear"
    )
    p.add_argument("--dt", type=float, default=DEFAULT_DT, help="time step [s]")
    p.add_argument("--duration", type=float, default=2.2, help="longest simulated time [s]")
    p.add_argument(
        "--simulate-excluded",
        action="store_true",
        help="simulate the points the paper excludes (|vy| tan alpha > vz, vy < 0)",
    )
    p.add_argument("--db", type=Path, help="results store (SQLite); a rerun resumes from it")
    p.add_argument("--retry-failed", action="store_true", help="rerun stored failures once")
    p.add_argument(
        "--executor", choices=("processes", "dask", "inline"), default="processes", help="where"
    )
    p.add_argument("--scheduler", help="Dask scheduler address tcp://HOST:PORT")
    p.add_argument("--workers", type=int, help="worker processes (default one per core)")
    p.add_argument(
        "--timeout", type=float, default=120.0, help="wall-clock budget of one simulation [s]"
    )
    p.add_argument("--csv", type=Path, help="write the table as CSV")
    p.add_argument("--plot", type=Path, help="write the Figure 10 plot (.png, .pdf, .svg)")
    p.add_argument("--envelope", type=Path, help="write the landing envelope (.json)")
    p.add_argument("--quiet", action="store_true", help="no progress bar, warnings only")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_boundary)

    p = sub.add_parser("envelope", help="landing envelope: build from a store, query")
    esub = p.add_subparsers(dest="envelope_command", metavar="ACTION", parser_class=type(p))
    e = esub.add_parser("build", help="build an envelope file from a results store")
    e.add_argument("--db", required=True, type=Path, help="results store (SQLite)")
    e.add_argument("--out", required=True, type=Path, help="envelope file to write (.json)")
    e.add_argument("--family", help="family key (or prefix) when the store holds several")
    e.add_argument("--no-mirror", action="store_true", help="do not answer negative slopes")
    e.add_argument("--json", action="store_true", help="print one JSON object")
    e.set_defaults(func=cmd_envelope_build)
    e = esub.add_parser("query", help="is a touchdown at (slope, vy) safe, and the margin")
    e.add_argument("envelope", type=Path, help="envelope file (.json)")
    e.add_argument("--slope", type=float, required=True, help="slope angle [deg]")
    e.add_argument("--vy", type=float, required=True, help="horizontal speed along +y [m/s]")
    e.add_argument("--json", action="store_true", help="print one JSON object")
    e.set_defaults(func=cmd_envelope_query)
    p.set_defaults(func=help_of(p))


def _accept_negative_ranges(parser: argparse.ArgumentParser) -> None:
    """Let ``--vy-range -15:15`` through: a value like ``-15:15`` is not an option.

    argparse takes an argument starting with '-' for an option unless it looks like a negative
    number; this widens "negative number" to negative ranges (``-15:15``, ``-3.5:-1``).
    """
    if hasattr(parser, "_negative_number_matcher"):
        parser._negative_number_matcher = re.compile(r"^-\d+$|^-\d*\.\d+$|^-[\d.]+:[-\d.:]*$")


__all__ = [
    "add_commands",
    "cmd_boundary",
    "cmd_envelope_build",
    "cmd_envelope_query",
]
