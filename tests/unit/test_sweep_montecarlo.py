"""Unit tests of uavland.sweep.montecarlo: the Wilson interval of a cell's probability."""

from __future__ import annotations

import math

import pytest

from uavland.sweep.montecarlo import CONFIDENCE, wilson_interval

#: The z value of a two-sided 95 % interval, as the hand-written interval had it.
Z95 = 1.959963984540054
#: Round-off between SciPy's arithmetic and the closed form (they are the same formula; the
#: largest difference seen over these cases is 1.1e-16).
TOLERANCE = 1e-12


def _closed_form(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval as uavland computed it by hand before it took SciPy's."""
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


@pytest.mark.parametrize(
    ("k", "n"),
    [(0, 1), (1, 1), (0, 10), (1, 10), (3, 10), (5, 10), (9, 10), (10, 10), (0, 32), (16, 32)]
    + [(31, 32), (32, 32), (0, 1000), (1, 1000), (500, 1000), (1000, 1000)],
)
def test_scipys_wilson_interval_is_the_closed_form(k: int, n: int) -> None:
    assert CONFIDENCE == 0.95
    low, high = wilson_interval(k, n)
    expected = _closed_form(k, n)
    assert low == pytest.approx(expected[0], abs=TOLERANCE)
    assert high == pytest.approx(expected[1], abs=TOLERANCE)
    assert 0.0 <= low <= k / n <= high <= 1.0


def test_the_ends_are_exact_at_no_and_every_success() -> None:
    assert wilson_interval(0, 20)[0] == 0.0
    assert wilson_interval(20, 20)[1] == 1.0


def test_no_sample_is_no_interval() -> None:
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_a_higher_confidence_is_a_wider_interval() -> None:
    low95, high95 = wilson_interval(7, 20)
    low99, high99 = wilson_interval(7, 20, confidence=0.99)
    assert low99 < low95 and high99 > high95
