#!/usr/bin/env python
"""The paper's stability map at scale: wall time, simulations, 1 process against all cores.

Run: ``python benchmarks/bench_boundary.py [--json] [--quick] [--slopes 0:20:0.5]``.

Measured, one after the other (never side by side: the machine has two cores):

A. **The paper's map** (section 4.3, Figure 10): slopes 0 to 20 deg by 0.5 deg, vy from -15
   to 15 m/s (both signs), resolution 1 mm/s, the adaptive gear at 1.5 m/s descent, with the
   default executor (local processes, one per core) and a fresh results store. Target: at most
   5 minutes, executor start-up included.
B. **1 process against all cores**, side by side on the same work: the map's slopes every
   ``--subset-step`` deg (2.5 by default), once with one worker process and once with the
   default executor, each with a fresh store: simulations, wall time, wall time per
   simulation, the tasks' own time per simulation, speed-up.
C. **What the early stops cost nothing of**: at every slope of A, the two ends of the
   bracket of its upper boundary are landed again with :func:`uavland.calibration.
   landing_is_stable` (landing_case's full 2.2 s run and its own criterion, no settling stop);
   the verdicts must agree. Its time per landing beside the sweep's shows what the early stops
   save; the simulations of A beside a brute-force grid on the same 1 mm/s lattice show what
   the search saves.

The last line with ``--json`` is one JSON object.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import math
import multiprocessing
import os
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from _common import header_lines, machine_info, now_iso, print_json, versions  # noqa: E402

from uavland.sweep import ProcessExecutor, ResultStore, stability_boundary  # noqa: E402
from uavland.sweep.boundary import slopes_from_spec  # noqa: E402
from uavland.sweep.landing import is_excluded  # noqa: E402

TARGET_S = 300.0


def timed_map(slopes: list[float], workers: int | None, db: Path, **kwargs: Any) -> dict[str, Any]:
    """One sweep on a fresh store: start-up, wall time, counts, per-simulation figures."""
    t0 = time.perf_counter()
    executor = ProcessExecutor(workers)
    startup = time.perf_counter() - t0
    try:
        result = stability_boundary(
            slopes_deg=slopes, executor=executor, db=db, progress=False, **kwargs
        )
    finally:
        executor.close()
    total = time.perf_counter() - t0
    stats = result.stats
    sims = stats.n_ran
    with ResultStore(db) as store:
        rows = list(store.rows())
    reasons = Counter(r.result.metrics.get("stop_reason", r.result.outcome) for r in rows)
    simulated = [r.result.metrics.get("simulated_time_s", 0.0) for r in rows]
    return {
        "workers": executor.workers,
        "slopes": len(slopes),
        "simulations": sims,
        "outcomes": dict(stats.ran),
        "startup_s": startup,
        "sweep_wall_s": stats.wall_time_s,
        "total_wall_s": total,
        "wall_per_simulation_ms": 1e3 * stats.wall_time_s / sims if sims else None,
        "task_time_per_simulation_ms": 1e3 * stats.task_time_s / sims if sims else None,
        "stop_reasons": dict(reasons),
        "mean_simulated_time_s": sum(simulated) / len(simulated) if simulated else None,
        "result": result,
    }


def _landing_case_verdict(args: tuple[float, float]) -> tuple[float, float, bool, float]:
    import warnings

    from uavland.calibration import landing_is_stable
    from uavland.errors import StableStepWarning
    from uavland.physics import Physics

    slope, vy = args
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StableStepWarning)
        stable = landing_is_stable(None, slope, vy, Physics.paper())
    return slope, vy, stable, time.perf_counter() - t0


def confirm(result: Any, workers: int) -> dict[str, Any]:
    """Re-land the upper boundary's bracket ends with landing_case (full duration)."""
    points = []
    for b in result.boundaries:
        ups = [t for t in b.transitions if t.below == "stable" and t.vy_below_mps >= 0.0]
        if ups:
            t = ups[0]
            points += [(b.slope_deg, t.vy_below_mps, True), (b.slope_deg, t.vy_above_mps, False)]
    ctx = multiprocessing.get_context("forkserver")
    t0 = time.perf_counter()
    with cf.ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        got = list(pool.map(_landing_case_verdict, [(s, v) for s, v, _ in points]))
    wall = time.perf_counter() - t0
    agree = sum(g[2] == p[2] for g, p in zip(got, points, strict=True))
    disagreements = [
        {"slope_deg": p[0], "vy_mps": p[1], "sweep_stable": p[2], "landing_case_stable": g[2]}
        for g, p in zip(got, points, strict=True)
        if g[2] != p[2]
    ]
    return {
        "points": len(points),
        "agree": agree,
        "disagreements": disagreements,
        "wall_s": wall,
        "landing_case_time_per_simulation_ms": 1e3 * sum(g[3] for g in got) / max(len(got), 1),
    }


