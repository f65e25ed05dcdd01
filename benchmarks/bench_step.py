#!/usr/bin/env python
"""Speed of one uavland simulation step, side by side with a lone pin.aba call and MuJoCo.

Run: ``python benchmarks/bench_step.py [--dt 1e-4] [--steps N] [--repeats R] [--json]
[--strict]``.

Measured in one run, in interleaved rounds (the order of the blocks rotates from round to round;
medians and minima over the rounds are reported, and each ratio is taken within a round, then
its median over the rounds):

a. ``pin.aba(model, data, q, v, tau)`` alone, in a tight Python loop, on the simulation's model
   (``sim.model``, ``sim.data``) at the standing state;
b. uavland's full step: ``Simulation.run`` of the paper's UAV standing on flat ground after
   ``adapt()`` (twelve servos, four contacts, four absorbers), ``log_rate=10``, as
   ``wall_time_s / steps`` of the trajectory's meta, with the default ``dynamics="compiled"``
   (uavland's compiled ABA and the step kernel, a block of steps per call); for information,
   the same run with ``dynamics="pinocchio"`` (``pin.aba`` from Python for each of the step's
   solves, the reference path);
c. MuJoCo's ``mj_step`` on the same vehicle (the URDF converted by MuJoCo, then a free joint,
   footpad spheres against a ground plane, position servos with damping on the motor joints
   and a spring-damper on each ankle standing in for its absorber), standing on the ground, at
   the same dt, in a Python loop (and, for information, ``mj_step(m, d, nstep=N)``'s C loop).

Targets (issue 15, which added the contacts' sub-steps): uavland's full step <= 1.2 x the lone
``pin.aba`` call and <= 0.5 x MuJoCo's ``mj_step``. A miss is reported (exit code 0) unless
``--strict``. A profile of the step by pieces (the compiled block, its ABA, one step's stages
as separate calls, numba's dispatch, the Delassus matrix, ``run``'s bookkeeping) says
where the time goes.
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import sys
import tempfile
import time
import warnings
import xml.etree.ElementTree as ET
from typing import Any

import numba as nb
import numpy as np
import pinocchio as pin

import uavland as ul
from uavland import aba as compiled
from uavland import kernel
from uavland.layout import Energy, Header
from uavland.simulation import (
    Simulation,
    State,
)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import (  # noqa: E402
    header_lines,
    machine_info,
    now_iso,
    print_json,
    summary,
    versions,
)

try:
    import mujoco
except ImportError:  # pragma: no cover - reported as a skipped comparison
    mujoco = None

#: The issue's targets.
TARGET_VS_ABA = 1.2
TARGET_VS_MUJOCO = 0.5
#: Logging rate of the timed run() [Hz] (the issue's "low rate").
LOG_RATE_HZ = 10.0
#: Simulated time to let the vehicle settle on the ground before the steady-state blocks [s].
SETTLE_S = 0.3
#: The same for MuJoCo (cheap, and its stand-in ankle springs ring a little longer) [s].
SETTLE_MUJOCO_S = 1.0


# ----------------------------------------------------------------------------- uavland set-up
def build_uavland(
    dt: float, dynamics: str = "compiled"
) -> tuple[ul.Vehicle, Any, Simulation, np.ndarray]:
    """The paper's UAV adapted to flat ground: vehicle, adaptation, simulation, touching q."""
    vehicle = ul.Vehicle.paper()
    terrain = ul.Flat()
    adaptation = ul.adapt(vehicle, terrain)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sim = Simulation(
            vehicle,
            terrain,
            dt=dt,
            targets=adaptation.motor_targets(vehicle),
            dynamics=dynamics,
        )
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    q0 = adaptation.configuration(vehicle)
    return vehicle, adaptation, sim, q0


