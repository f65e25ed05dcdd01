"""The one settling rule (simulation.Settling), asked by Simulation.run and the classifier."""

from __future__ import annotations

import numpy as np

from uavland import landing
from uavland.simulation import Settling

CALM = np.array([1e-4, -2e-4])  # below 1e-3 [m/s, rad/s]
MOVING = np.array([1e-4, 5e-3])


def test_settled_after_a_calm_spell_of_the_duration() -> None:
    rule = Settling(1e-3, 0.1)
    dt = 1e-3
    # 0.1 s as a sum of 100 steps is 0.09999999999999999: the rule's round-off allows it
    times = np.cumsum(np.full(300, dt))
    answers = [rule.settled(float(t), CALM) for t in times]
    first = answers.index(True)
    assert abs((times[first] - times[0]) - 0.1) < 1e-9


def test_a_moving_sample_restarts_the_spell() -> None:
    rule = Settling(1e-3, 0.1)
    assert not rule.settled(0.0, CALM)
    assert not rule.settled(0.09, CALM)
    assert not rule.settled(0.095, MOVING)
    assert not rule.settled(0.15, CALM)
    assert not rule.settled(0.2, CALM)
    assert rule.settled(0.25, CALM)
    rule.reset()
    assert not rule.settled(0.3, CALM)


def test_speed_zero_never_settles() -> None:
    rule = Settling(0.0, 0.1)
    assert not any(rule.settled(0.01 * k, np.zeros(3)) for k in range(100))


def test_the_classifier_asks_the_same_rule() -> None:
    """One source: the landing watcher holds a Settling, not a copy of the rule."""
    assert landing.Settling is Settling
