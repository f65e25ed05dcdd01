#!/usr/bin/env python
"""An independent engine: the paper's drop on flat ground, uavland against MuJoCo.

Run: ``python benchmarks/bench_mujoco.py [--dt 1e-4] [--duration 2.0] [--mu MU] [--json]``
(needs the ``bench`` extra, ``pip install -e ".[bench]"``, for MuJoCo).

The same vehicle in both engines: MuJoCo's conversion of uavland's URDF with a free joint,
footpad spheres against a ground plane, position servos with joint damping on the twelve
motor joints and, on each ankle, a joint spring-damper standing in for the absorber
(``bench_step.build_mjcf``; its mass matrix equals Pinocchio's to 2e-8). It is adapted to flat
ground and dropped from h = vz^2 / (2 g), vz = 1.5 m/s, with ``Physics.paper()``'s friction
coefficient mu_s.

MuJoCo's contact is as close to uavland's law as MuJoCo allows: a linear spring-damper on the
penetration, given directly by a negative ``solref = (-k, -b)`` with ``solimp`` fixed at
d = 0.99 (MuJoCo's impedance; it scales the reference acceleration -b v - k r). uavland's law
is Hertz's K delta^1.5 + D delta_dot, nonlinear in the depth, so the spring is its secant at
the static depth, K sqrt(delta_s), which gives both engines the same resting penetration; the
damping is D. MuJoCo's reference acceleration is per unit of the constraint's effective mass,
so both are divided by the footpad's normal effective mass at rest, 1 / g_n (uavland's
Delassus matrix). Friction: MuJoCo's pyramidal cone at mu_s (no Stribeck drop, no pad
compliance). ``--mu`` sets the friction coefficient of both engines (uavland's mu_m keeps the
paper's ratio mu_m / mu_s); ``--mu 0`` is frictionless (MuJoCo's ``condim = 1``), the
comparison of the normal laws alone. ``--gripped`` divides by the footpad's normal effective
mass with its tangential motion held (the Schur complement of the Delassus matrix) instead.

Reported for both: the touchdown time (first contact), the settled base height (the mean over
the last 0.2 s), the rebound speed (the largest upward base speed after touchdown), the
settling time (the last time the base's vertical speed exceeds 5 mm/s) and the peak total
vertical contact force (the largest sum over the footpads of the force a step applied; for
uavland also the law's supremum, the converged figure: the applied force is a step's mean of
a spike a fraction of a millisecond long, so it depends on dt in both engines), with the
relative difference; the differences above 10 % are explained in benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np

import uavland as ul
from uavland import kernel
from uavland.layout import ContactOut

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import header_lines, machine_info, now_iso, print_json, versions  # noqa: E402
from bench_step import MuJoCoBench, build_uavland  # noqa: E402

try:
    import mujoco
except ImportError:  # pragma: no cover - reported
    mujoco = None

TOUCHDOWN_SPEED = 1.5  # [m/s]
SETTLE_SPEED_MPS = 5e-3
TAIL_S = 0.2
IMPEDANCE = 0.99


def drop_figures(
    t: np.ndarray, z: np.ndarray, vz: np.ndarray, touchdown: float, vertical_force: np.ndarray
) -> dict[str, float]:
    """The five figures of a drop, the same way for both engines, from its base height and
    vertical speed, its touchdown and its total vertical contact force per step."""
    moving = np.flatnonzero(np.abs(vz) > SETTLE_SPEED_MPS)
    return {
        "touchdown_time_s": touchdown,
        "settled_height_m": float(np.mean(z[t >= t[-1] - TAIL_S])),
        "rebound_speed_mps": float(np.max(vz[t >= touchdown])),
        "settling_time_s": float(t[moving[-1]]) if moving.size else 0.0,
        "peak_total_vertical_force_n": float(np.max(vertical_force)),
    }


def physics_with_mu(mu: float | None) -> ul.Physics:
    """``Physics.paper()``, with mu_s = mu and mu_m at the paper's ratio (None: as it is)."""
    ph = ul.Physics.paper()
    if mu is None:
        return ph
    ratio = ph.friction.mu_m / ph.friction.mu_s
    friction = dataclasses.replace(ph.friction, mu_s=mu, mu_m=mu * ratio)
    return dataclasses.replace(ph, friction=friction)


