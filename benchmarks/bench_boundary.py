#!/usr/bin/env python
"""The paper's stability map at scale: wall time, landings, profile, checks of its shortcuts.

Run: ``python benchmarks/bench_boundary.py [--json] [--quick] [--strict] [--slopes 0:20:0.5]``.

Measured one after the other (never side by side: the machine has two cores):

A. **The paper's map** (section 4.3, Figure 10): slopes 0 to 20 deg by 0.5 deg, vy from -15
   to 15 m/s, resolution 1 mm/s, the adaptive gear at 1.5 m/s descent, the default executor
   (local processes, one per core), a fresh results store, start-up included. Targets: at most
   10 s and at most 1000 landings.
A'. **The least any search lands**: the scan points and both lattice neighbours of every
   transition A resolved, from A's store: no search that keeps the scan and the resolution
   lands fewer, so their worker time over the workers bounds the map's wall time from below.
P. **Where a landing's time goes**: a seeded sample of A's landings, landed again in this
   process with the sweep's own code (:func:`uavland.sweep.landing.simulate_landing`), by
   piece: set-up, stepping, stop checks, the trajectory, the result. Target: everything but
   the stepping at most 10 % of the stepping.
B. **1 process against all cores**: the map's slopes every ``--subset-step`` deg, once with
   one worker and once with the default executor, each on a fresh store; and the paper's map
   itself once more on one worker, against A. Target: 1.8x, on both.
C. **The early verdicts**: every landing of A (and more, spread over the map, to at least
   1000), landed again for the full 2.2 s without the stable certificate: every verdict must
   be the same.
D. **The search against the exhaustive one**: the same map searched with the 0.25 m/s scan
   on every slope on its own (reusing A's store): every transition it finds must be among A's.
E. **Dask**: a subset of the map on a Dask LocalCluster against local processes, bit for bit;
   and the per-task overhead of each executor (tasks that cost nothing).

Landings run on speculation (a worker free while the search waits for a round's slowest landing
runs one the search will likely ask next: :mod:`uavland.sweep.runner`) count in the landings
run and the wall time; the search's own landings are those it asked. ``--no-speculate`` turns
speculation off, to compare.

``--strict`` exits with status 1 when a target is missed or a check fails. The last line with
``--json`` is one JSON object.
"""

from __future__ import annotations

import argparse
import os
import random
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from _common import header_lines, machine_info, now_iso, print_json, versions  # noqa: E402

from uavland.landing import LandingSpec  # noqa: E402
from uavland.sweep import (  # noqa: E402
    ProcessExecutor,
    ResultStore,
    Runner,
    SweepOptions,
    stability_boundary,
)
from uavland.sweep.boundary import (  # noqa: E402
    SearchSpec,
    default_scan,
    map_scans,
    map_search,
    prototype_task,
    slopes_from_spec,
)
from uavland.sweep.landing import simulate_landing  # noqa: E402
from uavland.sweep.progress import Progress  # noqa: E402
from uavland.sweep.tasks import FunctionTask, LandingTask  # noqa: E402

#: Targets of the issue: the map's wall time [s], its landings, the 1-to-2-process speed-up,
#: and what a landing may spend beside its stepping [fraction of the stepping].
TARGET_S = 10.0
TARGET_LANDINGS = 1000
TARGET_SPEEDUP = 1.8
TARGET_OVERHEAD = 0.10
#: Landings of part C at the least (the issue's held-out set).
HELD_OUT = 1000
#: Part D: lattice points landed around a transition the two searches place apart, at most,
#: and the margin landed beyond them [m/s].
FINE_POINTS = 60
FINE_MARGIN_MPS = 0.002
#: Landings of part P's sample, and of part E's per-task overhead.
PROFILE_SAMPLE = 100
OVERHEAD_TASKS = 2000


#: Whether the sweeps speculate (``--no-speculate``: not).
SPECULATE = True