def standing_state(sim: Simulation, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(q, v) of the simulation's model after SETTLE_S on the ground (writable copies)."""
    tr = sim.run(State(0.0, q0, np.zeros(0)), SETTLE_S, log_rate=LOG_RATE_HZ)
    return np.array(tr.q[-1]), np.array(tr.v[-1])


# ----------------------------------------------------------------------------- MuJoCo model
def ankle_spring(vehicle: ul.Vehicle, sim: Simulation) -> dict[str, float]:
    """Rotational stand-in of the absorber about the ankle, from its lever at rest.

    With r = dL/d(theta) the absorber's lever at the rest angle (L its length), the absorber's
    torque F r, F = F0 + K s + D s_dot and s = -r (theta - theta_rest), is
    ``F0 r - K r^2 (theta - theta_rest) - D r^2 theta_dot``: a joint spring of stiffness K r^2
    and damping D r^2 whose reference angle sits F0 / (K r) beyond the rest angle (the preload),
    with the rest angle as the extension stop and s_max / r of travel to the compression stop.
    """
    model = vehicle.model
    data = model.createData()
    q = vehicle.nominal_configuration()
    leg, ab = vehicle.legs[0], vehicle.absorbers[0]

    def length(qq: np.ndarray) -> float:
        pin.framesForwardKinematics(model, data, qq)
        d = data.oMf[ab.lower_frame_id].translation - data.oMf[ab.upper_frame_id].translation
        return float(np.linalg.norm(d))

    eps = 1e-6
    qp, qm = q.copy(), q.copy()
    qp[leg.ankle_idx_q] += eps
    qm[leg.ankle_idx_q] -= eps
    r = (length(qp) - length(qm)) / (2.0 * eps)
    a = sim.physics.absorber
    theta_rest = float(q[leg.ankle_idx_q])
    k_rot = a.stiffness * r * r
    other_end = theta_rest - ab.max_stroke / r
    return {
        "lever_m": r,
        "stiffness_nm_per_rad": k_rot,
        "damping_nms_per_rad": a.damping * r * r,
        "springref_rad": theta_rest + a.preload / (a.stiffness * r),
        "range_lo_rad": min(theta_rest, other_end),
        "range_hi_rad": max(theta_rest, other_end),
        "theta_rest_rad": theta_rest,
    }


def build_mjcf(
    vehicle: ul.Vehicle, sim: Simulation, dt: float, fuse: bool = False
) -> tuple[str, dict[str, Any]]:
    """MJCF of the vehicle: MuJoCo's conversion of uavland's URDF, then edited with etree.

    The conversion keeps the URDF's static links as bodies (``fusestatic="false"``) so that the
    footpad spheres go on the footpad contact frames. With ``fuse`` the edited model is compiled
    with ``fusestatic="true"``: MuJoCo then merges the static bodies (50 -> 18) into their
    parents, geoms included; the same physics, cheaper, closer to Pinocchio's model, whose
    fixed-joint links are merged too.
    """
    assert mujoco is not None
    text = vehicle.urdf_text
    if text is None:
        raise RuntimeError("the vehicle has no URDF text")
    head = text.index("<robot")
    head = text.index(">", head) + 1
    text = (
        text[:head]
        + '\n  <mujoco><compiler discardvisual="true" fusestatic="false"/></mujoco>'
        + text[head:]
    )
    converted = mujoco.MjModel.from_xml_string(text)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "uav.xml")
        mujoco.mj_saveLastXML(path, converted)
        root = ET.parse(path).getroot()
    worldbody = root.find("worldbody")
    assert worldbody is not None
    base = worldbody.find("body")
    assert base is not None
    base.insert(0, ET.Element("freejoint", name="root"))
    compiler = root.find("compiler")
    if compiler is None:
        compiler = ET.Element("compiler")
        root.insert(0, compiler)
    compiler.set("fusestatic", "true" if fuse else "false")
    ph = sim.physics
    mu = ph.friction.mu_s
    # A contact time constant well above 2 dt (MuJoCo's advice), critically damped.
    timeconst = max(2e-3, 4.0 * dt)
    opt = ET.Element(
        "option", timestep=repr(dt), gravity=f"0 0 {-ph.gravity!r}", integrator="Euler"
    )
    root.insert(1, opt)
    ET.SubElement(
        worldbody,
        "geom",
        name="ground",
        type="plane",
        size="0 0 1",
        contype="0",
        conaffinity="1",
        friction=f"{mu} 0.005 0.0001",
        solref=f"{timeconst} 1",
    )
    for fp in vehicle.footpads:
        body = root.find(f".//body[@name='{fp.name}']")
        if body is None:
            raise RuntimeError(f"MuJoCo's conversion lost the footpad body {fp.name}")
        ET.SubElement(
            body,
            "geom",
            name=f"{fp.name}_sphere",
            type="sphere",
            size=repr(fp.radius),
            contype="1",
            conaffinity="0",
            density="0",
            friction=f"{mu} 0.005 0.0001",
            solref=f"{timeconst} 1",
        )
    servo = ph.servo
    spring = ankle_spring(vehicle, sim)
    actuators = ET.SubElement(root, "actuator")
    for leg in vehicle.legs:
        for name in leg.joint_names[:3]:
            joint = root.find(f".//joint[@name='{name}']")
            assert joint is not None
            joint.set("damping", repr(servo.kd))
            ET.SubElement(
                actuators,
                "position",
                name=f"{name}_servo",
                joint=name,
                kp=repr(servo.kp),
                forcelimited="true",
                forcerange=f"{-sim.torque_limit!r} {sim.torque_limit!r}",
            )
        ankle = root.find(f".//joint[@name='{leg.joint_names[3]}']")
        assert ankle is not None
        ankle.set("stiffness", repr(spring["stiffness_nm_per_rad"]))
        ankle.set("damping", repr(spring["damping_nms_per_rad"]))
        ankle.set("springref", repr(spring["springref_rad"]))
        ankle.set("limited", "true")
        ankle.set("range", f"{spring['range_lo_rad']!r} {spring['range_hi_rad']!r}")
    info = {
        "source": "mujoco URDF conversion (discardvisual, fusestatic=false) + etree edits",
        "fusestatic": fuse,
        "contact_solref": [timeconst, 1.0],
        "friction": mu,
        "servo_kp": servo.kp,
        "servo_kd_joint_damping": servo.kd,
        "servo_forcerange": sim.torque_limit,
        "ankle_spring": spring,
    }
    return ET.tostring(root, encoding="unicode"), info


