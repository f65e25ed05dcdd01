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
#: Their SRDFs, which name poses (``group_state``: "standing", ...).
QUADRUPED_SRDFS: dict[str, str] = {
    "solo12": "solo_description/srdf/solo.srdf",
    "anymal": "anymal_b_simple_description/srdf/anymal.srdf",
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


def quadruped_pose(name: str, pose: str = "standing") -> dict[str, float]:
    """A named pose of a quadruped's SRDF, joint values by joint name [rad].

    For ``Vehicle.from_urdf(..., pose=quadruped_pose("anymal"))`` (the servos' targets).

    Args:
        name: One of :data:`QUADRUPEDS`.
        pose: The SRDF's ``group_state`` name (solo12: "standing", "straight_standing";
            anymal: "standing").

    Raises:
        ParameterError: An unknown robot or pose (the message lists the poses).
        ModelError: example-robot-data is not installed.
    """
    import numpy as np
    import pinocchio as pin

    from uavland.errors import ParameterError

    path, _ = quadruped_urdf(name)
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    pin.loadReferenceConfigurations(model, str(example_robot_data_dir() / QUADRUPED_SRDFS[name]))
    poses = {str(entry.key()): np.array(entry.data()) for entry in model.referenceConfigurations}
    if pose not in poses:
        raise ParameterError("pose", f"{name} has poses {sorted(poses)}, got {pose!r}")
    q = poses[pose]
    return {str(model.names[j]): float(q[model.joints[j].idx_q]) for j in range(2, model.njoints)}