def timed_map(slopes: list[float], workers: int | None, db: Path) -> dict[str, Any]:
    """One sweep on a fresh store: start-up, wall time, counts, per-landing figures."""
    t0 = time.perf_counter()
    executor = ProcessExecutor(workers)
    startup = time.perf_counter() - t0
    try:
        result = stability_boundary(
            slopes_deg=slopes,
            options=SweepOptions(executor=executor, db=db, progress=False, speculate=SPECULATE),
        )
    finally:
        executor.close()
    total = time.perf_counter() - t0
    stats = result.stats
    with ResultStore(db) as store:
        rows = list(store.rows())
    landed = [r for r in rows if r.result.metrics.get("steps")]
    return {
        "workers": executor.workers,
        "slopes": len(slopes),
        "landings": stats.n_ran,
        "asked_by_the_search": stats.n_ran - stats.speculated + stats.speculated_used,
        "speculated": stats.speculated,
        "speculated_used": stats.speculated_used,
        "outcomes": dict(stats.ran),
        "startup_s": startup,
        "sweep_wall_s": stats.wall_time_s,
        "total_wall_s": total,
        "task_time_per_landing_ms": 1e3 * stats.task_time_s / max(stats.n_ran, 1),
        "wall_per_landing_ms": 1e3 * stats.wall_time_s / max(stats.n_ran, 1),
        "stop_reasons": dict(Counter(r.result.metrics.get("stop_reason") for r in landed)),
        "mean_simulated_time_s": sum(r.result.metrics["simulated_time_s"] for r in landed)
        / max(len(landed), 1),
        "points": [(r.slope_deg, r.vy_mps, r.result.outcome) for r in landed],
        "result": result,
    }


def floor(slopes: list[float], db: Path, workers: int) -> dict[str, Any]:
    """What any search with A's safety scan and resolution must land, at A's landing costs.

    The scan points (the staggered scan of :func:`map_search`) and both lattice neighbours of
    every transition A resolved to one lattice step: no search that keeps the scan and the
    1 mm/s resolution lands fewer. Their worker time, from A's store, over the workers, is a
    lower bound of the map's wall time with this engine and these certificates.
    """
    spec = SearchSpec(scan=default_scan(len(slopes)), vz=LandingSpec().vz)  # as the map's
    with ResultStore(db) as store:
        rows = [r for r in store.rows() if r.result.metrics.get("steps")]
    by_slope: dict[float, dict[int, Any]] = {}
    for r in rows:
        by_slope.setdefault(r.slope_deg, {})[round(r.vy_mps / spec.resolution)] = r.result
    must: list[Any] = []
    for slope, (scan, _) in zip(slopes, map_scans(slopes, spec), strict=True):
        landed = by_slope.get(slope, {})
        keep = {k for k in scan if k in landed}
        order = sorted(landed)
        for a, b in zip(order, order[1:], strict=False):
            if b - a == 1 and (landed[a].outcome == "stable") != (landed[b].outcome == "stable"):
                keep |= {a, b}
        must += [landed[k] for k in keep]
    worker_s = sum(r.wall_time_s for r in must)
    return {
        "landings": len(must),
        "worker_s": worker_s,
        "wall_s_at_least": worker_s / workers,
        "simulated_s": sum(r.metrics["simulated_time_s"] for r in must),
    }


def profile(points: list[tuple[float, float, str]], seed: int = 0) -> dict[str, Any]:
    """Part P: a sample of the map's landings in this process, by piece."""
    rng = random.Random(seed)
    sample = rng.sample(points, min(PROFILE_SAMPLE, len(points)))
    proto = LandingTask.create(0.0, 0.0)
    vehicle, physics = proto.vehicle(), proto.physics()
    for s in sorted({p[0] for p in sample}):  # the kept simulations are built first
        simulate_landing(s, 0.0, vehicle=vehicle, physics=physics)
    pieces: dict[str, float] = {}
    t0 = time.perf_counter()
    for s, vy, _ in sample:
        simulate_landing(s, vy, vehicle=vehicle, physics=physics, profile=pieces)
    wall = time.perf_counter() - t0
    stepping = pieces.get("stepping", 0.0)
    beside = sum(v for k, v in pieces.items() if k != "stepping")
    return {
        "landings": len(sample),
        "wall_per_landing_ms": 1e3 * wall / len(sample),
        "pieces_ms": {k: 1e3 * v / len(sample) for k, v in pieces.items()},
        "beside_stepping": beside / stepping if stepping else None,
    }


