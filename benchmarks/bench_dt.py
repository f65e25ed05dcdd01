#!/usr/bin/env python
"""Convergence in the time step: every reported figure against its dt -> 0 estimate.

Run: ``python benchmarks/bench_dt.py [--dts 4e-4,...,3.125e-6] [--boundary-dts 4e-4,...]
[--slopes 5,10,15,20] [--no-boundary] [--write-docs] [--json]``.

Three landings of the paper's UAV with ``Physics.paper()``, each at every dt of ``--dts``:

* ``step``: the drop on the 0.05 m step (section 3.2), 1.5 m/s at touchdown;
* ``slope``: the drop on the 10 degree slope;
* ``flat-vy1.5``: the drop on flat ground with vy = 1.5 m/s.

For each: per leg the peak normal force (the law's supremum, kept by the engine) and the peak
absorber stroke; the smallest vertical velocity (the rebound); the largest |roll|; the steady
roll (the mean over the last 0.2 s); the energy balance error (largest |error| over the run,
against the impact's kinetic energy); and whether it overturned. Every run logs at 2.5 kHz, a
whole number of steps at every dt here, so the sampled figures come from the same instants.
And the stability boundary (the first overturning vy from 0 towards +vy, resolved to 1 mm/s,
``uavland.calibration.boundary_at_slope``) at each slope of ``--slopes``, at each dt of
``--boundary-dts``.

For each figure: the dt -> 0 estimate by Richardson extrapolation from the three smallest
steps (h, h/2, h/4: observed order p = log2((f_h - f_h/2) / (f_h/2 - f_h/4)), estimate
f_h/4 - (f_h/2 - f_h/4) / (2^p - 1)), the observed order p, and the check at the default
step: within 2 % of the estimate, or for a figure whose limit is near zero within its stated
absolute tolerance (0.01 deg for a roll angle, 1 mm/s for a speed), the boundary within 0.02
m/s, the energy balance error below 0.5 % of the impact energy, and the observed orders >= 1.
Where the three smallest steps agree to round-off (1e-9 relative), the figure has converged
and its order is not defined ("exact"). The targets are issue 15's.

``--write-docs`` writes the table to ``docs/_generated/convergence_table.rst`` and the whole
result to ``docs/_generated/convergence.json`` (docs/convergence.rst includes the table).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

import uavland as ul
from uavland import contact_step, simulation
from uavland.calibration import boundary_at_slope
from uavland.constants import DEFAULT_DT
from uavland.errors import StableStepWarning

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import header_lines, machine_info, now_iso, print_json, versions  # noqa: E402

DEFAULT_DTS = (4e-4, 2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5, 6.25e-6, 3.125e-6)
DEFAULT_BOUNDARY_DTS = (4e-4, 2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5)
DEFAULT_SLOPES = (5.0, 10.0, 15.0, 20.0)
LOG_RATE_HZ = 2500.0  # [Hz]: a whole number of steps at every dt above
DURATION_S = 1.5  # [s]: settled well before the end
STEADY_WINDOW_S = 0.2  # [s]
TOUCHDOWN_SPEED = 1.5  # [m/s]
#: Targets at the default step (issue 15).
REL_TOL = 0.02
ROLL_ABS_TOL_DEG = 0.01
SPEED_ABS_TOL_MPS = 1e-3
BOUNDARY_ABS_TOL_MPS = 0.02
ENERGY_FRACTION = 0.005
MIN_ORDER = 1.0
#: Three steps determine an order to a few per cent: 0.95 still counts as first order.
ORDER_SLACK = 0.05
#: Differences below this (relative) are round-off: the figure has converged exactly.
ROUNDOFF_REL = 1e-9

LANDINGS = {
    "step": (lambda: ul.Step(step_height=0.05), 0.0),
    "slope": (lambda: ul.Slope(angle_deg=10.0), 0.0),
    "flat-vy1.5": (lambda: ul.Flat(), 1.5),
}


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(x) for x in text.split(",") if x.strip())


#: The physics of the study (``--mu`` replaces its friction coefficients).
PHYSICS = ul.Physics.paper()


def landing_figures(name: str, dt: float) -> dict[str, Any]:
    """The figures of one landing at one dt."""
    make_terrain, vy = LANDINGS[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StableStepWarning)  # 4e-4 is beyond the stable step
        start = time.perf_counter()
        result = ul.drop_test(
            None,
            make_terrain(),
            vz=TOUCHDOWN_SPEED,
            vy=vy,
            duration=DURATION_S,
            dt=dt,
            physics=PHYSICS,
            log_rate=LOG_RATE_HZ,
        )
        wall = time.perf_counter() - start
    traj = result.trajectory
    m = result.metrics
    mass = float(traj.meta["total_mass_kg"])
    impact = 0.5 * mass * (TOUCHDOWN_SPEED**2 + vy**2)
    roll = traj.roll_deg
    window = traj.time >= traj.time[-1] - STEADY_WINDOW_S
    figures: dict[str, Any] = {}
    for leg, value in enumerate(traj.peak_normal_force, start=1):
        figures[f"leg{leg} peak normal force [N]"] = float(value)
    for leg, value in enumerate(np.max(traj.stroke, axis=0), start=1):
        figures[f"leg{leg} peak stroke [mm]"] = 1e3 * float(value)
    figures["min vertical velocity [m/s]"] = float(m["min_vertical_velocity_mps"])
    figures["max abs roll [deg]"] = float(np.max(np.abs(roll)))
    figures["steady roll [deg]"] = float(np.mean(roll[window]))
    figures["energy balance error [J]"] = float(m["energy_balance_error_j"])
    return {
        "figures": figures,
        "overturned": bool(m["overturned"]),
        "impact_energy_j": impact,
        "wall_time_s": wall,
    }


def richardson(dts: list[float], values: list[float]) -> dict[str, Any]:
    """dt -> 0 estimate and observed order from the three smallest steps (ratio 2)."""
    order = sorted(range(len(dts)), key=lambda i: dts[i], reverse=True)
    h = [dts[i] for i in order]
    f = [values[i] for i in order]
    if len(f) < 3 or not all(math.isfinite(x) for x in f[-3:]):
        return {"estimate": math.nan, "order": math.nan, "status": "too few"}
    if not all(abs(h[k] / h[k + 1] - 2.0) < 1e-9 for k in range(len(h) - 3, len(h) - 1)):
        return {"estimate": math.nan, "order": math.nan, "status": "steps not halved"}
    f1, f2, f3 = f[-3:]
    scale = max(abs(f3), 1e-300)
    d1, d2 = f1 - f2, f2 - f3
    if abs(d1) <= ROUNDOFF_REL * scale and abs(d2) <= ROUNDOFF_REL * scale:
        return {"estimate": f3, "order": math.inf, "status": "exact"}
    if d2 == 0.0 or d1 / d2 <= 0.0:
        # not monotone: no order; the finest value is the estimate, its spread the error
        return {"estimate": f3, "order": math.nan, "status": "not monotone"}
    p = math.log2(d1 / d2)
    estimate = f3 - d2 / (2.0**p - 1.0) if p > 0.0 else f3
    return {"estimate": estimate, "order": p, "status": "ok"}


def tolerance(name: str) -> tuple[float, float]:
    """(relative, absolute) tolerance of a figure at the default step."""
    if "roll" in name:
        return REL_TOL, ROLL_ABS_TOL_DEG
    if "velocity" in name or "[m/s]" in name:
        return REL_TOL, SPEED_ABS_TOL_MPS
    return REL_TOL, 0.0


def judge(
    name: str, dts: list[float], values: list[float], default_dt: float, abs_only: float = 0.0
) -> dict[str, Any]:
    """Richardson, and whether the value at the default step is within its tolerance."""
    rich = richardson(dts, values)
    out: dict[str, Any] = {"values": dict(zip([f"{d:g}" for d in dts], values, strict=True))}
    out.update(rich)
    if default_dt not in dts:
        out["at_default"] = math.nan
        out["within"] = None
        return out
    value = values[dts.index(default_dt)]
    out["at_default"] = value
    if abs_only > 0.0:
        allowed = abs_only
    else:
        rel, absolute = tolerance(name)
        allowed = max(rel * abs(rich["estimate"]), absolute)
    error = abs(value - rich["estimate"]) if math.isfinite(rich["estimate"]) else math.nan
    out["error_at_default"] = error
    out["allowed"] = allowed
    order_ok = rich["status"] == "exact" or (
        rich["status"] == "ok" and rich["order"] >= MIN_ORDER - ORDER_SLACK
    )
    out["order_ok"] = order_ok
    out["within"] = bool(math.isfinite(error) and error <= allowed)
    return out


def run(
    dts: tuple[float, ...],
    boundary_dts: tuple[float, ...],
    slopes: tuple[float, ...],
    say: Any,
) -> dict[str, Any]:
    landings: dict[str, Any] = {}
    for name in LANDINGS:
        per_dt = {}
        for dt in dts:
            per_dt[dt] = landing_figures(name, dt)
            say(f"{name:11s} dt {dt:9.3g} s: {per_dt[dt]['wall_time_s']:6.1f} s")
        names = list(per_dt[dts[0]]["figures"])
        rows = {}
        for fig in names:
            values = [per_dt[dt]["figures"][fig] for dt in dts]
            if fig.startswith("energy"):
                impact = per_dt[dts[0]]["impact_energy_j"]
                row = judge(fig, list(dts), values, DEFAULT_DT, abs_only=ENERGY_FRACTION * impact)
                # the error itself is the figure: its limit is 0, the check is its size
                row["error_at_default"] = row["at_default"]
                row["within"] = bool(row["at_default"] <= row["allowed"])
            else:
                row = judge(fig, list(dts), values, DEFAULT_DT)
            rows[fig] = row
        overturned = {f"{dt:g}": per_dt[dt]["overturned"] for dt in dts}
        landings[name] = {
            "figures": rows,
            "overturned": overturned,
            "overturned_same_at_every_dt": len(set(overturned.values())) == 1,
            "impact_energy_j": per_dt[dts[0]]["impact_energy_j"],
            "wall_time_s": {f"{dt:g}": per_dt[dt]["wall_time_s"] for dt in dts},
        }
    boundaries: dict[str, Any] = {}
    for slope in slopes:
        values = []
        for dt in boundary_dts:
            start = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", StableStepWarning)
                b = boundary_at_slope(None, slope, PHYSICS, dt=dt)
            values.append(math.nan if b is None else float(b))
            say(
                f"boundary {slope:4.1f} deg dt {dt:9.3g} s: {values[-1]:+.4f} m/s "
                f"({time.perf_counter() - start:5.1f} s)"
            )
        row = judge(
            f"boundary {slope:g} deg [m/s]",
            list(boundary_dts),
            values,
            DEFAULT_DT,
            abs_only=BOUNDARY_ABS_TOL_MPS,
        )
        boundaries[f"{slope:g}"] = row
    return {"landings": landings, "boundaries": boundaries}


def _cell(x: float, digits: int = 5) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "exact"
    return f"{x:.{digits}g}"


def table_rst(result: dict[str, Any], dts: tuple[float, ...], bdts: tuple[float, ...]) -> str:
    """The convergence table(s) as reStructuredText list-tables."""
    lines: list[str] = []

    def table(title: str, columns: list[str], rows: list[list[str]]) -> None:
        lines.extend([f".. list-table:: {title}", "   :header-rows: 1", ""])
        for r, row in enumerate([columns, *rows]):
            for c, cell in enumerate(row):
                lines.append(("   * - " if c == 0 else "     - ") + (cell or " "))
            del r
        lines.append("")

    head = [
        "figure",
        *[f"dt {d:g}" for d in dts],
        "dt -> 0",
        "order",
        "error at default (allowed)",
        "within",
        "order >= 1",
    ]
    for name, land in result["landings"].items():
        rows = []
        for fig, row in land["figures"].items():
            rows.append(
                [
                    fig,
                    *[_cell(row["values"][f"{d:g}"]) for d in dts],
                    _cell(row["estimate"]),
                    _cell(row["order"], 3),
                    f"{_cell(row['error_at_default'], 2)} ({_cell(row['allowed'], 2)})",
                    "yes" if row["within"] else "NO",
                    "yes" if row["order_ok"] else "NO",
                ]
            )
        same = "yes" if land["overturned_same_at_every_dt"] else "NO"
        first = next(iter(land["overturned"].values()))
        rows.append(
            [
                "overturned",
                *[str(v) for v in land["overturned"].values()],
                str(first),
                "",
                "",
                same,
                "",
            ]
        )
        table(f"{name} (impact energy {land['impact_energy_j']:.1f} J)", head, rows)
    if result["boundaries"]:
        bhead = [
            "slope",
            *[f"dt {d:g}" for d in bdts],
            "dt -> 0",
            "order",
            "error at default (allowed)",
            "within",
            "order >= 1",
        ]
        rows = []
        for slope, row in result["boundaries"].items():
            rows.append(
                [
                    f"{slope} deg [m/s]",
                    *[_cell(row["values"][f"{d:g}"]) for d in bdts],
                    _cell(row["estimate"]),
                    _cell(row["order"], 3),
                    f"{_cell(row['error_at_default'], 2)} ({_cell(row['allowed'], 2)})",
                    "yes" if row["within"] else "NO",
                    "yes" if row["order_ok"] else "NO",
                ]
            )
        table("stability boundary (first overturning vy towards +vy)", bhead, rows)
    return "\n".join(lines)


def write_docs(payload: dict[str, Any], rst: str) -> None:
    """The table for docs/convergence.rst, and the whole result beside it."""
    out = Path(__file__).resolve().parents[1] / "docs" / "_generated"
    out.mkdir(exist_ok=True)
    note = (
        f".. generated by ``{payload['command'].strip()}`` on {payload['date']} "
        f"({payload['wall_time_s']:.0f} s); do not edit\n\n"
    )
    (out / "convergence_table.rst").write_text(note + rst + "\n")
    (out / "convergence.json").write_text(json.dumps(payload, indent=1, default=float) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--dts", type=_floats, default=DEFAULT_DTS)
    ap.add_argument("--boundary-dts", type=_floats, default=DEFAULT_BOUNDARY_DTS)
    ap.add_argument("--slopes", type=_floats, default=DEFAULT_SLOPES)
    ap.add_argument("--no-boundary", action="store_true")
    ap.add_argument(
        "--mu",
        type=float,
        default=None,
        help="friction: mu_s = mu_m = MU (0: frictionless) instead of the paper's (a diagnosis; "
        "not with --write-docs)",
    )
    ap.add_argument(
        "--substeps",
        type=float,
        default=None,
        help="contact sub-steps F times finer than the engine's rule at every dt (its "
        "SUBSTEP_RATE and SETTLED_SUBSTEP_RATE divided by F; a diagnosis of the convergence in "
        "the sub-step; not with --write-docs)",
    )
    ap.add_argument(
        "--delassus-tolerance",
        type=float,
        default=None,
        metavar="RAD",
        help="recompute the footpads' Delassus matrix once a joint turned by RAD instead of "
        "the engine's DELASSUS_ANGLE_TOLERANCE_RAD (0: at every step; a diagnosis; not with "
        "--write-docs)",
    )
    ap.add_argument("--write-docs", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument(
        "--from-json", type=Path, help="re-judge and re-render a saved result (no simulation)"
    )
    args = ap.parse_args(argv)
    if args.from_json is not None:
        saved = json.loads(args.from_json.read_text().strip().splitlines()[-1])
        for land in saved["landings"].values():
            for fig, row in land["figures"].items():
                dts_ = [float(k) for k in row["values"]]
                vals = list(row["values"].values())
                if fig.startswith("energy"):
                    new = judge(fig, dts_, vals, DEFAULT_DT, abs_only=row["allowed"])
                    new["error_at_default"] = new["at_default"]
                    new["within"] = bool(new["at_default"] <= new["allowed"])
                else:
                    new = judge(fig, dts_, vals, DEFAULT_DT)
                land["figures"][fig] = new
        for slope, row in saved["boundaries"].items():
            dts_ = [float(k) for k in row["values"]]
            saved["boundaries"][slope] = judge(
                slope, dts_, list(row["values"].values()), DEFAULT_DT, BOUNDARY_ABS_TOL_MPS
            )
        rst = table_rst(saved, tuple(saved["dts"]), tuple(saved["boundary_dts"]))
        print(rst)
        if args.write_docs:
            write_docs(saved, rst)
        return 0
    if args.mu is not None:
        if args.write_docs:
            ap.error("--mu is a diagnosis: the docs' table is the paper's physics")
        if not (math.isfinite(args.mu) and args.mu >= 0.0):
            ap.error(f"--mu must be >= 0, got {args.mu}")
        global PHYSICS
        PHYSICS = dataclasses.replace(
            PHYSICS, friction=dataclasses.replace(PHYSICS.friction, mu_s=args.mu, mu_m=args.mu)
        )
    if args.substeps is not None:
        if args.write_docs:
            ap.error("--substeps is a diagnosis: the docs' table is the engine's own rule")
        if not (math.isfinite(args.substeps) and args.substeps >= 1.0):
            ap.error(f"--substeps must be >= 1, got {args.substeps}")
        # read by every Simulation built after this (uavland.simulation, at construction)
        contact_step.SUBSTEP_RATE /= args.substeps
        contact_step.SETTLED_SUBSTEP_RATE /= args.substeps
    if args.delassus_tolerance is not None:
        if args.write_docs:
            ap.error("--delassus-tolerance is a diagnosis: the docs' table is the engine's own")
        if not args.delassus_tolerance >= 0.0:
            ap.error(f"--delassus-tolerance must be >= 0, got {args.delassus_tolerance}")
        # read by every Simulation built after this (uavland.simulation, at construction)
        simulation.DELASSUS_ANGLE_TOLERANCE_RAD = args.delassus_tolerance
    machine, vers = machine_info(), versions()
    for line in header_lines(machine, vers):
        print(line, flush=True)
    start = time.perf_counter()
    slopes = () if args.no_boundary else tuple(args.slopes)
    result = run(tuple(args.dts), tuple(args.boundary_dts), slopes, lambda s: print(s, flush=True))
    elapsed = time.perf_counter() - start
    rst = table_rst(result, tuple(args.dts), tuple(args.boundary_dts))
    print(rst)
    payload = {
        "benchmark": "bench_dt",
        "date": now_iso(),
        "command": "python benchmarks/bench_dt.py " + " ".join(argv or sys.argv[1:]),
        "default_dt": DEFAULT_DT,
        "dts": list(args.dts),
        "boundary_dts": list(args.boundary_dts),
        "log_rate_hz": LOG_RATE_HZ,
        "duration_s": DURATION_S,
        "machine": machine,
        "versions": vers,
        "wall_time_s": elapsed,
        **result,
    }
    if args.write_docs:
        write_docs(payload, rst)
    if args.json:
        print_json(payload)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
