#!/usr/bin/env python
"""Run every benchmark (``make bench``): bench_step, bench_dt, bench_boundary, bench_mujoco.

Run: ``python benchmarks/run_all.py [--json] [--strict] [--quick]``.

Each benchmark runs in its own process with this interpreter, one after the other (never side
by side: the machine has two cores and the speed figures are ratios measured within one run).
Their tables are printed as they come; with ``--json`` the last line is one JSON object holding
each benchmark's JSON object. ``--strict`` passes on to bench_step.py (exit 1 on a missed speed
target); ``--quick`` runs shorter blocks (a smoke test, not figures to quote). The exit code is
non-zero when a benchmark fails (or, with ``--strict``, misses a target).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from typing import Any

HERE = os.path.dirname(os.path.abspath(__file__))


def run(script: str, extra: list[str]) -> tuple[int, dict[str, Any] | None]:
    """Run one benchmark with --json, echo its table, return (exit code, its JSON object)."""
    cmd = [sys.executable, os.path.join(HERE, script), "--json", *extra]
    print(f"$ {' '.join(os.path.relpath(c) if c.endswith('.py') else c for c in cmd)}")
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    last: str | None = None
    for line in proc.stdout:
        if last is not None:
            print(last, end="", flush=True)
        last = line
    code = proc.wait()
    result = None
    if last is not None:
        try:
            result = json.loads(last)
        except json.JSONDecodeError:
            print(last, end="", flush=True)
    print(flush=True)
    return code, result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    parser.add_argument("--strict", action="store_true", help="exit 1 on a missed speed target")
    parser.add_argument("--quick", action="store_true", help="short smoke run")
    args = parser.parse_args(argv)
    step_args = ["--strict"] if args.strict else []
    dt_args: list[str] = []
    boundary_args: list[str] = ["--strict"] if args.strict else []
    if args.quick:
        boundary_args.append("--quick")
        step_args += ["--steps", "2000", "--repeats", "2"]
        dt_args += ["--dts", "2e-4,1e-4,5e-5", "--boundary-dts", "2e-4,1e-4,5e-5", "--slopes", "10"]
    results: dict[str, Any] = {}
    codes: dict[str, int] = {}
    for name, script, extra in (
        ("bench_step", "bench_step.py", step_args),
        ("bench_dt", "bench_dt.py", dt_args),
        ("bench_boundary", "bench_boundary.py", boundary_args),
        ("bench_mujoco", "bench_mujoco.py", []),
    ):
        codes[name], results[name] = run(script, extra)
    failed = [k for k, c in codes.items() if c != 0]
    print("summary: " + ", ".join(f"{k} exit {c}" for k, c in codes.items()))
    step = results.get("bench_step")
    if step:
        for key in ("run_over_aba", "run_over_mujoco"):
            t = step["targets"][key]
            ratio = "-" if t["ratio"] is None else f"{t['ratio']:.2f}"
            print(f"  bench_step {key}: {ratio} (target <= {t['target']:g}) {t['verdict']}")
    dtres = results.get("bench_dt")
    if dtres:
        rows = [r for land in dtres["landings"].values() for r in land["figures"].values()]
        rows += list(dtres["boundaries"].values())
        within = sum(1 for r in rows if r.get("within"))
        print(f"  bench_dt: {within} of {len(rows)} figures within their targets at the default dt")
    if args.json:
        print(json.dumps({"benchmarks": results, "exit_codes": codes}, default=float))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