def brute_force_count(slopes: list[float], lo: float, hi: float, res: float, vz: float) -> int:
    """Landings of a grid on the same lattice (excluded points left out, as the search does)."""
    n = 0
    k0, k1 = math.ceil(lo / res - 1e-9), math.floor(hi / res + 1e-9)
    for s in slopes:
        tan = math.tan(math.radians(s))
        edge = -vz / tan if tan > 0 else -math.inf
        first = max(k0, math.ceil(edge / res - 1e-9)) if tan > 0 else k0
        while first <= k1 and is_excluded(s, first * res, vz):
            first += 1
        n += k1 - first + 1
    return n


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slopes", default="0:20:0.5", help="slopes of the map [deg]")
    parser.add_argument("--subset-step", type=float, default=2.5, help="slopes of B [deg]")
    parser.add_argument("--resolution", type=float, default=1e-3, help="[m/s]")
    parser.add_argument("--quick", action="store_true", help="slopes 0:20:5, no part C")
    parser.add_argument("--no-confirm", action="store_true", help="skip part C")
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    args = parser.parse_args(argv)
    slopes = slopes_from_spec("0:20:5" if args.quick else args.slopes)
    subset = [s for s in slopes if abs(s / args.subset_step - round(s / args.subset_step)) < 1e-9]
    started = now_iso()
    machine, vers = machine_info(), versions()
    vy_range, vz = (-15.0, 15.0), 1.5
    with tempfile.TemporaryDirectory() as tmp:
        tmpdir = Path(tmp)
        full = timed_map(slopes, None, tmpdir / "a.sqlite", resolution=args.resolution)
        one = timed_map(subset, 1, tmpdir / "b1.sqlite", resolution=args.resolution)
        many = timed_map(subset, None, tmpdir / "bn.sqlite", resolution=args.resolution)
    result = full.pop("result")
    one.pop("result")
    many.pop("result")
    checks = None
    if not (args.quick or args.no_confirm):
        checks = confirm(result, full["workers"])
    brute = brute_force_count(slopes, *vy_range, args.resolution, vz)
    verdict = "PASS" if full["total_wall_s"] <= TARGET_S else "MISS"

    lines = [
        f"uavland boundary benchmark ({started})",
        *header_lines(machine, vers),
        "",
        f"A. the paper's map: {len(slopes)} slopes {slopes[0]:g} to {slopes[-1]:g} deg, vy "
        f"{vy_range[0]:g} to {vy_range[1]:g} m/s, resolution {args.resolution:g} m/s, adaptive "
        f"gear, vz {vz:g} m/s, {full['workers']} worker processes",
        f"   {full['simulations']} simulations ({full['outcomes']}) in "
        f"{full['total_wall_s']:.1f} s ({full['startup_s']:.1f} s start-up + "
        f"{full['sweep_wall_s']:.1f} s sweep): {verdict} (target <= {TARGET_S:g} s)",
        f"   {full['wall_per_simulation_ms']:.1f} ms of wall time per simulation; each one "
        f"{full['task_time_per_simulation_ms']:.1f} ms in its worker, "
        f"{full['mean_simulated_time_s']:.3f} s simulated of at most 2.2 s on average",
        f"   stops: {full['stop_reasons']}",
        f"   search: {full['simulations']} landings against {brute} for a grid on the same "
        f"1 mm/s lattice ({brute / max(full['simulations'], 1):.0f}x fewer)",
        "",
        f"B. 1 process against {many['workers']}, the same {len(subset)} slopes "
        f"({', '.join(f'{s:g}' for s in subset)} deg):",
        f"   {'':<22}{'simulations':>12}{'wall [s]':>10}{'wall/sim [ms]':>15}{'task/sim [ms]':>15}",
    ]
    for label, run in (("1 process", one), (f"{many['workers']} processes", many)):
        lines.append(
            f"   {label:<22}{run['simulations']:>12}{run['sweep_wall_s']:>10.1f}"
            f"{run['wall_per_simulation_ms']:>15.1f}{run['task_time_per_simulation_ms']:>15.1f}"
        )
    speedup = one["sweep_wall_s"] / many["sweep_wall_s"] if many["sweep_wall_s"] else None
    if speedup is not None:
        lines.append(f"   speed-up {speedup:.2f}x on {many['workers']} cores")
    if checks is not None:
        lines += [
            "",
            f"C. the upper boundary's bracket ends landed again with landing_case (2.2 s, no "
            f"settling stop): {checks['agree']} of {checks['points']} verdicts agree",
            f"   landing_case {checks['landing_case_time_per_simulation_ms']:.0f} ms per "
            f"landing against the sweep's {full['task_time_per_simulation_ms']:.0f} ms",
        ]
        for d in checks["disagreements"]:
            lines.append(f"   DISAGREES: {d}")
    print("\n".join(lines), flush=True)
    if args.json:
        print_json(
            {
                "benchmark": "bench_boundary",
                "date": started,
                "machine": machine,
                "versions": vers,
                "map": {**full, "slopes_deg": slopes, "target_s": TARGET_S, "verdict": verdict},
                "one_process": {**one, "slopes_deg": subset},
                "all_processes": {**many, "slopes_deg": subset},
                "speedup": speedup,
                "brute_force_landings": brute,
                "landing_case_check": checks,
                "boundaries": [b.to_dict() for b in result.boundaries],
            }
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
