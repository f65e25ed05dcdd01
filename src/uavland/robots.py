"""Locating robot descriptions shipped by other packages (``example-robot-data``).

``pip install example-robot-data`` (the ``robots`` extra) installs its URDFs under
``site-packages/cmeel.prefix/share/example-robot-data/robots`` without a Python module to ask,
so uavland looks there.
"""

from __future__ import annotations

import site
import sys
import sysconfig
from pathlib import Path

from uavland.errors import ModelError

#: URDFs of a few quadrupeds of example-robot-data, with their foot frames.
QUADRUPEDS: dict[str, tuple[str, tuple[str, ...]]] = {
    "solo12": ("solo_description/robots/solo12.urdf", ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")),
    "anymal": (
        "anymal_b_simple_description/robots/anymal.urdf",
        ("LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"),
    ),
}


def example_robot_data_dir() -> Path:
    """The ``robots`` folder of example-robot-data.

    Raises:
        ModelError: The package is not installed (``pip install uavland[robots]``).
    """
    roots = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"], *sys.path}
    try:
        roots.update(site.getsitepackages())
    except AttributeError:  # pragma: no cover - virtualenvs without site.getsitepackages
        pass
    for root in sorted(roots):
        candidate = Path(root) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if candidate.is_dir():
            return candidate
    raise ModelError(
        "example-robot-data is not installed: pip install 'uavland[robots]' (or example-robot-data)"
    )


def quadruped_urdf(name: str) -> tuple[Path, tuple[str, ...]]:
    """Path of a quadruped's URDF in example-robot-data and its foot frames.

    Args:
        name: One of :data:`QUADRUPEDS` (``"solo12"``, ``"anymal"``).
    """
    if name not in QUADRUPEDS:
        from uavland.errors import ParameterError

        raise ParameterError("name", f"must be one of {sorted(QUADRUPEDS)}, got {name!r}")
    relative, feet = QUADRUPEDS[name]
    path = example_robot_data_dir() / relative
    if not path.is_file():
        raise ModelError(f"{path} is missing from example-robot-data")
    return path, feet
