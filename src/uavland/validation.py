"""The validation report: each published figure of the paper beside uavland's value.

Every row says whether the figure was *fitted* (the calibration saw it) or *held out* (only
predicted), the difference, and whether it is within the 7 % the paper accepted between its
own two tools. The published values come from :mod:`uavland.paper`, the project's own
transcription of the paper's figures.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from uavland.calibration import FITTING_SET
from uavland.errors import StableStepWarning
from uavland.paper import target
from uavland.physics import Physics
from uavland.scenarios import LandingResult, drop_test, landing_case
from uavland.terrain import Slope, Step
from uavland.vehicle.model import Vehicle

#: The paper's own tolerance between its two tools (section 3.2) [-].
PAPER_TOLERANCE = 0.07


@dataclass(frozen=True, slots=True)
class Figure:
    """One published figure.

    Attributes:
        key: Identifier.
        section: Where the paper gives it.
        description: What it is.
        paper: The published value (a number, or a bool for qualitative statements).
        unit: Its unit.
        fitted: Whether the calibration fits it.
    """

    key: str
    section: str
    description: str
    paper: float | bool
    unit: str
    fitted: bool


def _figures() -> tuple[Figure, ...]:
    """The report's figures, their values read from :mod:`uavland.paper`."""
    step = "drop_test.step_0_05m."
    sb = "stability_boundary."
    flat = target(sb + "vy_boundary_at_0deg_mps")
    b20 = target(sb + "vy_boundary_at_20deg_mps")
    case1, case2 = "landing_cases.flat_vy_1_5.", "landing_cases.slope10_vy_minus_0_2."
    return (
        Figure(
            "step_leg1_peak",
            "3.2",
            "leg-1 peak normal force, 0.05 m step",
            target(step + "leg1_peak_normal_force_simulink_n"),
            "N",
            True,
        ),
        Figure(
            "flat_boundary_pos", "4.3", "stability boundary, 0 deg, vy > 0", flat[1], "m/s", True
        ),
        Figure(
            "flat_boundary_neg", "4.3", "stability boundary, 0 deg, vy < 0", flat[0], "m/s", True
        ),
        Figure(
            "slope_leg1_peak",
            "3.2",
            "leg-1 peak normal force, 10 deg slope",
            target("drop_test.slope_10deg.leg1_peak_normal_force_simulink_n"),
            "N",
            False,
        ),
        Figure(
            "touchdown_time",
            "3.2",
            "touchdown after the free fall",
            target("drop_test.touchdown_time_s"),
            "s",
            False,
        ),
        Figure(
            "rebound_time",
            "3.2",
            "time of the rebound (vertical velocity) extreme",
            target("drop_test.vertical_velocity_extreme_time_s"),
            "s",
            False,
        ),
        Figure(
            "step_peak_larger", "3.2", "peak larger on the step than on the slope", True, "", False
        ),
        Figure(
            "case1_settle",
            "4.2",
            "adaptive, 0 deg, vy 1.5: roll settles after",
            target(case1 + "adaptive_roll_settles_after_s"),
            "s",
            False,
        ),
        Figure(
            "case2_settle",
            "4.2",
            "adaptive, 10 deg, vy -0.2: roll settles after",
            target(case2 + "adaptive_roll_settles_after_s"),
            "s",
            False,
        ),
        Figure("adaptive_stable", "4.2", "adaptive gear stable in both cases", True, "", False),
        Figure(
            "case1_conv_overturn",
            "4.2",
            "conventional, 0 deg, vy 1.5: overturns at",
            target(case1 + "conventional_overturn_time_s"),
            "s",
            False,
        ),
        Figure(
            "case2_conv_overturn",
            "4.2",
            "conventional, 10 deg, vy -0.2: overturns at",
            target(case2 + "conventional_overturn_time_s"),
            "s",
            False,
        ),
        Figure("boundary20_neg", "4.3", "stability boundary, 20 deg, vy < 0", b20[0], "m/s", False),
        Figure("boundary20_pos", "4.3", "stability boundary, 20 deg, vy > 0", b20[1], "m/s", False),
        Figure(
            "boundary10_pos",
            "4.3",
            "positive boundary at 10 deg (its minimum)",
            target(sb + "min_positive_boundary_mps"),
            "m/s",
            False,
        ),
        Figure(
            "boundary8_5_neg",
            "4.3",
            "negative boundary at 8.5 deg (its extreme)",
            target(sb + "min_negative_boundary_mps"),
            "m/s",
            False,
        ),
    )


