"""The one-at-a-time boundary sensitivity (uavland.sensitivity) and ``uavland sensitivity``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

import uavland.calibration as cal
from uavland import sensitivity as sens
from uavland.cli import EXIT_BAD_INPUT, EXIT_OK, main
from uavland.errors import ParameterError
from uavland.landing import OVERTURNED, STABLE, LandingSpec
from uavland.physics import Physics
from uavland.sweep.options import SweepOptions
from uavland.vehicle.params import VehicleParams

# A transition is the middle of two neighbouring lattice speeds (the default resolution, 1 cm/s),
# within half a step of the synthetic boundary, plus the lattice's rounding to 1e-10 m/s.
HALF_STEP = 0.5 * sens.RESOLUTION_MPS + 1e-9


def test_parse_variation() -> None:
    assert sens.parse_variation("friction.mu_s=0.6, 1,2e0") == ("friction.mu_s", [0.6, 1.0, 2.0])
    for bad in ("friction.mu_s", "=1,2", "friction.mu_s=", "x=1,a", "x=nan"):
        with pytest.raises(ParameterError):
            sens.parse_variation(bad)


def test_variations_are_validated_and_coupled() -> None:
    vehicle, physics = VehicleParams(), Physics.paper()
    v = sens.make_variation("friction.mu_s", 2.0, vehicle, physics)
    ratio = physics.friction.mu_m / physics.friction.mu_s
    assert v.physics["friction"]["mu_s"] == 2.0
    assert v.physics["friction"]["mu_m"] == pytest.approx(2.0 * ratio)
    assert v.adjusted == {"friction.mu_m": pytest.approx(2.0 * ratio)}
    stiff = 10.0 * physics.absorber.stop_stiffness
    v = sens.make_variation("absorber.stiffness", stiff, vehicle, physics)
    assert v.physics["absorber"]["stop_stiffness"] == sens.STOP_STIFFNESS_FACTOR * stiff
    v = sens.make_variation("vehicle.fuselage_com_z", 0.2, vehicle, physics)
    assert v.vehicle["fuselage_com_z"] == 0.2 and v.physics == physics.to_dict()
    assert sens.make_variation("gravity", 3.7, vehicle, physics).physics["gravity"] == 3.7
    for name, value, match in (
        ("friction.mu_q", 1.0, "not a field of FrictionParams"),
        ("vehicle.wingspan", 1.0, "not a field of VehicleParams"),
        ("rotor.speed", 1.0, "must be vehicle"),
        ("friction.mu_s", -1.0, "refused"),
        ("vehicle.fuselage_mass", -3.0, "refused"),
        ("servo.mode", 1.0, "is not a number"),
    ):
        with pytest.raises(ParameterError, match=match) as info:
            sens.make_variation(name, value, vehicle, physics)
        assert name in str(info.value)


def _synthetic_boundary(monkeypatch: pytest.MonkeyPatch, seen: list[dict[str, Any]]) -> None:
    """The one classifier replaced (inline): stable below |vy| = 4 - mu_s, always for mu_s < 1."""

    def classify(spec: LandingSpec, slope: float, vy: float, **_: Any) -> tuple[str, dict]:
        seen.append({"slope": slope, "vy": vy, "gear": spec.gear})
        assert spec.physics is not None
        mu = spec.physics.friction.mu_s
        return (STABLE if mu < 1.0 or abs(vy) < 4.0 - mu else OVERTURNED), {}

    monkeypatch.setattr("uavland.sweep.tasks.classify", classify)


def test_rows_come_back_in_order_with_the_search_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[dict[str, Any]] = []
    _synthetic_boundary(monkeypatch, seen)
    reported: list[sens.SensitivityRow] = []
    rows = sens.boundary_sensitivity(
        {"friction.mu_s": [1.5, 2.0], "contact.damping": [1000.0]},
        slope_deg=5.0,
        sign=-1,
        workers=1,
        resolution=0.02,
        physics=cal.with_friction(Physics.paper(), 0.8),
        progress=reported.append,
    )
    assert [(r.parameter, r.value) for r in rows] == [
        (None, None),
        ("friction.mu_s", 1.5),
        ("friction.mu_s", 2.0),
        ("contact.damping", 1000.0),
    ]
    found = [r.boundary_mps for r in rows]
    assert found[0] is None and found[3] is None
    # within half a lattice step of the synthetic boundary, -(4 - mu_s)
    assert found[1] == pytest.approx(-2.5, abs=0.01 + 1e-9)
    assert found[2] == pytest.approx(-2.0, abs=0.01 + 1e-9)
    assert sorted(reported, key=rows.index) == rows
    assert all(s["slope"] == 5.0 and s["vy"] < 0.0 and s["gear"] == "adaptive" for s in seen)
    assert max(-s["vy"] for s in seen) <= sens.VY_MAX_MPS


def test_a_store_is_reused(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    seen: list[dict[str, Any]] = []
    _synthetic_boundary(monkeypatch, seen)
    db = tmp_path / "sensitivity.sqlite"
    options = SweepOptions(executor="inline", db=db, progress=False)
    kwargs: dict[str, Any] = {"resolution": 0.05, "options": options}
    first = sens.boundary_sensitivity({"friction.mu_s": [1.5, 2.0]}, **kwargs)
    ran = len(seen)
    again = sens.boundary_sensitivity({"friction.mu_s": [1.5, 2.0]}, **kwargs)
    assert ran > 0 and len(seen) == ran
    assert [r.boundary_mps for r in again] == [r.boundary_mps for r in first]


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"sign": 0}, "sign"),
        ({"gear": "tripod"}, "gear"),
        ({"vy_max": -1.0}, "vy_max"),
        ({"resolution": 0.0}, "resolution"),
        ({"scan": 0.001}, "scan"),
        ({"slope_deg": 95.0}, "slope_deg"),
        ({"workers": 0}, "workers"),
        ({"workers": 2, "options": SweepOptions(executor="inline")}, "workers"),
    ],
)
def test_bad_settings_are_refused_before_anything_runs(kwargs: dict[str, Any], name: str) -> None:
    with pytest.raises(ParameterError) as info:
        sens.boundary_sensitivity({"friction.mu_s": [1.0]}, **kwargs)
    assert info.value.field == name


def test_real_search_in_processes_equals_the_inline_one() -> None:
    """With the footpads practically stuck (mu_s = 5) the vehicle tips below 4 m/s on flat
    ground, where the baseline stays up; two worker processes find the same numbers as one
    (each landing is deterministic)."""
    settings = {"vy_max": 4.0, "resolution": 0.05, "scan": 0.5}
    inline = sens.boundary_sensitivity({"friction.mu_s": [5.0]}, workers=1, **settings)
    pooled = sens.boundary_sensitivity({"friction.mu_s": [5.0]}, workers=2, **settings)
    assert [r.boundary_mps for r in inline] == [r.boundary_mps for r in pooled]
    baseline, stuck = inline
    assert baseline.boundary_mps is None
    assert stuck.boundary_mps is not None and 0.0 < stuck.boundary_mps < 4.0


def test_cli_sensitivity(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # a synthetic boundary at 2 mu_s (stable below it), found within half of 1 cm/s
    monkeypatch.setattr(
        "uavland.sweep.tasks.classify",
        lambda spec, s, vy, **k: (
            STABLE if abs(vy) < 2.0 * spec.physics.friction.mu_s else OVERTURNED,
            {},
        ),
    )
    out_csv = tmp_path / "rows.csv"
    argv = ["sensitivity", "--vary", "friction.mu_s=1,2", "--workers", "1", "--csv", str(out_csv)]
    assert main([*argv, "--json"]) == EXIT_OK
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [r["boundary_mps"] for r in payload["rows"]] == [
        pytest.approx(2.0 * Physics.paper().friction.mu_s, abs=HALF_STEP),
        pytest.approx(2.0, abs=HALF_STEP),
        pytest.approx(4.0, abs=HALF_STEP),
    ]
    lines = out_csv.read_text().splitlines()
    assert lines[0].startswith("parameter,value,boundary_mps") and len(lines) == 4
    assert main(argv) == EXIT_OK
    captured = capsys.readouterr()
    assert "friction.mu_s" in captured.out and "(baseline)" in captured.out
    assert main([*argv, "--set", "friction.mu_s=3"]) == EXIT_OK
    assert "baseline: friction.mu_s = 3" in capsys.readouterr().out
    assert "friction.mu_s = 2: +3.995 m/s" in captured.err  # progress, one line per row
    assert main(["sensitivity", "--vary", "friction.nope=1"]) == EXIT_BAD_INPUT
    assert "friction.nope" in capsys.readouterr().err
    # --set moves the baseline: mu_s = 3 there, the variation's rows unchanged
    assert main([*argv, "--set", "friction.mu_s=3", "--json"]) == EXIT_OK
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert payload["baseline"] == {"friction.mu_s": 3.0}
    assert [r["boundary_mps"] for r in payload["rows"]] == [
        pytest.approx(v, abs=HALF_STEP) for v in (6.0, 2.0, 4.0)
    ]
    assert main([*argv, "--set", "friction.mu_s=3,4"]) == EXIT_BAD_INPUT
