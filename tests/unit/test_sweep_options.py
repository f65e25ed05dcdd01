"""The sweep's entry points take a LandingSpec and SweepOptions; the old keywords still work."""

from __future__ import annotations

import warnings

import pytest

from uavland.errors import ParameterError
from uavland.landing import LandingSpec
from uavland.sweep.boundary import prototype_task, stability_boundary
from uavland.sweep.grid import stability_grid
from uavland.sweep.montecarlo import stability_probability
from uavland.sweep.options import OPTION_KEYWORDS, SPEC_KEYWORDS, SweepOptions, spec_of
from uavland.sweep.tasks import LandingTask
from uavland.vehicle.model import Vehicle
from uavland.vehicle.params import VehicleParams

SYNTH = "uavland.sweep.synthetic:paper_like"
INLINE = SweepOptions(executor="inline", progress=False)


def test_the_old_keywords_warn_and_give_the_same_boundary() -> None:
    new = stability_boundary(
        LandingSpec(vz=1.2), [0.0, 10.0], options=INLINE, function=SYNTH, resolution=0.01
    )
    with pytest.warns(DeprecationWarning, match=r"keywords executor, progress.*SweepOptions"):
        with pytest.warns(DeprecationWarning, match=r"keywords vz.*LandingSpec"):
            old = stability_boundary(
                None,
                [0.0, 10.0],
                vz=1.2,
                executor="inline",
                progress=False,
                function=SYNTH,
                resolution=0.01,
            )
    assert old.boundaries == new.boundaries and old.family == new.family
    assert old.settings == new.settings


def test_the_new_form_gives_no_warning() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        stability_grid(None, [0.0], [0.0, 1.0], options=INLINE, function=SYNTH)


def test_a_spec_gives_the_keys_of_the_old_keywords() -> None:
    """The store's content keys do not change: a spec's landing is the old keywords' one."""
    params = VehicleParams(fuselage_mass=30.0)
    physics = {"friction": {"mu_s": 1.1, "mu_m": 0.9}}
    spec = spec_of(params, physics, gear="conventional", vz=1.3, dt=2e-4, duration=1.5)
    old = LandingTask.create(
        0.0,
        0.0,
        vehicle=params,
        physics=spec.physics,
        gear="conventional",
        vz=1.3,
        dt=2e-4,
        duration=1.5,
    )
    assert prototype_task(spec).key == old.key
    assert prototype_task().key == LandingTask.create(0.0, 0.0).key


def test_a_vehicle_as_the_first_argument_is_the_old_form() -> None:
    vehicle = Vehicle.paper(params=VehicleParams(fuselage_mass=30.0))
    with pytest.warns(DeprecationWarning, match="keywords vehicle"):
        old = stability_boundary(vehicle, [0.0], options=INLINE, function=SYNTH)
    new = stability_boundary(LandingSpec.of(vehicle), [0.0], options=INLINE, function=SYNTH)
    assert old.family == new.family and old.boundaries == new.boundaries


def test_a_spec_and_its_old_keywords_together_are_refused() -> None:
    with pytest.raises(ParameterError, match="either spec= or"):
        stability_boundary(LandingSpec(), [0.0], vz=1.0, options=INLINE, function=SYNTH)
    with pytest.raises(ParameterError, match="either options= or"):
        stability_boundary(None, [0.0], options=INLINE, workers=2, function=SYNTH)


def test_an_unknown_keyword_is_a_type_error() -> None:
    with pytest.raises(TypeError, match="unexpected keyword argument 'wrokers'"):
        stability_boundary(None, [0.0], wrokers=2)
    with pytest.raises(TypeError, match="unexpected keyword argument 'seeds'"):
        stability_probability(None, [0.0], [0.0], uncertain={"mu_s": "uniform:0.7:0.9"}, seeds=1)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"executor": "threads"}, "executor"),
        ({"workers": 0}, "workers"),
        ({"workers": True}, "workers"),
        ({"timeout": 0.0}, "timeout"),
        ({"timeout": float("nan")}, "timeout"),
        ({"retry_failed": "yes"}, "retry_failed"),
    ],
)
def test_bad_options_are_refused(kwargs: dict, field: str) -> None:
    with pytest.raises(ParameterError) as info:
        SweepOptions(**kwargs)
    assert info.value.field == field


def test_the_keyword_lists_are_the_fields() -> None:
    assert set(OPTION_KEYWORDS) == {
        "executor",
        "workers",
        "scheduler",
        "db",
        "retry_failed",
        "timeout",
        "progress",
    }
    assert set(SPEC_KEYWORDS) - {"vehicle", "physics"} <= set(LandingSpec.__dataclass_fields__)
