"""The reference paper's published figures: uavland's own transcription, one table.

The figures live in the package data file ``uavland/data/paper_targets.toml`` (every figure
with the section of the paper it comes from). Everything that compares with the paper reads
them from here: the validation report (:mod:`uavland.validation`), the calibration
(:mod:`uavland.calibration`) and the tests. Signs are the paper's (its Z_b points down, see
:mod:`uavland.axes`).

    >>> from uavland.paper import target
    >>> target("drop_test.step_0_05m.leg1_peak_normal_force_simulink_n")
    2644.0
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Mapping
from importlib import resources
from types import MappingProxyType
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from uavland.errors import ParameterError

#: The package data file holding the transcription.
TARGETS_RESOURCE = "data/paper_targets.toml"


def _freeze(value: Any) -> Any:
    """Read-only views of nested tables, tuples for arrays."""
    if isinstance(value, dict):
        return MappingProxyType({k: _freeze(v) for k, v in value.items()})
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    return value


@functools.cache
def targets() -> Mapping[str, Any]:
    """Every published figure, as read-only nested tables (sections of the TOML file)."""
    text = resources.files("uavland").joinpath(TARGETS_RESOURCE).read_text(encoding="utf-8")
    frozen: Mapping[str, Any] = _freeze(tomllib.loads(text))
    return frozen


def target(path: str) -> Any:
    """One figure by its dotted path, e.g. ``"vehicle.total_mass_kg"``.

    Raises:
        ParameterError: No figure has that path (the message lists the table's keys there).
    """
    node: Any = targets()
    walked: list[str] = []
    for part in path.split("."):
        if not isinstance(node, Mapping) or part not in node:
            where = ".".join(walked) or "the table"
            known = sorted(node) if isinstance(node, Mapping) else []
            raise ParameterError("path", f"{path!r}: no {part!r} in {where} (known: {known})")
        node = node[part]
        walked.append(part)
    return node


def flatten(table: Mapping[str, Any] | None = None, prefix: str = "") -> dict[str, Any]:
    """Every figure by dotted path (arrays as tuples), of the whole table by default."""
    table = targets() if table is None else table
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{path}."))
        else:
            out[path] = tuple(value) if isinstance(value, (list, tuple)) else value
    return out


#: Where in the paper each table of the transcription comes from.
SOURCES = {
    "vehicle": "Table 1; section 3.1",
    "drop_test": "section 3.2; Figure 7",
    "landing_cases": "section 4.2; Figure 9",
    "stability_boundary": "section 4.3; Figure 10",
}


def figures_rst() -> str:
    """Every figure as a reStructuredText list-table (the docs build writes it)."""
    lines = [
        ".. list-table::",
        "   :header-rows: 1",
        "   :widths: 55 25 20",
        "",
        "   * - figure (``uavland.paper.target`` path)",
        "     - paper",
        "     - source",
    ]
    for path, value in flatten().items():
        shown = ", ".join(f"{v:g}" for v in value) if isinstance(value, tuple) else f"{value:g}"
        lines += [
            f"   * - ``{path}``",
            f"     - {shown}",
            f"     - {SOURCES[path.split('.')[0]]}",
        ]
    return "\n".join(lines) + "\n"