def uavland_drop(dt: float, duration: float, mu: float | None = None) -> dict[str, Any]:
    """The drop in uavland: the five figures, and the contact numbers MuJoCo is set from."""
    result = ul.drop_test(
        None,
        ul.Flat(),
        vz=TOUCHDOWN_SPEED,
        duration=duration,
        dt=dt,
        log_rate=1.0 / dt,
        physics=physics_with_mu(mu),
    )
    tr = result.trajectory
    fn_applied = (
        tr.contact[:, :, ContactOut.APPLIED_NORMAL_FORCE] * tr.contact[:, :, ContactOut.NORMAL_Z]
    )
    figures = drop_figures(
        tr.time,
        tr.base_position[:, 2],
        tr.base_linear_velocity[:, 2],
        float(np.nanmin(tr.touchdown_times)),
        fn_applied.sum(axis=1),
    )
    # The peak compared is the law's supremum (converged); the applied one is dt-dependent.
    applied = figures.pop("peak_total_vertical_force_n")
    return {
        **figures,
        "peak_total_vertical_force_n": float(np.sum(tr.peak_normal_force)),
        "peak_total_applied_n": applied,
        "wall_time_s": float(tr.meta["wall_time_s"]),
    }


def mujoco_drop(
    dt: float, duration: float, mu: float | None = None, gripped: bool = False
) -> dict[str, Any]:
    """The drop in MuJoCo with the contact set from uavland's K and D (and mu, see above).

    ``gripped``: per unit of the footpad's normal effective mass with its tangential motion
    held (the Schur complement of uavland's Delassus matrix) instead of the free one.
    """
    vehicle, adaptation, _, q0 = build_uavland(dt)
    ph = physics_with_mu(mu)
    sim_paper = ul.Simulation(
        vehicle, ul.Flat(), ph, dt=dt, targets=adaptation.motor_targets(vehicle)
    )
    # the footpad's normal effective mass at rest, from uavland's Delassus matrix
    engine = sim_paper.engine_arrays()
    kernel.kinematics(q0, np.zeros(vehicle.nv), *engine.arrays)
    sim_paper.refresh_effective_masses(q0, engine=engine)
    g_n = float(engine.contact_inverse_mass[2, 2])
    if gripped:  # the normal inverse mass with every footpad's tangential motion held
        w = np.asarray(engine.contact_inverse_mass)
        normal = [3 * c + 2 for c in range(vehicle.n_footpads)]
        tangent = [k for k in range(w.shape[0]) if k not in normal]
        w_nt = w[np.ix_(normal, tangent)]
        schur = w[np.ix_(normal, normal)] - w_nt @ np.linalg.solve(
            w[np.ix_(tangent, tangent)], w_nt.T
        )
        g_n = float(schur[0, 0])
    n = vehicle.n_footpads
    weight = vehicle.total_mass * ph.gravity
    static = (weight / (n * ph.contact.stiffness)) ** (2.0 / 3.0)
    k_lin = ph.contact.stiffness * math.sqrt(static)  # the secant at the static depth
    k_ref, b_ref = k_lin * g_n, ph.contact.damping * g_n  # per unit effective mass
    bench = MuJoCoBench(vehicle, sim_paper, dt)
    root = ET.fromstring(bench.xml)
    collide = 0
    for geom in root.iter("geom"):
        name = geom.get("name", "")
        if name == "ground" or name.endswith("_sphere"):
            geom.set("solref", f"{-k_ref!r} {-b_ref!r}")
            geom.set("solimp", f"{IMPEDANCE} {IMPEDANCE} 0.001")
            if ph.friction.mu_s == 0.0:
                geom.set("condim", "1")  # frictionless: the normal constraint alone
            else:
                geom.set("friction", f"{ph.friction.mu_s!r} 0.005 0.0001")
            collide += 1
        else:  # the URDF's own collision shapes: only the footpad spheres touch the ground
            geom.set("contype", "0")
            geom.set("conaffinity", "0")
    assert collide == vehicle.n_footpads + 1
    xml = ET.tostring(root, encoding="unicode")
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    bench.model, bench.data = model, data
    q = q0.copy()
    q[2] += TOUCHDOWN_SPEED**2 / (2.0 * ph.gravity)
    bench.set_configuration(q)
    steps = int(round(duration / dt))
    t = np.arange(steps + 1) * dt
    z = np.empty(steps + 1)
    vz = np.empty(steps + 1)
    ftot = np.zeros(steps + 1)
    ncon = np.zeros(steps + 1, dtype=int)
    force = np.zeros(6)
    start = time.perf_counter()
    for k in range(steps + 1):
        z[k] = data.qpos[2]
        vz[k] = data.qvel[2]
        ncon[k] = data.ncon
        total = 0.0
        for c in range(data.ncon):
            mujoco.mj_contactForce(model, data, c, force)
            axes = np.asarray(data.contact[c].frame).reshape(3, 3)  # rows: normal, tangents
            total += float(force[:3] @ axes[:, 2])  # the force's world z component
        ftot[k] = total
        if k < steps:
            mujoco.mj_step(model, data)
    wall = time.perf_counter() - start
    touched = np.flatnonzero(ncon > 0)
    touchdown = float(t[touched[0]]) if touched.size else math.nan
    return {
        **drop_figures(t, z, vz, touchdown, ftot),
        "wall_time_s": wall,
        "contact": {
            "g_n_per_kg": g_n,
            "static_depth_m": static,
            "k_secant_n_per_m": k_lin,
            "solref": [-k_ref, -b_ref],
            "solimp": [IMPEDANCE, IMPEDANCE, 0.001],
            "gripped": gripped,
        },
    }


