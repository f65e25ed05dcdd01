"""Unit tests of the Figure 10 plots (they render, in every mode)."""

from __future__ import annotations

from pathlib import Path

import pytest

from uavland.landing import LandingSpec
from uavland.sweep.boundary import stability_boundary
from uavland.sweep.grid import stability_grid
from uavland.sweep.montecarlo import stability_probability
from uavland.sweep.options import SweepOptions

pytest.importorskip("matplotlib")

PNG = b"\x89PNG"


def test_boundary_and_grid_plots(tmp_path: Path) -> None:
    kwargs = {
        "function": "uavland.sweep.synthetic:paper_like",
        "options": SweepOptions(executor="inline", progress=False),
    }
    table = stability_boundary(slopes_deg=[0.0, 5.0, 12.0, 20.0], **kwargs)
    for split in (True, False):
        path = tmp_path / f"fig10_{split}.png"
        table.plot(path, split=split)
        assert path.read_bytes()[:4] == PNG
    grid = stability_grid(slopes_deg=[0.0, 10.0], vys_mps=[-12.0, -1.0, 1.0, 2.0], **kwargs)
    assert grid.outcomes[1][0] == "excluded"
    grid.plot(tmp_path / "grid.png")
    assert (tmp_path / "grid.png").read_bytes()[:4] == PNG


def test_probability_plot(tmp_path: Path) -> None:
    pmap = stability_probability(
        LandingSpec(duration=0.6),
        slopes_deg=[10.0],
        vys_mps=[3.0, 3.5],
        uncertain={"mu_s": "uniform:0.7:0.9"},
        samples=2,
        options=SweepOptions(executor="inline", progress=False),
    )
    assert pmap.n_valid.tolist() == [[2, 2]]
    pmap.plot(tmp_path / "p.png")
    assert (tmp_path / "p.png").read_bytes()[:4] == PNG
