"""The results store's commands: ``uavland store check FILE``, ``uavland store repair FILE``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from uavland._status import EXIT_FAILED, EXIT_OK, emit_json
from uavland.cli._args import help_of


def add_commands(sub: Any) -> None:
    """Register ``uavland store check FILE`` and ``uavland store repair FILE``."""
    p = sub.add_parser("store", help="results store: check its health, repair a damaged one")
    ssub = p.add_subparsers(dest="store_command", metavar="ACTION", parser_class=type(p))
    c = ssub.add_parser(
        "check",
        help="rows, invalid rows, integrity and leases of a store, read-only "
        "(exit 0 healthy, 1 problems found)",
    )
    c.add_argument("file", metavar="FILE", type=Path, help="results store (SQLite)")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.set_defaults(func=cmd_store_check)
    r = ssub.add_parser(
        "repair",
        help="save every readable valid row into a fresh store at FILE; the damaged original "
        "is kept as FILE.corrupt-TIMESTAMP",
    )
    r.add_argument("file", metavar="FILE", type=Path, help="results store (SQLite)")
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.set_defaults(func=cmd_store_repair)
    p.set_defaults(func=help_of(p))


def _by_reason(counts: dict[str, int]) -> str:
    return ", ".join(f"{n} {reason}" for reason, n in sorted(counts.items()))


def cmd_store_check(args: argparse.Namespace) -> int:
    """``uavland store check FILE``: exit 0 when healthy, 1 when problems were found."""
    import shlex

    from uavland.sweep.store import check_store

    report = check_store(args.file)
    if args.json:
        emit_json(report.to_dict())
        return EXIT_OK if report.healthy else EXIT_FAILED
    if report.schema is None and report.healthy:
        print(f"{report.path}: empty (no results yet; a sweep makes it a store)")
        return EXIT_OK
    invalid = sum(report.invalid.values())
    print(f"{report.path}: uavland results store, schema {report.schema}")
    rows = f"{report.read} read, {report.valid} valid, {invalid} invalid"
    if invalid:
        rows += f" ({_by_reason(report.invalid)})"
    rows += f", {report.unreadable} unreadable rowids"
    if report.table_rows is None:
        rows += "; the table cannot say how many it holds"
    elif report.table_rows != report.read:
        rows += f"; the table says it holds {report.table_rows}"
    print(f"  rows:      {rows}")
    for i, line in enumerate(report.integrity[:10] or ("ok",)):
        print(f"  {'integrity:' if i == 0 else '':<11}{line}")
    if len(report.integrity) > 10:
        print(f"  {'':<11}... {len(report.integrity) - 10} more")
    print(f"  leases:    {report.leases_live} live, {report.leases_stale} stale")
    if report.healthy:
        print("healthy")
        return EXIT_OK
    damaged = bool(report.integrity or report.unreadable or report.table_rows != report.read)
    print(
        f"problems found: 'uavland store repair {shlex.quote(str(args.file))}' saves the "
        f"{report.valid} valid rows into a fresh store"
        + (
            " (a sweep refuses the file as it is)"
            if damaged
            else f" (a sweep would also compute the {invalid} invalid rows again)"
        )
    )
    return EXIT_FAILED


def cmd_store_repair(args: argparse.Namespace) -> int:
    """``uavland store repair FILE``."""
    from uavland.sweep.store import repair_store

    report = repair_store(args.file)
    if args.json:
        emit_json(report.to_dict())
        return EXIT_OK
    if not report.repaired:
        print(f"{report.path} is healthy ({report.kept} rows): nothing to repair")
        return EXIT_OK
    lost = sum(report.dropped.values())
    detail = f" ({_by_reason(report.dropped)})" if lost else ""
    print(
        f"repaired {report.path}: kept {report.kept} rows in a fresh store; lost {lost} "
        f"invalid rows{detail} and {report.unreadable} unreadable rowids"
    )
    print(f"the damaged original is kept as {report.backup}")
    return EXIT_OK


__all__ = ["add_commands", "cmd_store_check", "cmd_store_repair"]