FIGURES = [
    ("touchdown_time_s", "touchdown [s]"),
    ("settled_height_m", "settled base height [m]"),
    ("rebound_speed_mps", "rebound speed [m/s]"),
    ("settling_time_s", "settling time [s]"),
    ("peak_total_vertical_force_n", "peak total vertical force [N]"),
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--dt", type=float, default=1e-4)
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument(
        "--mu", type=float, default=None, help="friction coefficient of both (0: frictionless)"
    )
    ap.add_argument(
        "--gripped",
        action="store_true",
        help="set MuJoCo's solref per the normal effective mass with the footpads gripping",
    )
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if mujoco is None:
        print("SKIP: MuJoCo is not installed (pip install -e '.[bench]')")
        return 0
    machine, vers = machine_info(), versions()
    lines = [f"uavland against MuJoCo ({now_iso()}): the drop on flat ground at 1.5 m/s"]
    lines += header_lines(machine, vers)
    if args.mu is not None and not (math.isfinite(args.mu) and args.mu >= 0.0):
        ap.error(f"--mu must be >= 0, got {args.mu}")
    u = uavland_drop(args.dt, args.duration, args.mu)
    m = mujoco_drop(args.dt, args.duration, args.mu, args.gripped)
    c = m["contact"]
    lines.append(
        f"MuJoCo contact: solref ({c['solref'][0]:.4g}, {c['solref'][1]:.4g}) from the secant "
        f"{c['k_secant_n_per_m']:.4g} N/m at the static depth {1e3 * c['static_depth_m']:.3f} mm "
        f"and D, per the footpad's effective mass 1/{c['g_n_per_kg']:.3f} kg; solimp d = "
        f"{IMPEDANCE}; friction mu_s = {physics_with_mu(args.mu).friction.mu_s:g}"
        + (" (frictionless: condim 1)" if args.mu == 0.0 else "")
    )
    lines += ["", f"{'figure':<42}{'uavland':>12}{'MuJoCo':>12}{'difference':>12}"]
    rows = {}
    for key, label in FIGURES:
        a, b = u[key], m[key]
        rel = (b - a) / abs(a) if a else math.nan
        rows[key] = {"uavland": a, "mujoco": b, "relative_difference": rel}
        lines.append(f"{label:<42}{a:>12.5g}{b:>12.5g}{100 * rel:>+11.1f}%")
    lines.append(
        f"(uavland's peak: the law's supremum, summed; the force it applied, a step's mean, is "
        f"{u['peak_total_applied_n']:.5g} N and depends on dt)"
    )
    print("\n".join(lines), flush=True)
    if args.json:
        print_json(
            {
                "benchmark": "bench_mujoco",
                "date": now_iso(),
                "dt_s": args.dt,
                "duration_s": args.duration,
                "mu_s": physics_with_mu(args.mu).friction.mu_s,
                "machine": machine,
                "versions": vers,
                "uavland": u,
                "mujoco": m,
                "rows": rows,
            }
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