def held_out(points: list[tuple[float, float, str]], workers: int | None) -> dict[str, Any]:
    """Part C: full-length landings (no certificate) of A's points and more, against A's."""
    rng = random.Random(1)
    extra = []
    while len(points) + len(extra) < HELD_OUT:
        extra.append((0.5 * rng.randrange(41), round(rng.uniform(-15.0, 15.0), 3), None))
    proto = LandingTask.create(0.0, 0.0, certify=False)
    early_proto = LandingTask.create(0.0, 0.0)
    tasks = [proto.with_point(s, vy) for s, vy, _ in points + extra]
    early_tasks = [early_proto.with_point(s, vy) for s, vy, _ in extra]
    t0 = time.perf_counter()
    with ProcessExecutor(workers) as pool:
        runner = Runner(pool, progress=Progress(False))
        full = runner.map(tasks)
        early = runner.map(early_tasks) if early_tasks else {}
    wall = time.perf_counter() - t0
    verdicts = [o for _, _, o in points] + [early[t.key].outcome for t in early_tasks]
    disagree = [
        {"slope_deg": t.slope_deg, "vy_mps": t.vy, "early": e, "full": full[t.key].outcome}
        for t, e in zip(tasks, verdicts, strict=True)
        if (e == "stable") != (full[t.key].outcome == "stable")
    ]
    return {"landings": len(tasks), "disagreements": disagree, "wall_s": wall}


def exhaustive_check(result: Any, slopes: list[float], db: Path) -> dict[str, Any]:
    """Part D: the exhaustive search (0.25 m/s scan, each slope on its own) on A's store."""
    proto = prototype_task()
    t0 = time.perf_counter()
    with ProcessExecutor() as pool, ResultStore(db) as store:
        runner = Runner(pool, store, progress=Progress(False))
        [(boundaries, _)] = runner.drive(
            [map_search(slopes, proto, SearchSpec(scan=0.25), guided=False, stagger=False)]
        )
        ran = runner.stats.n_ran
    missing = []
    for mine, theirs in zip(result.boundaries, boundaries, strict=True):
        found = {(t.vy_below_mps, t.vy_above_mps) for t in mine.transitions}
        for t in theirs.transitions:
            if (t.vy_below_mps, t.vy_above_mps) not in found:
                missing.append(
                    {
                        "slope_deg": mine.slope_deg,
                        "transition": t.to_dict(),
                        **fine_structure(mine, t.vy_mps),
                    }
                )
    return {
        "exhaustive_landings": sum(b.evaluations for b in boundaries),
        "extra_landings_run": ran,
        "transitions": sum(len(b.transitions) for b in boundaries),
        "missing": missing,
        "wall_s": time.perf_counter() - t0,
    }


def fine_structure(boundary: Any, vy: float) -> dict[str, Any]:
    """Every lattice point between a transition and the map's nearest one, landed.

    Where the two searches' transitions differ, each bisection found *a* transition of its
    bracket: when the outcome alternates at the lattice scale there, both are right and the
    boundary is known to within that fine structure.
    """
    nearest = min(boundary.transitions, key=lambda t: abs(t.vy_mps - vy))
    lo, hi = sorted((vy, nearest.vy_mps))
    n0, n1 = round((lo - FINE_MARGIN_MPS) / 1e-3), round((hi + FINE_MARGIN_MPS) / 1e-3)
    if n1 - n0 > FINE_POINTS:
        return {"fine_structure": False, "apart_mps": hi - lo}
    row = [
        simulate_landing(boundary.slope_deg, round(n * 1e-3, 3))[0] == "stable"
        for n in range(n0, n1 + 1)
    ]
    flips = sum(a != b for a, b in zip(row, row[1:], strict=False))
    return {
        "apart_mps": round(hi - lo, 6),
        "landed": "".join("S" if x else "o" for x in row),
        "from_mps": round(n0 * 1e-3, 3),
        "fine_structure": flips >= 2,
    }


