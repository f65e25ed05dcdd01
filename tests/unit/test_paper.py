"""Unit tests of uavland.paper: the project's one table of the paper's figures, and the guard
that nothing in the repository reads the folders beside it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import conftest
from uavland.calibration import FITTING_SET
from uavland.errors import ParameterError
from uavland.paper import flatten, target, targets
from uavland.validation import PAPER_FIGURES

ROOT = Path(__file__).resolve().parents[2]
SECTIONS = {"vehicle", "drop_test", "landing_cases", "stability_boundary"}


def test_table_has_every_section_and_the_papers_headline_figures() -> None:
    assert set(targets()) == SECTIONS
    assert target("vehicle.total_mass_kg") == 32.8
    assert target("drop_test.step_0_05m.leg1_peak_normal_force_simulink_n") == 2644.0
    assert target("stability_boundary.vy_boundary_at_0deg_mps") == (-1.728, 1.728)


def test_table_is_read_only() -> None:
    with pytest.raises(TypeError):
        targets()["vehicle"]["total_mass_kg"] = 1.0  # type: ignore[index]


def test_table_masses_add_up_to_the_papers_total() -> None:
    v = targets()["vehicle"]
    parts = ["hip_arm", "femur_arm", "tibia_arm", "metatarsus_arm", "shock_absorber", "footpad"]
    total = v["fuselage_mass_kg"] + 4 * sum(v[f"{p}_mass_kg"] for p in parts)
    total += 12 * v["motor_mass_kg"]
    # a dozen one-digit decimals summed: a few ulp of 32 kg
    assert total == pytest.approx(v["total_mass_kg"], abs=1e-12)


@pytest.mark.parametrize("path", ["vehicle.nothing", "nowhere", "vehicle.total_mass_kg.deeper"])
def test_unknown_path_names_what_exists(path: str) -> None:
    with pytest.raises(ParameterError, match="known"):
        target(path)


def test_validation_and_calibration_read_the_table() -> None:
    values = {v for v in flatten().values() if isinstance(v, float)}
    values |= {x for v in flatten().values() if isinstance(v, tuple) for x in v}
    for figure in PAPER_FIGURES:
        if not isinstance(figure.paper, bool):
            assert figure.paper in values, figure.key
    assert FITTING_SET["leg1_peak_normal_force_step_n"] == target(
        "drop_test.step_0_05m.leg1_peak_normal_force_simulink_n"
    )
    assert (
        FITTING_SET["stability_boundary_flat_mps"]
        == target("stability_boundary.vy_boundary_at_0deg_mps")[1]
    )


# A literal that points beside the checkout: the parent folder's sibling that holds the
# project's brief (up one level, then its name), the same through a Path's parent, or its
# reference folder by name. The pattern is assembled from parts, so that no line of this
# file is itself such a literal.
_SIBLING = "sha" + "red"
_BESIDE = re.compile(
    r"\.\./"
    + _SIBLING
    + r"|parent\s*/\s*[\"']"
    + _SIBLING
    + "|"
    + _SIBLING
    + "/reference"
    + r"|[\"']reference[\"']"
)
_SCANNED = ("src", "tests", "benchmarks", "examples", "docs", "Makefile", "pyproject.toml")


def test_no_file_points_beside_the_repository() -> None:
    offenders = []
    for name in _SCANNED:
        base = ROOT / name
        files = [base] if base.is_file() else sorted(base.rglob("*"))
        for path in files:
            if not path.is_file() or "_build" in path.parts or "__pycache__" in path.parts:
                continue
            if path.suffix not in {".py", ".rst", ".md", ".toml", ".cfg", ".txt", ""}:
                continue
            if path == Path(__file__).resolve():
                continue
            for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                if _BESIDE.search(line):
                    offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def test_the_guard_sees_a_file_opened_beside_the_repository() -> None:
    # The audit hook of conftest: an open() beside the checkout is recorded, one inside is not.
    before = len(conftest.OPENED_BESIDE)
    conftest._audit("open", (str(ROOT / "README.md"), "r", 0))
    assert len(conftest.OPENED_BESIDE) == before
    beside = str(ROOT.parent / "a-folder-beside-the-checkout" / "file.toml")
    conftest._audit("open", (beside, "r", 0))
    assert conftest.OPENED_BESIDE[before:] == [beside]
    del conftest.OPENED_BESIDE[before:]  # recorded on purpose: do not fail this test