class MuJoCoBench:
    """The MuJoCo model, its data, and the mapping from uavland's configuration."""

    def __init__(self, vehicle: ul.Vehicle, sim: Simulation, dt: float, fuse: bool = False) -> None:
        assert mujoco is not None
        self.xml, self.info = build_mjcf(vehicle, sim, dt, fuse)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self.vehicle = vehicle
        self.info.update(
            {
                "integrator": int(self.model.opt.integrator),
                "solver": int(self.model.opt.solver),
                "cone": int(self.model.opt.cone),
                "iterations": int(self.model.opt.iterations),
            }
        )

    def set_configuration(self, q: np.ndarray) -> None:
        """Set qpos from a configuration of the vehicle's Pinocchio model, zero velocity, ctrl."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[0:3] = q[0:3]
        d.qpos[3] = q[6]  # MuJoCo's quaternion is (w, x, y, z), Pinocchio's (x, y, z, w)
        d.qpos[4:7] = q[3:6]
        for leg in self.vehicle.legs:
            for name, iq in zip(leg.joint_names, leg.idx_q, strict=True):
                d.qpos[m.joint(name).qposadr[0]] = q[iq]
            for name, iq in zip(leg.joint_names[:3], leg.idx_q[:3], strict=True):
                d.ctrl[m.actuator(f"{name}_servo").id] = q[iq]
        mujoco.mj_forward(m, d)

    def checks(self, q: np.ndarray) -> dict[str, Any]:
        """Equivalence checks at configuration q: sizes, mass, mass matrix, footpad places."""
        m, d = self.model, self.data
        self.set_configuration(q)
        vm = self.vehicle.model
        vd = vm.createData()
        # Compare at a level base, where both free-joint velocity conventions coincide.
        ql = q.copy()
        ql[3:7] = (0.0, 0.0, 0.0, 1.0)
        self.set_configuration(ql)
        mass_mj = np.zeros((m.nv, m.nv))
        if hasattr(d, "qM"):  # MuJoCo < 4: mj_fullM(m, dst, qM)
            mujoco.mj_fullM(m, mass_mj, d.qM)
        else:  # MuJoCo >= 4: mj_fullM(m, d, dst)
            mujoco.mj_fullM(m, d, mass_mj)
        mass_pin = pin.crba(vm, vd, ql)
        mass_pin = np.triu(mass_pin) + np.triu(mass_pin, 1).T
        perm = np.zeros(vm.nv, dtype=int)  # pin v index -> MuJoCo dof index
        perm[:6] = np.arange(6)
        for j in range(2, vm.njoints):
            perm[vm.joints[j].idx_v] = m.jnt_dofadr[m.joint(vm.names[j]).id]
        mass_mj_pin_order = mass_mj[np.ix_(perm, perm)]
        rel = float(np.max(np.abs(mass_mj_pin_order - mass_pin)) / np.max(np.abs(mass_pin)))
        pads_pin = self.vehicle.footpad_positions(ql)
        pads_mj = np.array(
            [d.geom_xpos[m.geom(f"{fp.name}_sphere").id] for fp in self.vehicle.footpads]
        )
        self.set_configuration(q)
        return {
            "nv": int(m.nv),
            "nq": int(m.nq),
            "nu": int(m.nu),
            "nbody": int(m.nbody),
            "total_mass_kg": float(np.sum(m.body_mass)),
            "mass_matrix_max_rel_diff_vs_pin": rel,
            "footpad_position_max_diff_m": float(np.max(np.abs(pads_mj - pads_pin))),
        }

    def settle(self, q: np.ndarray, duration: float) -> None:
        """Put the vehicle on the ground at q and let it settle for a duration [s]."""
        self.set_configuration(q)
        n = int(round(duration / self.model.opt.timestep))
        mujoco.mj_step(self.model, self.data, nstep=n)


# ----------------------------------------------------------------------------- timed blocks
def time_aba(sim: Simulation, q: np.ndarray, v: np.ndarray, tau: np.ndarray, n: int) -> float:
    """a. us per lone pin.aba call."""
    model, data, aba = sim.model, sim.data, pin.aba
    t0 = time.perf_counter()
    for _ in range(n):
        aba(model, data, q, v, tau)
    return (time.perf_counter() - t0) / n * 1e6


def time_run(sim: Simulation, q0: np.ndarray, n: int) -> tuple[float, dict[str, Any]]:
    """b. us per step of Simulation.run from the touching configuration (wall_time_s / steps)."""
    tr = sim.run(State(0.0, q0, np.zeros(0)), n * sim.dt, log_rate=LOG_RATE_HZ)
    steps = int(tr.meta["steps"])
    ints, _, work = sim.engine_arrays().arrays
    active = np.asarray(tr.contact_active)
    return tr.meta["wall_time_s"] / steps * 1e6, {
        "steps": steps,
        "contacts_active_at_end": int(active[-1].sum()),
        "min_contacts_active_in_logs": int(active.sum(axis=1).min()),
        "final_max_abs_v": float(np.max(np.abs(tr.v[-1]))),
        "delassus_computed": compiled.delassus_count(ints, work),
    }


def time_mujoco(mj: MuJoCoBench, n: int) -> tuple[float, dict[str, Any]]:
    """c. us per mj_step call from a Python loop; and the contact and solver state at the end."""
    m, d, step = mj.model, mj.data, mujoco.mj_step
    t0 = time.perf_counter()
    for _ in range(n):
        step(m, d)
    elapsed = time.perf_counter() - t0
    state = {
        "ncon": int(d.ncon),
        "solver_niter": int(np.asarray(d.solver_niter).ravel()[0]),
        "max_abs_qvel": float(np.max(np.abs(d.qvel))),
    }
    return elapsed / n * 1e6, state


def time_mujoco_nstep(mj: MuJoCoBench, n: int) -> float:
    """c'. us per step of mj_step(m, d, nstep=n): MuJoCo's own C loop (information only)."""
    t0 = time.perf_counter()
    mujoco.mj_step(mj.model, mj.data, nstep=n)
    return (time.perf_counter() - t0) / n * 1e6


@nb.njit(cache=False)
def _aba_loop(q, v, tau, a, ints, reals, work, n):  # type: ignore[no-untyped-def]
    """n compiled ABA calls in a compiled loop (no dispatch per call)."""
    for _ in range(n):
        compiled.aba_world(q, v, tau, a, ints, reals, work)


@nb.njit(cache=False)
def _delassus_loop(ints, reals, work, n):  # type: ignore[no-untyped-def]
    """n compiled Delassus matrices in a compiled loop (after an ABA call)."""
    for _ in range(n):
        compiled.delassus(ints, reals, work)


@nb.njit(cache=False)
def _noop6(state, a, ints, reals, work, flag):  # type: ignore[no-untyped-def]
    """Same arguments as uavland.aba.compute, no work: the cost of crossing into numba."""
    return 0


@nb.njit(cache=False)
def _compute_loop(state, a, ints, reals, work, n):  # type: ignore[no-untyped-def]
    """n evaluations of one step's stages at the same state, in a compiled loop."""
    for _ in range(n):
        compiled.compute(state, a, ints, reals, work, False)