def dask_check(slopes: list[float], tmp: Path) -> dict[str, Any]:
    """Part E: the same sweep on a Dask LocalCluster and on processes; per-task overhead."""
    try:
        from uavland.sweep import DaskExecutor
    except ImportError:  # pragma: no cover - the dask extra
        return {"skipped": "dask is not installed"}
    results = {}
    answers = {}
    for name, make in (("processes", ProcessExecutor), ("dask", DaskExecutor)):
        with make() as executor:
            db = tmp / f"e-{name}.sqlite"
            answers[name] = [
                (b.to_dict(), b.points)
                for b in stability_boundary(
                    slopes_deg=slopes,
                    options=SweepOptions(
                        executor=executor, db=db, progress=False, speculate=SPECULATE
                    ),
                ).boundaries
            ]
        with ResultStore(db) as store:
            results[name] = {r.key: (r.result.outcome, r.result.metrics) for r in store.rows()}
    # What speculation ran beyond the search's asks depends on timing: the landings both ran
    # (every one the search asked among them) must be equal, and the answers.
    common = results["processes"].keys() & results["dask"].keys()
    asked = sum(b["evaluations"] for b, _ in answers["processes"])
    overhead = {}
    tasks = [
        FunctionTask(function="uavland.sweep.synthetic:intervals", slope_deg=0.0, vy=i * 1e-3)
        for i in range(OVERHEAD_TASKS)
    ]
    for name, make in (("processes", ProcessExecutor), ("dask", DaskExecutor)):
        with make() as executor:
            runner = Runner(executor, progress=Progress(False))
            t0 = time.perf_counter()
            runner.map(tasks)
            overhead[name] = 1e3 * (time.perf_counter() - t0) / len(tasks) * executor.workers
    return {
        "rows": len(common),
        "rows_only_one": len(results["processes"].keys() ^ results["dask"].keys()),
        "asked": asked,
        "bit_identical": answers["processes"] == answers["dask"]
        and len(common) >= asked
        and all(results["processes"][k] == results["dask"][k] for k in common),
        "per_task_overhead_ms": overhead,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slopes", default="0:20:0.5", help="slopes of the map [deg]")
    parser.add_argument("--subset-step", type=float, default=2.5, help="slopes of B [deg]")
    parser.add_argument("--quick", action="store_true", help="slopes 0:20:5; C, D and E small")
    parser.add_argument("--strict", action="store_true", help="exit 1 on a miss or a failed check")
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    parser.add_argument(
        "--no-speculate", action="store_true", help="the sweeps without speculation"
    )
    args = parser.parse_args(argv)
    global HELD_OUT, OVERHEAD_TASKS, SPECULATE
    SPECULATE = not args.no_speculate
    if args.quick:
        HELD_OUT, OVERHEAD_TASKS = 0, 200
    slopes = slopes_from_spec("0:20:5" if args.quick else args.slopes)
    subset = [s for s in slopes if abs(s / args.subset_step - round(s / args.subset_step)) < 1e-9]
    dask_slopes = [s for s in slopes if abs(s / 5.0 - round(s / 5.0)) < 1e-9][:3]
    started = now_iso()
    machine, vers = machine_info(), versions()
    with tempfile.TemporaryDirectory() as tmp:
        tmpdir = Path(tmp)
        full = timed_map(slopes, None, tmpdir / "a.sqlite")
        result = full.pop("result")
        points = full.pop("points")
        least = floor(slopes, tmpdir / "a.sqlite", full["workers"])
        prof = profile(points)
        one = timed_map(subset, 1, tmpdir / "b1.sqlite")
        many = timed_map(subset, None, tmpdir / "bn.sqlite")
        one_map = timed_map(slopes, 1, tmpdir / "b1map.sqlite")
        for run in (one, many, one_map):
            run.pop("result")
            run.pop("points")
        checks = held_out(points, None)
        search = exhaustive_check(result, slopes, tmpdir / "a.sqlite")
        dask = dask_check(dask_slopes, tmpdir)
    speedup = one["sweep_wall_s"] / many["sweep_wall_s"] if many["sweep_wall_s"] else None
    speedup_map = one_map["sweep_wall_s"] / full["sweep_wall_s"] if full["sweep_wall_s"] else None
    misses = {
        "wall": full["total_wall_s"] > TARGET_S,
        "landings": full["landings"] > TARGET_LANDINGS,
        "speedup": speedup is None
        or speedup < TARGET_SPEEDUP
        or speedup_map is None
        or speedup_map < TARGET_SPEEDUP,
        "overhead": prof["beside_stepping"] is None or prof["beside_stepping"] > TARGET_OVERHEAD,
        "verdicts": bool(checks["disagreements"]),
        "search": any(not m["fine_structure"] for m in search["missing"]),
        "dask": dask.get("bit_identical") is False,
    }

    def mark(key: str) -> str:
        return "MISS" if misses[key] else "PASS"

    lines = [
        f"uavland boundary benchmark ({started})",
        *header_lines(machine, vers),
        "",
        f"A. the paper's map: {len(slopes)} slopes {slopes[0]:g} to {slopes[-1]:g} deg, vy -15 "
        f"to 15 m/s, 1 mm/s, adaptive gear, vz 1.5 m/s, {full['workers']} worker processes",
        f"   {full['total_wall_s']:.1f} s ({full['startup_s']:.1f} s start-up + "
        f"{full['sweep_wall_s']:.1f} s sweep): {mark('wall')} (target <= {TARGET_S:g} s)",
        f"   {full['landings']} landings ({full['outcomes']}): {mark('landings')} (target <= "
        f"{TARGET_LANDINGS}); the search asked {full['asked_by_the_search']}, "
        f"{full['speculated']} ran on speculation ({full['speculated_used']} of them asked later)",
        f"   {full['task_time_per_landing_ms']:.1f} ms per landing in its worker, "
        f"{full['mean_simulated_time_s']:.3f} s simulated on average; stops "
        f"{full['stop_reasons']}",
        f"   the least any search keeping this scan and resolution lands (the scan, both sides "
        f"of every transition): {least['landings']} of A's landings, {least['worker_s']:.1f} s "
        f"of a worker ({least['simulated_s']:.0f} s simulated): at least "
        f"{least['wall_s_at_least']:.1f} s on {full['workers']} workers",
        "",
        f"P. a landing's time by piece ({prof['landings']} of A's landings, in this process, "
        f"{prof['wall_per_landing_ms']:.1f} ms each):",
        "   " + ", ".join(f"{k} {v:.2f} ms" for k, v in prof["pieces_ms"].items()),
        f"   beside the stepping: {100 * (prof['beside_stepping'] or 0):.1f} % of it: "
        f"{mark('overhead')} (target <= {100 * TARGET_OVERHEAD:g} %)",
        "",
        f"B. 1 process against {many['workers']} on {len(subset)} slopes "
        f"({', '.join(f'{s:g}' for s in subset)} deg): {one['sweep_wall_s']:.1f} s against "
        f"{many['sweep_wall_s']:.1f} s, speed-up {speedup or 0:.2f}x; the whole map on 1 "
        f"process {one_map['sweep_wall_s']:.1f} s against A's {full['sweep_wall_s']:.1f} s, "
        f"speed-up {speedup_map or 0:.2f}x: {mark('speedup')} (target >= {TARGET_SPEEDUP:g}x, "
        "both)",
        "",
        f"C. {checks['landings']} landings again for the full 2.2 s without the certificate "
        f"({checks['wall_s']:.0f} s): {checks['landings'] - len(checks['disagreements'])} "
        f"verdicts agree: {mark('verdicts')}",
        *[f"   DISAGREES: {d}" for d in checks["disagreements"]],
        "",
        f"D. the exhaustive search (0.25 m/s scan, each slope on its own): "
        f"{search['exhaustive_landings']} landings, {search['transitions']} transitions; "
        f"{search['transitions'] - len(search['missing'])} of them found by A exactly, "
        f"{sum(m['fine_structure'] for m in search['missing'])} within a fine structure: "
        f"{mark('search')}",
        *[
            f"   {'FINE STRUCTURE' if m['fine_structure'] else 'MISSED'} at "
            f"{m['slope_deg']:g} deg: {m['transition']['vy_below_mps']:g}/"
            f"{m['transition']['vy_above_mps']:g} m/s, {m['apart_mps'] * 1e3:.0f} mm/s from A's; "
            f"landed from {m.get('from_mps', '-')} m/s by 1 mm/s: {m.get('landed', '-')}"
            for m in search["missing"]
        ],
        "",
        f"E. Dask LocalCluster against processes on {len(dask_slopes)} slopes: "
        + (
            f"the answers and the {dask['rows']} landings both ran ({dask['asked']} asked by "
            f"the search; {dask['rows_only_one']} run on speculation by one only), "
            f"bit-identical: {dask['bit_identical']} ({mark('dask')}); "
            "per-task overhead (tasks that cost nothing, ms of a worker): "
            + ", ".join(f"{k} {v:.2f}" for k, v in dask["per_task_overhead_ms"].items())
            if "rows" in dask
            else dask["skipped"]
        ),
    ]
    print("\n".join(lines), flush=True)
    if args.json:
        print_json(
            {
                "benchmark": "bench_boundary",
                "date": started,
                "machine": machine,
                "versions": vers,
                "map": {**full, "slopes_deg": slopes},
                "floor": least,
                "profile": prof,
                "one_process": one,
                "all_processes": many,
                "speedup": speedup,
                "one_process_map": one_map,
                "speedup_map": speedup_map,
                "speculate": SPECULATE,
                "held_out": checks,
                "search": search,
                "dask": dask,
                "misses": misses,
                "boundaries": [b.to_dict() for b in result.boundaries],
            }
        )
    return 1 if args.strict and any(misses.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