#: The figures of the report (values from :mod:`uavland.paper`, the project's one table).
PAPER_FIGURES: tuple[Figure, ...] = _figures()


@dataclass(frozen=True, slots=True)
class Row:
    """One line of the report."""

    figure: Figure
    value: float | bool | None
    note: str = ""

    @property
    def difference(self) -> float | None:
        """Uavland minus the paper (numbers only)."""
        if isinstance(self.figure.paper, bool) or self.value is None:
            return None
        return float(self.value) - float(self.figure.paper)

    @property
    def relative(self) -> float | None:
        """Difference relative to the paper's value."""
        d = self.difference
        return None if d is None else d / abs(float(self.figure.paper))

    @property
    def within(self) -> bool:
        """Within the paper's 7 % (or equal, for a qualitative statement)."""
        if isinstance(self.figure.paper, bool):
            return self.value == self.figure.paper
        r = self.relative
        return r is not None and abs(r) <= PAPER_TOLERANCE

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        f = self.figure
        return {
            "key": f.key,
            "section": f.section,
            "description": f.description,
            "paper": f.paper,
            "unit": f.unit,
            "uavland": self.value,
            "difference": self.difference,
            "relative": self.relative,
            "role": "fitted" if f.fitted else "held out",
            "within_7_percent": self.within,
            "note": self.note,
        }


def _settle(result: LandingResult) -> float | None:
    value = result.metrics["roll_settle_time_s"]
    return None if value is None else float(value)


def validate(
    vehicle: Vehicle | None = None,
    physics: Physics | None = None,
    *,
    boundaries: bool = True,
    progress: Callable[[str], None] | None = None,
) -> list[Row]:
    """Compute every figure of :data:`PAPER_FIGURES` with the given physics.

    Args:
        vehicle: The vehicle (default the paper's UAV).
        physics: The physics (default :meth:`Physics.paper`).
        boundaries: Also search the stability boundaries (about a minute).
        progress: Optional callable(str) told about each figure.
    """
    physics = physics or Physics.paper()
    say = progress or (lambda _m: None)
    values: dict[str, tuple[float | bool | None, str]] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StableStepWarning)
        say("drop tests")
        step = drop_test(vehicle, Step(step_height=0.05), duration=1.5, physics=physics)
        slope = drop_test(vehicle, Slope(angle_deg=10.0), duration=1.5, physics=physics)
        values["step_leg1_peak"] = (step.metrics["peak_normal_force_n"][0], "")
        values["slope_leg1_peak"] = (slope.metrics["peak_normal_force_n"][0], "")
        values["touchdown_time"] = (step.metrics["touchdown_time_s"], "0.05 m step")
        tr = step.trajectory
        after = tr.time >= (step.metrics["touchdown_time_s"] or 0.0)
        i = int(np.argmin(np.where(after, tr.vertical_velocity, np.inf)))
        values["rebound_time"] = (float(tr.time[i]), "0.05 m step")
        values["step_peak_larger"] = (
            step.metrics["peak_normal_force_n"][0] > slope.metrics["peak_normal_force_n"][0],
            "",
        )
        say("landing cases")
        cases = {}
        for key, (slope_deg, vy) in (("case1", (0.0, 1.5)), ("case2", (10.0, -0.2))):
            for gear in ("adaptive", "conventional"):
                cases[key, gear] = landing_case(
                    slope_deg, vy, gear, vehicle=vehicle, duration=2.5, physics=physics
                )
        for key in ("case1", "case2"):
            values[f"{key}_settle"] = (_settle(cases[key, "adaptive"]), "from touchdown")
            conv = cases[key, "conventional"].metrics
            values[f"{key}_conv_overturn"] = (
                conv["overturn_time_s"],
                "" if conv["overturned"] else "did not overturn within 2.5 s",
            )
        values["adaptive_stable"] = (
            not any(cases[k, "adaptive"].metrics["overturned"] for k in ("case1", "case2")),
            "",
        )
    if boundaries:
        from uavland.sweep import SweepOptions, stability_boundary
        from uavland.sweep.options import spec_of

        say("stability boundaries at 0, 8.5, 10 and 20 deg (uavland.sweep)")
        table = stability_boundary(
            spec_of(vehicle, physics),
            [0.0, 8.5, 10.0, 20.0],
            options=SweepOptions(progress=False),
        )
        for key, slope_deg, side in (
            ("flat_boundary_pos", 0.0, "max"),
            ("flat_boundary_neg", 0.0, "min"),
            ("boundary20_neg", 20.0, "min"),
            ("boundary20_pos", 20.0, "max"),
            ("boundary10_pos", 10.0, "max"),
            ("boundary8_5_neg", 8.5, "min"),
        ):
            b = table.at(slope_deg)
            value = b.vy_max_mps if side == "max" else b.vy_min_mps
            limited = str((b.max_limited_by if side == "max" else b.min_limited_by) or "range")
            note = {
                "transition": "",
                "excluded": "the edge of the paper's excluded region, |vy| tan(alpha) = vz",
                "range": "stable over the whole range, +-15 m/s",
            }.get(limited, limited)
            values[key] = (None if limited == "range" else value, note)
    rows = []
    for fig in PAPER_FIGURES:
        value, note = values.get(fig.key, (None, "not computed"))
        rows.append(Row(fig, value, note))
    return rows


