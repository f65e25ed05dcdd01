"""Unit tests of sweep tasks: content keys, parameter round trips, outcome classification."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from uavland.errors import ParameterError
from uavland.physics import Physics
from uavland.stability import stability_distance
from uavland.sweep.landing import (
    BEYOND_LIMIT,
    DIVERGED,
    ERROR,
    OVERTURNED,
    STABLE,
    TIMEOUT,
    simulate_landing,
    stability_distance_fast,
)
from uavland.sweep.tasks import (
    FunctionTask,
    LandingTask,
    canonical_json,
    content_key,
    execute,
    physics_from_dict,
    vehicle_params_dict,
)
from uavland.vehicle.params import VehicleParams

SYNTH = "uavland.sweep.synthetic:intervals"
# The compiled stability distance runs the same float operations as uavland.stability's, in
# the same order: equal to the last bit except for the final division (one rounding).
DISTANCE_TOL = 1e-15


def test_content_key_is_canonical_and_covers_every_input() -> None:
    a = LandingTask.create(10.0, -0.2)
    assert a.key == LandingTask.create(10, -0.2).key == content_key(a.inputs())
    assert len(a.key) == 64
    assert LandingTask.create(0.0, -0.0).key == LandingTask.create(0.0, 0.0).key
    others = [
        LandingTask.create(10.5, -0.2),
        LandingTask.create(10.0, -0.201),
        LandingTask.create(10.0, -0.2, vz=1.4),
        LandingTask.create(10.0, -0.2, gear="conventional"),
        LandingTask.create(10.0, -0.2, dt=5e-5),
        LandingTask.create(10.0, -0.2, physics=Physics()),
        LandingTask.create(10.0, -0.2, vehicle=VehicleParams(fuselage_mass=17.0)),
        LandingTask.create(10.0, -0.2, settle_speed=0.01),
    ]
    assert len({t.key for t in others} | {a.key}) == len(others) + 1
    # the family is the key without the point
    assert a.family == LandingTask.create(3.0, 7.0).family != others[2].family
    # provenance text is not physics
    assert a.key == LandingTask.create(10.0, -0.2, vehicle=VehicleParams(provenance="x")).key
    # the version is part of the key
    v2 = LandingTask(slope_deg=10.0, vy=-0.2, version="999")
    assert v2.key != a.key


def test_the_engine_revision_is_part_of_the_key(monkeypatch: pytest.MonkeyPatch) -> None:
    # results of an earlier engine's numerics are never handed back by a store
    import uavland.sweep.tasks as tasks

    a = LandingTask.create(10.0, -0.2)
    assert a.inputs()["engine_revision"] == tasks.ENGINE_REVISION
    monkeypatch.setattr(tasks, "ENGINE_REVISION", tasks.ENGINE_REVISION + 1)
    assert LandingTask.create(10.0, -0.2).key != a.key


def test_canonical_json_rejects_non_finite_and_objects() -> None:
    assert canonical_json({"b": (1, 2.0), "a": -0.0}) == '{"a":0.0,"b":[1,2.0]}'
    with pytest.raises(ParameterError):
        canonical_json({"x": float("nan")})
    with pytest.raises(ParameterError):
        canonical_json({"x": object()})


def test_physics_and_vehicle_round_trip() -> None:
    ph = Physics.paper()
    assert physics_from_dict(ph.to_dict()) == ph
    assert physics_from_dict(json.loads(canonical_json(ph.to_dict()))) == ph
    with pytest.raises(ParameterError, match="bogus"):
        physics_from_dict({"bogus": 1})
    with pytest.raises(ParameterError):
        physics_from_dict({"contact": {"stiffnes": 1.0}})
    d = vehicle_params_dict(VehicleParams(fuselage_mass=18.0))
    assert VehicleParams.from_dict(d).fuselage_mass == 18.0
    task = LandingTask.create(0.0, 0.0, vehicle=VehicleParams(fuselage_mass=18.0))
    assert task.vehicle().params.fuselage_mass == 18.0
    assert task.vehicle() is task.vehicle()  # built once per process


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"gear": "wheels"}, "gear"),
        ({"vz": -1.0}, "vz"),
        ({"dt": 0.0}, "dt"),
        ({"vy": np.nan}, "vy"),
    ],
)
def test_bad_task_inputs(kwargs: dict, field: str) -> None:
    base = {"slope_deg": 0.0, "vy": 0.0}
    with pytest.raises(ParameterError) as err:
        LandingTask(**{**base, **kwargs})
    assert err.value.field == field


def test_a_urdf_vehicle_cannot_be_swept(ball) -> None:
    with pytest.raises(ParameterError, match="VehicleParams"):
        LandingTask.create(0.0, 0.0, vehicle=ball)


@pytest.mark.parametrize(
    ("params", "outcome"),
    [
        ({}, STABLE),
        ({"stable": [[5.0, 6.0]]}, OVERTURNED),
        ({"raise_at": [0.0]}, ERROR),
        ({"diverge_at": [0.0]}, DIVERGED),
    ],
)
def test_execute_records_every_outcome(params: dict, outcome: str) -> None:
    result = execute(FunctionTask.create(SYNTH, 0.0, 0.0, **params))
    assert result.outcome == outcome
    if outcome == ERROR:
        assert result.message.startswith("RuntimeError: synthetic failure")
    if outcome == DIVERGED:
        assert "divergence" in result.message


def test_execute_cuts_a_hang_at_the_timeout() -> None:
    start = time.perf_counter()
    result = execute(FunctionTask.create(SYNTH, 0.0, 0.0, hang_at=[0.0]), timeout=0.2)
    assert result.outcome == TIMEOUT
    assert time.perf_counter() - start < 5.0
    assert "wall-clock budget" in result.message


def test_function_task_rejects_bad_paths_and_outcomes() -> None:
    with pytest.raises(ParameterError):
        FunctionTask(function="no_colon", slope_deg=0.0, vy=0.0)
    bad = execute(FunctionTask.create("builtins:max", 0.0, 0.0))
    assert bad.outcome == ERROR and "outcome" in bad.message


def test_compiled_stability_distance_matches_the_criterion() -> None:
    rng = np.random.default_rng(7)
    for i in range(2000):
        n = int(rng.integers(3, 7))
        pts = rng.normal(size=(n, 2))
        if i % 4 == 0:
            pts = np.round(pts, 1)  # ties and collinear points
        com = rng.normal(size=2) * 0.5
        try:
            ref = stability_distance(pts, com)
        except ParameterError:
            ref = -np.inf
        got = stability_distance_fast(pts, float(com[0]), float(com[1]))
        assert got == pytest.approx(ref, abs=DISTANCE_TOL) or got == ref


def test_simulate_landing_classifies_the_adaptation_limit() -> None:
    outcome, metrics = simulate_landing(25.0, 0.0)
    assert outcome == BEYOND_LIMIT
    assert "20" in metrics["message"]


def test_simulate_landing_timeout() -> None:
    outcome, metrics = simulate_landing(0.0, 0.0, timeout=1e-6)
    assert outcome == TIMEOUT


def test_physics_from_dict_refuses_unknown_fields() -> None:
    with pytest.raises(ParameterError, match="not a Physics field"):
        Physics.from_dict({"wind": {}})
    with pytest.raises(ParameterError, match="unknown field"):
        Physics.from_dict({"friction": {"mu_q": 1.0}})
    assert Physics.from_dict({"gravity": 3.7}) == Physics(gravity=3.7)


# Content keys of three landings for uavland 0.1.0 and engine revision 3 (computed at the
# revision's bump; revision 2's were pinned on commit 423b5eb, before the landing classifier
# moved to uavland.landing and LandingTask could be built from a LandingSpec, and held to the
# bump): a results store written with them must be reused as it is, so they must never change
# for the same uavland version and engine revision (bump them only with ENGINE_REVISION or
# the version).
PINNED_KEYS = {
    "paper_flat_0": "737d5dffa9b07537d1d76695245de23b2fd1c7df2dc5eea553c98f318f5eed75",
    "conventional_10deg": "bc910d4cc8e9881611e289b68fb09fa83515e9423a654ff8f00e5b68e9882752",
    "mu2_14deg_uncertified": "d31430137399f1e6c4af2bd4496de145a78f15190b7a07be0b7364272ee05c43",
}
PINNED_FAMILY = "4450470eaddbfad49f7c9ed05dfe0fb72789ce1612b06ff95c5a10bfaaefe065"
PINNED_REVISION = 3


def _pinned_specs() -> dict[str, tuple[object, float, float]]:
    from uavland.calibration import with_friction
    from uavland.landing import LandingSpec

    return {
        "paper_flat_0": (LandingSpec(), 0.0, 0.0),
        "conventional_10deg": (LandingSpec(vz=1.2, gear="conventional"), 10.0, -1.25),
        "mu2_14deg_uncertified": (
            LandingSpec(
                physics=with_friction(Physics.paper(), 2.0),
                duration=1.5,
                dt=5e-4,
                certify=False,
            ),
            14.0,
            3.056,
        ),
    }


def test_content_keys_are_pinned_for_this_engine_revision() -> None:
    from uavland import __version__
    from uavland.calibration import with_friction
    from uavland.constants import ENGINE_REVISION

    created = {
        "paper_flat_0": LandingTask.create(0.0, 0.0),
        "conventional_10deg": LandingTask.create(10.0, -1.25, vz=1.2, gear="conventional"),
        "mu2_14deg_uncertified": LandingTask.create(
            14.0,
            3.056,
            physics=with_friction(Physics.paper(), 2.0),
            duration=1.5,
            dt=5e-4,
            certify=False,
        ),
    }
    if __version__ != "0.1.0" or ENGINE_REVISION != PINNED_REVISION:  # pragma: no cover
        pytest.skip("the pinned keys belong to another uavland version or engine revision")
    for name, (spec, slope, vy) in _pinned_specs().items():
        from_spec = LandingTask.from_spec(spec, slope, vy)  # type: ignore[arg-type]
        assert created[name].key == PINNED_KEYS[name], name
        assert from_spec.key == PINNED_KEYS[name], name
        assert from_spec == created[name]
        # and back: the task's spec is the spec it was built from
        assert from_spec.spec.gear == spec.gear and from_spec.spec.vz == spec.vz  # type: ignore[attr-defined]
    assert LandingTask.create(0.0, 0.0).family == PINNED_FAMILY


def test_a_landing_spec_validates_like_a_task() -> None:
    from uavland.landing import LandingSpec

    for kwargs, name in (
        ({"gear": "tripod"}, "gear"),
        ({"vz": -1.0}, "vz"),
        ({"dt": 0.0}, "dt"),
        ({"duration": float("nan")}, "duration"),
        ({"certify": 1}, "certify"),
        ({"vehicle": {"fuselage_mass": 1.0}}, "vehicle"),
    ):
        with pytest.raises(ParameterError) as info:
            LandingSpec(**kwargs)  # type: ignore[arg-type]
        assert info.value.field == name
        if name != "vehicle":
            with pytest.raises(ParameterError) as again:
                LandingTask.create(0.0, 0.0, **kwargs)
            assert again.value.field == name
