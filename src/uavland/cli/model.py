"""The model commands: ``uavland info``, ``uavland urdf`` and ``uavland adapt``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from uavland._outputs import check_output
from uavland._status import EXIT_OK, emit_json
from uavland._version import __version__
from uavland.cli._args import load_vehicle, pair


def _cmd_info(args: argparse.Namespace) -> int:
    vehicle = load_vehicle(args)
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
    touchdown = pair("--at", args.at)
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


def add_commands(sub: Any) -> None:
    """Register ``info``, ``urdf`` and ``adapt`` on uavland's subparsers."""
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
