#!/usr/bin/env python
"""The largest clean time step: the paper's drop test on a step at several dt.

Run: ``python benchmarks/bench_dt.py [--dts 2e-5,5e-5,1e-4,2e-4,4e-4] [--duration 1.0]
[--json]``.

The paper's UAV, adapted to ``Step(step_height=0.05)``, is dropped from h = v^2 / (2 g) above
touchdown (v = 1.5 m/s: ``q[2] += h`` on the adapted configuration, zero velocity) and simulated
for 1.0 s at each dt. Every step is logged (log_rate = 1/dt, i.e. 50 kHz at dt = 2e-5): the
largest normal force comes at the first contact step (the Kelvin-Voigt damping jump D x rate),
which a coarser log can step over. For each dt it reports:

* the leg-1 peak normal force and its error relative to the smallest dt (2e-5 s), and the peak
  after the first 2 ms of contact (the body of the impact, without the touchdown jump);
* whether the final state settled cleanly: slip speed of the footpads, base linear and angular
  speed at the end, and chatter (the standard deviation of the total normal force over the
  last 0.2 s relative to m g);
* the energy budget's largest drift (``Trajectory.energy_balance_error``);
* the wall time (the stepping loop from the trajectory's meta, and the whole run).

"Clean" means: no divergence, tunnelling or stable-step warning, the four footpads in contact at
the end, slip < 5 mm/s, base speed < 5 mm/s, base rate < 0.01 rad/s and chatter (the standard
deviation above) < 1e-3 m g.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings
from typing import Any

import numpy as np

import uavland as ul
from uavland import kernel as K
from uavland.simulation import Simulation, State

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import header_lines, machine_info, now_iso, print_json, versions  # noqa: E402

DEFAULT_DTS = (2e-5, 5e-5, 1e-4, 2e-4, 4e-4)
TOUCHDOWN_SPEED = 1.5  # [m/s]
STEP_HEIGHT = 0.05  # [m]
#: Log every step up to this rate [Hz]: above it, every n-th step (n = ceil(1 / (rate dt))).
MAX_LOG_RATE_HZ = 1.0e5
#: The settling window at the end of the run [s].
TAIL_S = 0.2
#: The body of the impact starts this long after touchdown [s].
BODY_AFTER_S = 2e-3
#: Clean-settling thresholds.
SLIP_TOL = 5e-3  # [m/s]
BASE_SPEED_TOL = 5e-3  # [m/s]
BASE_RATE_TOL = 1e-2  # [rad/s]
CHATTER_TOL = 1e-3  # [m g]


def drop(
    vehicle: ul.Vehicle, terrain: ul.Terrain, adaptation: Any, dt: float, duration: float
) -> dict[str, Any]:
    """One drop at one dt: the figures of the table (or the error that stopped it)."""
    g = 9.81
    h = TOUCHDOWN_SPEED**2 / (2.0 * g)
    log_every = max(1, math.ceil(1.0 / (MAX_LOG_RATE_HZ * dt) - 1e-9))
    log_rate = 1.0 / (log_every * dt)
    row: dict[str, Any] = {"dt_s": dt, "log_rate_hz": log_rate, "drop_height_m": h}
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sim = Simulation(vehicle, terrain, dt=dt, targets=adaptation.motor_targets(vehicle))
        q = adaptation.configuration(vehicle)
        q[2] += h
        try:
            tr = sim.run(State(0.0, q, np.zeros(vehicle.nv)), duration, log_rate=log_rate)
        except ul.UavlandError as exc:
            row.update(ok=False, error=f"{type(exc).__name__}: {exc}", clean=False)
            row["warnings"] = [str(w.message) for w in caught]
            row["wall_total_s"] = time.perf_counter() - t0
            return row
    row["warnings"] = [str(w.message) for w in caught]
    row["wall_total_s"] = time.perf_counter() - t0
    row["ok"] = True
    row["stable_step_s"] = sim.stable_step
    mg = vehicle.total_mass * sim.physics.gravity
    t = np.asarray(tr.time)
    fn = np.asarray(tr.normal_force)
    leg1 = [i for i, fp in enumerate(vehicle.footpads) if fp.leg == 1][0]
    f1 = fn[:, leg1]
    i_peak = int(np.argmax(f1))
    touching = np.nonzero(f1 > 0.0)[0]
    i_touch = int(touching[0]) if touching.size else -1
    body = t > (t[i_touch] + BODY_AFTER_S) if i_touch >= 0 else np.zeros(t.size, bool)
    tail = t >= t[-1] - TAIL_S
    total = fn.sum(axis=1)
    slip = np.asarray(tr.slip_speed)
    vlin = np.asarray(tr.base_linear_velocity)
    vang = np.asarray(tr.base_angular_velocity)
    ebe = np.asarray(tr.energy_balance_error)
    ke_touchdown = 0.5 * vehicle.total_mass * TOUCHDOWN_SPEED**2
    contact = sim.physics.contact
    rate = float(np.asarray(tr.contact)[i_touch, leg1, K.C_RATE]) if i_touch >= 0 else None
    if contact.law == "kelvin-voigt" and rate is not None:
        # dt -> 0 limit of the first-contact force: the elastic part is ~0 there.
        row["leg1_touchdown_rate_mps"] = rate
        row["leg1_kv_jump_limit_n"] = contact.damping * rate
    steps = int(tr.meta["steps"])
    row.update(
        steps=steps,
        samples=len(tr),
        leg1_peak_n=float(f1[i_peak]),
        leg1_peak_time_s=float(t[i_peak]),
        leg1_touchdown_time_s=float(t[i_touch]) if i_touch >= 0 else None,
        leg1_peak_at_first_contact_sample=bool(i_peak == i_touch),
        leg1_body_peak_n=float(f1[body].max()) if body.any() else None,
        peaks_all_legs_n=[float(x) for x in fn.max(axis=0)],
        final_slip_speed_mps=float(slip[-1].max()),
        final_base_speed_mps=float(np.linalg.norm(vlin[-1])),
        final_base_rate_radps=float(np.linalg.norm(vang[-1])),
        final_max_abs_v=float(np.max(np.abs(tr.v[-1]))),
        final_contacts_active=int(np.asarray(tr.contact_active)[-1].sum()),
        tail_total_normal_mean_over_mg=float(total[tail].mean() / mg),
        tail_total_normal_std_over_mg=float(total[tail].std() / mg),
        energy_balance_error_max_j=float(np.max(np.abs(ebe))),
        energy_balance_error_max_rel_touchdown_ke=float(np.max(np.abs(ebe)) / ke_touchdown),
        wall_loop_s=float(tr.meta["wall_time_s"]),
        us_per_step=float(tr.meta["wall_time_s"]) / steps * 1e6,
    )
    reasons = []
    if row["warnings"]:
        reasons.append("stable-step warning")
    if row["final_contacts_active"] != len(vehicle.footpads):
        reasons.append(f"{row['final_contacts_active']} contacts at the end")
    if row["final_slip_speed_mps"] >= SLIP_TOL:
        reasons.append("slipping")
    if row["final_base_speed_mps"] >= BASE_SPEED_TOL:
        reasons.append("base moving")
    if row["final_base_rate_radps"] >= BASE_RATE_TOL:
        reasons.append("base rotating")
    if row["tail_total_normal_std_over_mg"] >= CHATTER_TOL:
        reasons.append("normal force fluctuating (chatter, or not settled yet)")
    row["clean"] = not reasons
    row["not_clean_because"] = reasons
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--dts",
        default=",".join(f"{d:g}" for d in DEFAULT_DTS),
        help="comma-separated time steps [s]; the smallest is the reference",
    )
    parser.add_argument("--duration", type=float, default=1.0, help="simulated time [s]")
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    args = parser.parse_args(argv)
    dts = sorted(float(x) for x in args.dts.split(",") if x.strip())
    if not dts or args.duration <= TAIL_S:
        parser.error(f"need at least one dt and --duration > {TAIL_S}")

    started = now_iso()
    machine, vers = machine_info(), versions()
    vehicle = ul.Vehicle.paper()
    terrain = ul.Step(step_height=STEP_HEIGHT)
    adaptation = ul.adapt(vehicle, terrain)
    # Compile (or load) the kernel outside the timed runs.
    drop(vehicle, terrain, adaptation, max(dts), 0.21 + TAIL_S)
    rows = [drop(vehicle, terrain, adaptation, dt, args.duration) for dt in dts]
    ref = rows[0] if rows[0].get("ok") else None
    for row in rows:
        if ref is not None and row.get("ok"):
            row["leg1_peak_err_pct"] = 100.0 * (row["leg1_peak_n"] / ref["leg1_peak_n"] - 1.0)
            if row["leg1_body_peak_n"] is not None and ref["leg1_body_peak_n"]:
                row["leg1_body_peak_err_pct"] = 100.0 * (
                    row["leg1_body_peak_n"] / ref["leg1_body_peak_n"] - 1.0
                )
    clean = [r["dt_s"] for r in rows if r.get("clean")]
    largest_clean = max(clean) if clean else None
    # The largest dt such that it and every smaller one are clean.
    largest_clean_run = None
    for r in rows:
        if not r.get("clean"):
            break
        largest_clean_run = r["dt_s"]
    within = [r["dt_s"] for r in rows if abs(r.get("leg1_peak_err_pct", math.inf)) <= 10.0]
    within_body = [r["dt_s"] for r in rows if abs(r.get("leg1_body_peak_err_pct", math.inf)) <= 5.0]

    lines = [
        f"uavland drop-test time-step benchmark ({started}): Step(step_height={STEP_HEIGHT}), "
        f"touchdown at {TOUCHDOWN_SPEED} m/s (drop h = {rows[0]['drop_height_m']:.4f} m), "
        f"{args.duration:g} s",
        *header_lines(machine, vers),
        "every step logged; reference dt = "
        f"{dts[0]:g} s; 'body' = leg-1 peak after the first {BODY_AFTER_S * 1e3:g} ms of contact",
        "",
        f"{'dt [s]':>8}{'F1 peak':>9}{'err':>8}{'F1 body':>9}{'err':>8}{'slip':>9}{'v_base':>9}"
        f"{'w_base':>9}{'chatter':>9}{'Fn/mg':>7}{'E err':>8}{'E err':>7}{'loop':>7}"
        f"{'us/st':>7}  clean",
        f"{'':>8}{'[N]':>9}{'[%]':>8}{'[N]':>9}{'[%]':>8}{'[m/s]':>9}{'[m/s]':>9}"
        f"{'[rad/s]':>9}{'[mg]':>9}{'tail':>7}{'[J]':>8}{'[KE]':>7}{'[s]':>7}{'':>7}",
    ]
    for r in rows:
        if not r.get("ok"):
            lines.append(f"{r['dt_s']:>8g}  FAILED: {r['error']}")
            continue
        body = r["leg1_body_peak_n"] or float("nan")
        lines.append(
            f"{r['dt_s']:>8g}{r['leg1_peak_n']:>9.1f}{r.get('leg1_peak_err_pct', 0.0):>+8.1f}"
            f"{body:>9.1f}{r.get('leg1_body_peak_err_pct', 0.0):>+8.1f}"
            f"{r['final_slip_speed_mps']:>9.1e}{r['final_base_speed_mps']:>9.1e}"
            f"{r['final_base_rate_radps']:>9.1e}{r['tail_total_normal_std_over_mg']:>9.1e}"
            f"{r['tail_total_normal_mean_over_mg']:>7.3f}{r['energy_balance_error_max_j']:>8.3f}"
            f"{r['energy_balance_error_max_rel_touchdown_ke']:>7.1%}{r['wall_loop_s']:>7.2f}"
            f"{r['us_per_step']:>7.1f}  "
            + ("yes" if r["clean"] else "no: " + ", ".join(r["not_clean_because"]))
        )
    limits = [r["leg1_kv_jump_limit_n"] for r in rows if "leg1_kv_jump_limit_n" in r]
    first_jump = all(r.get("leg1_peak_at_first_contact_sample", False) for r in rows if r["ok"])
    lines += [
        "",
        f"largest clean dt: {largest_clean:g} s" if largest_clean else "largest clean dt: none",
        "largest dt with it and every smaller dt clean: "
        + (f"{largest_clean_run:g} s" if largest_clean_run else "none"),
        "largest dt with the leg-1 peak within 10 % of the reference: "
        + (f"{max(within):g} s" if within else "none"),
        "largest dt with the leg-1 body peak within 5 % of the reference: "
        + (f"{max(within_body):g} s" if within_body else "none"),
        (
            "the leg-1 peak is at the first contact step at every dt: the Kelvin-Voigt jump "
            "D rate / (1 + dt D g_n) of the implicit damping, which falls with dt"
            if first_jump
            else "the leg-1 peak is not always at the first contact step"
        ),
        (
            f"  (its dt -> 0 limit D x touchdown rate is {limits[0]:.0f} N at the reference dt)"
            if first_jump and limits
            else None
        ),
        "E err [KE]: the largest |energy_balance_error| over the touchdown kinetic energy "
        f"{0.5 * vehicle.total_mass * TOUCHDOWN_SPEED**2:.1f} J; us/st: the stepping loop "
        "logging every step",
    ]
    print("\n".join(x for x in lines if x is not None), flush=True)
    if args.json:
        print_json(
            {
                "benchmark": "bench_dt",
                "date": started,
                "machine": machine,
                "versions": vers,
                "terrain": terrain.describe(),
                "touchdown_speed_mps": TOUCHDOWN_SPEED,
                "duration_s": args.duration,
                "thresholds": {
                    "slip_mps": SLIP_TOL,
                    "base_speed_mps": BASE_SPEED_TOL,
                    "base_rate_radps": BASE_RATE_TOL,
                    "chatter_mg": CHATTER_TOL,
                },
                "rows": rows,
                "largest_clean_dt_s": largest_clean,
                "largest_clean_dt_all_smaller_clean_s": largest_clean_run,
                "largest_dt_peak_within_10pct_s": max(within) if within else None,
                "largest_dt_body_peak_within_5pct_s": max(within_body) if within_body else None,
            }
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