def profile_pieces(
    sim: Simulation, q: np.ndarray, v: np.ndarray, n: int, log_every: int
) -> dict[str, float]:
    """us per call of each piece of run()'s step (on copies; nothing is kept)."""
    model = sim.model
    ints, reals, work = sim.engine_arrays().arrays
    out: dict[str, float] = {}
    # The compiled path: n steps in one call, from the standing state.
    packed = np.concatenate([q, v, np.zeros(model.nv)])
    acc = np.zeros(model.nv)
    compiled.compute(packed, acc, ints, reals, work, False)
    start_work = work.copy()
    compiled.advance(packed, acc, ints, reals, work, 10)  # compile / warm
    packed = np.concatenate([q, v, np.zeros(model.nv)])
    work[:] = start_work
    compiled.compute(packed, acc, ints, reals, work, False)
    t0 = time.perf_counter()
    failed = compiled.advance(packed, acc, ints, reals, work, n)
    out["compiled_advance"] = (time.perf_counter() - t0) / n * 1e6
    if failed:
        raise RuntimeError("the compiled block diverged while profiled")
    # One step's stages (forces, ABA, contacts with their sub-steps, the second and third
    # solves) at the same state, without the update: the step less stage_advance.
    packed = np.concatenate([q, v, np.zeros(model.nv)])
    work[:] = start_work
    _compute_loop(packed, acc, ints, reals, work, 10)
    work[:] = start_work
    t0 = time.perf_counter()
    _compute_loop(packed, acc, ints, reals, work, n)
    out["compiled_compute"] = (time.perf_counter() - t0) / n * 1e6
    out["substeps_standing"] = float(work[ints[Header.W_ENERGY] + Energy.SUBSTEPS])
    tau = np.zeros(model.nv)
    _aba_loop(q.copy(), v.copy(), tau, acc, ints, reals, work, 10)
    t0 = time.perf_counter()
    _aba_loop(q.copy(), v.copy(), tau, acc, ints, reals, work, n)
    out["compiled_aba"] = (time.perf_counter() - t0) / n * 1e6
    t0 = time.perf_counter()
    for _ in range(n):
        kernel.kinematics(q, v, ints, reals, work)
    out["kernel.kinematics_call"] = (time.perf_counter() - t0) / n * 1e6
    noop = _noop6
    t0 = time.perf_counter()
    for _ in range(n):
        noop(packed, acc, ints, reals, work, False)
    out["numba_dispatch_6_args"] = (time.perf_counter() - t0) / n * 1e6
    _delassus_loop(ints, reals, work, 10)  # after the ABA calls above: their factorization
    t0 = time.perf_counter()
    _delassus_loop(ints, reals, work, n)
    out["compiled_delassus"] = (time.perf_counter() - t0) / n * 1e6
    return out