def format_table(rows: list[Row]) -> str:
    """The report as a plain-text table."""
    lines = [
        f"{'figure':<56} {'sec':>4} {'paper':>9} {'uavland':>9} {'diff':>8} {'rel':>7}  "
        f"{'role':<8} 7%",
    ]
    for r in rows:
        f = r.figure
        paper = str(f.paper) if isinstance(f.paper, bool) else f"{f.paper:g}"
        if r.value is None:
            val = "-"
        elif isinstance(r.value, bool):
            val = str(r.value)
        else:
            val = f"{float(r.value):.4g}"
        diff = "" if r.difference is None else f"{r.difference:+.3g}"
        rel = "" if r.relative is None else f"{100 * r.relative:+.1f}%"
        role = "fitted" if f.fitted else "held out"
        mark = "yes" if r.within else "NO"
        desc = f"{f.description} [{f.unit}]" if f.unit else f.description
        lines.append(
            f"{desc:<56} {f.section:>4} {paper:>9} {val:>9} {diff:>8} {rel:>7}  {role:<8} {mark}"
            + (f"  ({r.note})" if r.note else "")
        )
    return "\n".join(lines)


def format_rst(rows: list[Row], physics_note: str = "") -> str:
    """The report as a reStructuredText list-table (for the docs)."""
    out = [
        ".. list-table::",
        "   :header-rows: 1",
        "",
        "   * - figure",
        "     - section",
        "     - paper",
        "     - uavland",
        "     - difference",
        "     - role",
        "     - within 7 %",
    ]
    for r in rows:
        d = r.to_dict()
        val = d["uavland"]
        val_s = "--" if val is None else (str(val) if isinstance(val, bool) else f"{val:.4g}")
        rel = d["relative"]
        diff_s = "" if d["difference"] is None else f"{d['difference']:+.3g} ({100 * rel:+.1f} %)"
        unit = f" [{d['unit']}]" if d["unit"] else ""
        note = f" ({d['note']})" if d["note"] else ""
        note = note.replace("|", "\\|")  # not an RST substitution
        out += [
            f"   * - {d['description']}{unit}",
            f"     - {d['section']}",
            f"     - {d['paper']}",
            f"     - {val_s}{note}",
            f"     - {diff_s}",
            f"     - {d['role']}",
            f"     - {'yes' if d['within_7_percent'] else 'no'}",
        ]
    if physics_note:
        out += ["", physics_note]
    return "\n".join(out) + "\n"


def report(rows: list[Row]) -> dict[str, Any]:
    """JSON-ready report with counts."""
    held = [r for r in rows if not r.figure.fitted]
    return {
        "rows": [r.to_dict() for r in rows],
        "held_out_within_7_percent": sum(r.within for r in held),
        "held_out": len(held),
        "fitting_set": dict(FITTING_SET),
        "tolerance": PAPER_TOLERANCE,
        "generated_unix_s": time.time(),
    }
