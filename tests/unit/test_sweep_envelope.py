"""Unit tests of the landing envelope: queries, conservative interpolation, files, stores."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from uavland.errors import ParameterError
from uavland.sweep.boundary import stability_boundary
from uavland.sweep.envelope import LandingEnvelope
from uavland.sweep.options import SweepOptions
from uavland.sweep.store import ResultStore

SYNTH = "uavland.sweep.synthetic:intervals"
# Margins are differences of lattice speeds (rounded to 1e-10 m/s).
MARGIN_TOL = 1e-9


@pytest.fixture(scope="module")
def table():
    # stable from -2.0 - 0.1 * slope to 1.5 - 0.1 * slope (tilted with the slope)
    return stability_boundary(
        slopes_deg=[0.0, 5.0, 10.0],
        function=SYNTH,
        function_params={"stable": [[-2.0, 1.5]], "tilt": -0.1},
        options=SweepOptions(executor="inline", progress=False),
    )


def test_is_safe_and_margin_at_a_mapped_slope(table) -> None:
    env = LandingEnvelope.from_boundary(table)
    assert env.slopes_deg == (0.0, 5.0, 10.0)
    assert env.is_safe(0.0, 0.0) and env.is_safe(0.0, 1.5) and not env.is_safe(0.0, 1.501)
    assert env.margin(0.0, 0.0) == pytest.approx(1.5, abs=MARGIN_TOL)
    assert env.margin(0.0, 2.0) == pytest.approx(-0.5, abs=MARGIN_TOL)
    q = env.query(5.0, 0.9)
    assert q.safe and q.interval_mps == pytest.approx((-2.5, 1.0))
    assert "inside" in q.reason


def test_between_slopes_it_is_conservative(table) -> None:
    env = LandingEnvelope.from_boundary(table)
    # at 2.5 deg: stable up to 1.5 at 0 deg and 1.0 at 5 deg: safe only up to 1.0
    assert env.is_safe(2.5, 0.99) and not env.is_safe(2.5, 1.2)
    assert env.margin(2.5, 0.5) == pytest.approx(0.5, abs=MARGIN_TOL)


def test_outside_the_map_and_negative_slopes(table) -> None:
    env = LandingEnvelope.from_boundary(table)
    far = env.query(12.0, 0.0)
    assert not far.safe and far.margin_mps is None and "outside the mapped slopes" in far.reason
    assert env.margin(12.0, 0.0) == -math.inf
    # mirror: (-5 deg, vy) is (5 deg, -vy)
    assert env.is_safe(-5.0, -0.9) == env.is_safe(5.0, 0.9)
    assert env.is_safe(-5.0, 2.4) and not env.is_safe(-5.0, -1.2)
    nomirror = LandingEnvelope.from_dict({**env.to_dict(), "mirror": False})
    assert not nomirror.is_safe(-5.0, 0.0)
    with pytest.raises(ParameterError):
        env.query(float("nan"), 0.0)


def test_excluded_points_are_not_safe(table) -> None:
    env = LandingEnvelope.from_boundary(table)
    # at 10 deg the stable interval would reach -3.0 but the ground falls away below -8.5:
    # here nothing is excluded; at a steep slope with a wide interval it would be
    wide = stability_boundary(
        slopes_deg=[20.0],
        function=SYNTH,
        function_params={"stable": [[-14.0, 1.0]]},
        options=SweepOptions(executor="inline", progress=False),
    )
    e = LandingEnvelope.from_boundary(wide)
    q = e.query(20.0, -4.2)
    assert not q.safe and q.reason.startswith("excluded")
    assert e.is_safe(20.0, -4.1)
    assert env.is_safe(10.0, -2.9)


def test_save_and_load_one_file(tmp_path: Path, table) -> None:
    env = LandingEnvelope.from_boundary(table)
    path = env.save(tmp_path / "env.json")
    again = LandingEnvelope.load(path)
    assert again == LandingEnvelope.from_dict(json.loads(path.read_text()))
    assert again.slopes_deg == env.slopes_deg and again.intervals == env.intervals
    assert again.meta["family"] == table.family
    with pytest.raises(ParameterError, match="no such file"):
        LandingEnvelope.load(tmp_path / "missing.json")
    (tmp_path / "other.json").write_text('{"format": "something"}')
    with pytest.raises(ParameterError, match="not a"):
        LandingEnvelope.load(tmp_path / "other.json")


def test_from_store_matches_from_boundary(tmp_path: Path) -> None:
    db = tmp_path / "r.sqlite"
    kwargs = {
        "slopes_deg": [0.0, 5.0],
        "function": SYNTH,
        "function_params": {"stable": [[-2.0, 1.5], [3.0, 4.0]]},
    }
    inline = SweepOptions(executor="inline", progress=False, db=db)
    table = stability_boundary(options=inline, **kwargs)
    from_store = LandingEnvelope.from_store(db)
    assert from_store.intervals == LandingEnvelope.from_boundary(table).intervals
    assert from_store.is_safe(5.0, 3.5) and not from_store.is_safe(5.0, 2.5)
    # a second family in the same store: the family must be named
    stability_boundary(options=inline, **{**kwargs, "function_params": {"stable": [[-1.0, 1.0]]}})
    with pytest.raises(ParameterError, match="families"):
        LandingEnvelope.from_store(db)
    assert LandingEnvelope.from_store(db, table.family[:10]).intervals == from_store.intervals
    with ResultStore(tmp_path / "empty.sqlite") as empty, pytest.raises(ParameterError):
        LandingEnvelope.from_store(empty)