# ----------------------------------------------------------------------------- main
def verdict(ratio: float | None, target: float) -> str:
    if ratio is None or not math.isfinite(ratio):
        return "SKIP"
    return "PASS" if ratio <= target else "MISS"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dt", type=float, default=1e-4, help="time step [s] (default 1e-4)")
    parser.add_argument(
        "--steps", type=int, default=20000, help="steps per timed block (default 20000)"
    )
    parser.add_argument(
        "--repeats", type=int, default=7, help="interleaved rounds (default 7), plus a warm-up"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    parser.add_argument("--strict", action="store_true", help="exit 1 if a target is missed")
    parser.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo comparison")
    args = parser.parse_args(argv)
    if args.steps < 100 or args.repeats < 1:
        parser.error("--steps must be >= 100 and --repeats >= 1")
    dt, n = float(args.dt), int(args.steps)

    started = now_iso()
    machine, vers = machine_info(), versions()
    vehicle, _, sim, q0 = build_uavland(dt)
    sim_pin = build_uavland(dt, dynamics="pinocchio")[2]
    q_st, v_st = standing_state(sim, q0)
    tau_st = np.zeros(sim.model.nv)
    engine = sim.engine_arrays()
    kernel.kinematics(q_st, v_st, *engine.arrays)
    kernel.stage_forces(q_st, v_st, tau_st, *engine.arrays, False)  # standing tau
    log_every = max(1, int(round(1.0 / (LOG_RATE_HZ * dt))))
    checks: dict[str, Any] = {
        "uavland": {
            "nv": int(sim.model.nv),
            "nq": int(sim.model.nq),
            "total_mass_kg": vehicle.total_mass,
            "contacts": sim.n_contacts,
            "absorbers": sim.n_absorbers,
            "servos": len(sim.servo_idx),
            "servo_mode": sim.info()["servo_mode"],
            "stable_step_s": sim.stable_step,
            "standing_base_z_m": float(q_st[2]),
        }
    }

    mjs: dict[str, MuJoCoBench] = {}
    if mujoco is not None and not args.no_mujoco:
        mjs["mujoco"] = MuJoCoBench(vehicle, sim, dt)
        mjs["mujoco_fused"] = MuJoCoBench(vehicle, sim, dt, fuse=True)
    for key, bench in mjs.items():
        checks[key] = c = bench.checks(q0)
        bench.settle(q0, SETTLE_MUJOCO_S)
        c["contacts_after_settling"] = int(bench.data.ncon)
        c["max_abs_qvel_after_settling"] = float(np.max(np.abs(bench.data.qvel)))
        c["standing_base_z_m"] = float(bench.data.qpos[2])
        if c["nv"] != sim.model.nv or abs(c["total_mass_kg"] - vehicle.total_mass) > 1e-9:
            raise RuntimeError(f"the MuJoCo model is not uavland's vehicle: {c}")
        if c["mass_matrix_max_rel_diff_vs_pin"] > 1e-6:
            raise RuntimeError(f"the MuJoCo model's mass matrix differs from pin's: {c}")
    mj = mjs.get("mujoco")

    blocks = ["aba", "run", "run_pin", *mjs]
    res: dict[str, list[float]] = {b: [] for b in blocks}
    res["mujoco_nstep"] = []
    pieces: dict[str, list[float]] = {}
    run_info: dict[str, Any] = {}
    mj_states: dict[str, list[dict[str, Any]]] = {}
    n_piece = max(1000, n // 4)
    for rnd in range(args.repeats + 1):  # round 0 is the warm-up, not reported
        order = blocks[rnd % len(blocks) :] + blocks[: rnd % len(blocks)]
        got: dict[str, float] = {}
        for b in order:
            gc.collect()
            if b == "aba":
                got[b] = time_aba(sim, q_st, v_st, tau_st, n)
            elif b == "run":
                got[b], run_info = time_run(sim, q0, n)
            elif b == "run_pin":
                got[b], _ = time_run(sim_pin, q0, n)
            else:
                got[b], mj_state = time_mujoco(mjs[b], n)
                mj_states.setdefault(b, []).append(mj_state)
        gc.collect()
        p = profile_pieces(sim, q_st, v_st, n_piece, log_every)
        nstep = time_mujoco_nstep(mj, n) if mj is not None else float("nan")
        if rnd == 0:
            continue
        for b, val in got.items():
            res[b].append(val)
        res["mujoco_nstep"].append(nstep)
        for key, val in p.items():
            pieces.setdefault(key, []).append(val)

    per_round = {
        "run_over_aba": [r / a for r, a in zip(res["run"], res["aba"], strict=True)],
        "run_pin_over_aba": [r / a for r, a in zip(res["run_pin"], res["aba"], strict=True)],
    }
    for key in mjs:
        for num in ("run", "run_pin"):
            per_round[f"{num}_over_{key}"] = [
                r / m for r, m in zip(res[num], res[key], strict=True)
            ]
    times = {k: summary(v) for k, v in res.items() if v and all(math.isfinite(x) for x in v)}
    ratios = {k: summary(v) for k, v in per_round.items()}
    for k in list(ratios):
        num, den = k.split("_over_")
        ratios[k]["of_minima"] = times[num]["min"] / times[den]["min"]
    r_aba = ratios["run_over_aba"]["median"]
    r_mj = ratios["run_over_mujoco"]["median"] if "run_over_mujoco" in ratios else None
    targets = {
        "run_over_aba": {"target": TARGET_VS_ABA, "ratio": r_aba},
        "run_over_mujoco": {"target": TARGET_VS_MUJOCO, "ratio": r_mj},
    }
    for key in ("run_pin_over_aba",):
        targets[key] = {
            "target": TARGET_VS_ABA,
            "ratio": ratios[key]["median"],
            "informational": True,
        }
    for key in ("run_pin_over_mujoco", "run_over_mujoco_fused"):
        if key in ratios:
            targets[key] = {
                "target": TARGET_VS_MUJOCO,
                "ratio": ratios[key]["median"],
                "informational": True,
            }
    for t in targets.values():
        t["verdict"] = verdict(t["ratio"], t["target"])
        if t["verdict"] == "MISS":
            t["over_target_pct"] = 100.0 * (t["ratio"] / t["target"] - 1.0)
    med = {k: v["median"] for k, v in times.items()}
    pm = {k: summary(v)["median"] for k, v in pieces.items()}
    # Where a step of the default (compiled) run() goes.
    profile = {
        "compiled_aba": pm["compiled_aba"],
        "stages_less_aba": pm["compiled_compute"] - pm["compiled_aba"],
        "update_and_block": pm["compiled_advance"] - pm["compiled_compute"],
        "delassus_amortised": pm["compiled_delassus"]
        * run_info["delassus_computed"]
        / run_info["steps"],
    }
    accounted = sum(profile.values())
    profile["unattributed"] = med["run"] - accounted
    profile["run_measured"] = med["run"]
    budget = {
        "aba_target_us": TARGET_VS_ABA * med["aba"],
        "mujoco_target_us": TARGET_VS_MUJOCO * med["mujoco"] if "mujoco" in med else None,
    }

    # ------------------------------------------------------------------ table
    lines = [
        f"uavland step benchmark ({started}): dt = {dt:g} s, {n} steps per block, "
        f"{args.repeats} interleaved rounds after a warm-up",
        *header_lines(machine, vers),
        "model: uavland nv = {nv}, {m:.4g} kg, {c} contacts, {a} absorbers, {s} servos".format(
            nv=checks["uavland"]["nv"],
            m=checks["uavland"]["total_mass_kg"],
            c=checks["uavland"]["contacts"],
            a=checks["uavland"]["absorbers"],
            s=checks["uavland"]["servos"],
        ),
    ]
    for key in mjs:
        c = checks[key]
        lines.append(
            f"       {'MuJoCo' if key == 'mujoco' else 'fused':<7} nv = {c['nv']}, "
            f"{c['total_mass_kg']:.4g} kg, {c['nbody']} bodies, {c['nu']} position servos, "
            f"{c['contacts_after_settling']} contacts standing; vs pin: mass matrix max rel "
            f"diff {c['mass_matrix_max_rel_diff_vs_pin']:.1e}, footpads "
            f"{c['footpad_position_max_diff_m']:.1e} m"
        )
    lines.append(
        f"run(): {run_info.get('contacts_active_at_end')} contacts active at the end "
        f"(min {run_info.get('min_contacts_active_in_logs')} over the logged samples), "
        f"log_rate {LOG_RATE_HZ:g} Hz, the Delassus matrix computed at "
        f"{run_info['delassus_computed']} of its {run_info['steps']} steps"
    )
    lines.append(
        "standing base height: uavland "
        f"{checks['uavland']['standing_base_z_m']:.4f} m"
        + "".join(f", {k} {checks[k]['standing_base_z_m']:.4f} m" for k in mjs)
        + f" (touching, unloaded: {q0[2]:.4f} m)"
    )
    states = [st for sts in mj_states.values() for st in sts]
    if states:
        ncons = [st["ncon"] for st in states]
        iters = [st["solver_niter"] for st in states]
        lines.append(
            f"MuJoCo while timed: {min(ncons)}-{max(ncons)} contacts, solver iterations "
            f"{min(iters)}-{max(iters)} per step at block ends, max |qvel| "
            f"{max(st['max_abs_qvel'] for st in states):.1e} (standing, steady contact)"
        )
    lines += ["", f"{'us per step':<46}{'median':>9}{'min':>9}{'max':>9}"]
    labels = [
        ("aba", "a.  pin.aba, lone call"),
        ("run", "b.  uavland Simulation.run (full step)"),
        ("run_pin", "b'. run, dynamics='pinocchio' (info)"),
        ("mujoco", "c.  MuJoCo mj_step (Python loop)"),
        ("mujoco_nstep", "c'. MuJoCo mj_step(nstep=N) (C loop, info)"),
        ("mujoco_fused", "c''. MuJoCo mj_step, static bodies fused"),
    ]
    for key, label in labels:
        if key in times:
            t = times[key]
            lines.append(f"{label:<46}{t['median']:>9.2f}{t['min']:>9.2f}{t['max']:>9.2f}")
    lines += [
        "",
        f"{'ratio (per round, median)':<30}{'median':>8}{'of minima':>11}{'target':>9}  verdict",
    ]
    rlabels = [
        ("run_over_aba", "uavland run / aba"),
        ("run_over_mujoco", "uavland run / MuJoCo"),
        ("run_pin_over_aba", "run pinocchio / aba (info)"),
        ("run_pin_over_mujoco", "run pinocchio / MuJoCo (info)"),
        ("run_over_mujoco_fused", "uavland run / fused (info)"),
    ]
    for key, label in rlabels:
        if key not in targets or targets[key]["ratio"] is None:
            lines.append(f"{label:<30}{'-':>8}{'-':>11}{'-':>9}  SKIP (MuJoCo not measured)")
            continue
        t = targets[key]
        r = ratios.get(key)
        extra = f" (+{t['over_target_pct']:.1f} % over)" if t["verdict"] == "MISS" else ""
        lines.append(
            f"{label:<30}{t['ratio']:>8.2f}{r['of_minima'] if r else float('nan'):>11.2f}"
            f"{'<= ' + format(t['target'], 'g'):>9}  {t['verdict']}{extra}"
        )
    rows = [
        ("compiled ABA (uavland.aba.aba_world)", profile["compiled_aba"], ""),
        (
            "the other stages (forces, contacts, solves)",
            profile["stages_less_aba"],
            f"{pm['substeps_standing']:.0f} contact sub-steps a step standing; kinematics "
            f"alone, as its own call: {pm['kernel.kinematics_call']:.2f} us",
        ),
        (
            "the update, and the block's loop",
            profile["update_and_block"],
            f"numba dispatch of one call: {pm['numba_dispatch_6_args']:.2f} us",
        ),
        (
            "the Delassus matrix (uavland.aba.delassus)",
            profile["delassus_amortised"],
            f"{pm['compiled_delassus']:.2f} us a call, at {run_info['delassus_computed']} of "
            f"{run_info['steps']} steps",
        ),
        ("unattributed (logging, block calls, noise)", profile["unattributed"], ""),
        ("= run() measured", profile["run_measured"], ""),
    ]
    lines += ["", "where one run() step goes (us/step, medians):"]
    for label, value, note in rows:
        lines.append(f"  {label:<44}{value:7.2f}" + (f"   ({note})" if note else ""))
    lines += [
        "",
        f"budget: run() <= {budget['aba_target_us']:.2f} us meets the aba target"
        + (
            f", <= {budget['mujoco_target_us']:.2f} us the MuJoCo target"
            if budget["mujoco_target_us"] is not None
            else ""
        )
        + f"; measured {med['run']:.2f} us",
    ]
    print("\n".join(lines), flush=True)

    headline = [targets["run_over_aba"]["verdict"], targets["run_over_mujoco"]["verdict"]]
    ok = all(v == "PASS" for v in headline)
    if args.json:
        print_json(
            {
                "benchmark": "bench_step",
                "date": started,
                "machine": machine,
                "versions": vers,
                "dt_s": dt,
                "steps_per_block": n,
                "repeats": args.repeats,
                "log_rate_hz": LOG_RATE_HZ,
                "us_per_step": times,
                "ratios": ratios,
                "targets": targets,
                "all_targets_pass": ok,
                "profile_us_per_step": profile,
                "pieces_us_per_call": {k: summary(v) for k, v in pieces.items()},
                "budget_us": budget,
                "checks": checks,
                "run_info": run_info,
                "mujoco_state_after_each_block": mj_states,
                "mujoco_models": {k: b.info for k, b in mjs.items()},
            }
        )
    return 1 if (args.strict and not ok) else 0


if __name__ == "__main__":
    sys.exit(main())
