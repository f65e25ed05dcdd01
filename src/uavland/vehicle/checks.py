"""Checks that a robot model is physically valid before uavland simulates it.

Pinocchio, like the URDF spec, takes a link without ``<inertial>`` as massless and a negative
mass or an impossible inertia tensor as given; the errors surface later as a centre of mass of
NaN, a ``LinAlgError`` or a vehicle that silently weighs half of what it should. uavland refuses
such models when it loads them, as MuJoCo's compiler and Drake's parser do, with a
:class:`~uavland.errors.ModelError` that names the file, the link and the value.

Two levels are checked:

* **Links** (the URDF's XML, parsed here): every number of every ``<inertial>`` is finite, the
  mass is >= 0 and the rotational inertia is positive semi-definite with principal moments that
  satisfy the triangle inequality ``I1 + I2 >= I3``. A *moving link*, the root link (moved by
  the free flyer) or the child of a non-fixed joint, must carry an ``<inertial>`` of mass > 0;
  links on fixed joints may have none (massless leaf frames such as a contact frame are
  common). One exception follows KDL's convention: a root link with no ``<inertial>`` and a
  single, fixed, child joint is a bare frame welded to the real base.
* **Bodies** (Pinocchio's ``model.inertias`` after the fixed-joint children are merged into
  their parents): each body has a finite mass > 0 and a positive-definite rotational inertia,
  and the total mass is finite and > 0. This catches a moving body with no ``<inertial>``
  anywhere in its merged subtree, and a hand-built ``pin.Model``
  (:class:`~uavland.vehicle.model.Vehicle` runs the body checks on every model it is given,
  without the triangle inequality, which the numerical algorithms do not need).

urdfdom, the C++ parser inside Pinocchio, reports why it refuses a file (``parent link [x] of
joint [y] not found``) on file descriptor 2, not in the exception; :func:`build_urdf_model`
captures that text and puts it into the :class:`~uavland.errors.ModelError`.
"""

from __future__ import annotations

import math
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from uavland.errors import ModelError

#: Tolerance of the tensor checks, relative to the largest principal moment of the body the
#: link belongs to [-]. A file written with 6 significant digits (C's ``%g``, C++'s default
#: stream precision) can miss a flat plate's ``I1 + I2 = I3`` by up to 1.5e-5 of the largest
#: moment through rounding alone; 1e-4 tolerates that, while a real fault (a typo, swapped
#: axes, a unit slip) is of order 1. Measuring against the body rather than the link accepts a
#: placeholder inertial that cannot change the dynamics, e.g. ANYmal's 1e-6 kg root link with
#: every entry 1e-6 kg m^2 (off by 5e-6 of its 17.9 kg body's moment).
INERTIA_REL_TOL = 1e-4

#: Smallest principal moment of a body, relative to its largest [-], below which its rotational
#: inertia counts as singular. The parallel-axis sums that merge links leave a true zero moment
#: at ~1e-16 of the scale; the thinnest real parts (a rod of radius/length 1e-3) sit at 6e-6.
SINGULAR_REL_TOL = 1e-12

#: How many problems a message lists before it says how many more there are.
_MAX_LISTED = 3

_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")

# urdfdom's source locations ("at line 262 in /project/urdfdom/.../model.cpp") are noise in a
# user-facing message.
_SOURCE_LINE = re.compile(r"^\s*at line \d+ in \S+$")


# ------------------------------------------------------------------------------------------
# Capturing what urdfdom prints on file descriptor 2
# ------------------------------------------------------------------------------------------


@dataclass(slots=True)
class _Captured:
    """Text written to file descriptor 2 inside :func:`_capture_fd2` (filled on exit)."""

    text: str = ""


@contextmanager
def _capture_fd2() -> Iterator[_Captured]:
    """Redirect file descriptor 2 to a temporary file; restore it on exit, even on error.

    Needed because urdfdom (C++) writes its diagnostics straight to fd 2, where neither
    ``sys.stderr`` nor the exception Pinocchio raises carries them. The caller decides what to
    do with the text: put it into an error message, or write it back to fd 2 so that nothing
    (urdfdom's warnings, another thread's output during the call) is lost. Without a usable
    fd 2 (a daemon with stderr closed) nothing is captured.
    """
    captured = _Captured()
    try:
        saved = os.dup(2)
    except OSError:
        saved = -1
    tmp = None
    if saved >= 0:
        try:
            tmp = tempfile.TemporaryFile()
        except OSError:
            os.close(saved)
            saved = -1
    if tmp is None:
        yield captured
        return
    try:
        # Python's own buffered stderr must reach the real fd 2 before the switch.
        try:
            sys.stderr.flush()
        except (AttributeError, OSError, ValueError):
            pass
        os.dup2(tmp.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved, 2)
            tmp.seek(0)
            captured.text = tmp.read().decode("utf-8", errors="replace")
    finally:
        os.close(saved)
        tmp.close()


def _replay(text: str) -> None:
    """Write captured text back to file descriptor 2, where it was meant to go."""
    if text:
        try:
            os.write(2, text.encode("utf-8", errors="replace"))
        except OSError:
            pass


def _one_line(text: str) -> str:
    """Put the diagnostics on one line, without source locations and ``Error:`` prefixes."""
    lines = []
    for line in text.splitlines():
        if not line.strip() or _SOURCE_LINE.match(line):
            continue
        line = re.sub(r"^\s*Error:\s*", "", line)
        lines.append(" ".join(line.split()))
    return "; ".join(lines)


# ------------------------------------------------------------------------------------------
# Loading
# ------------------------------------------------------------------------------------------


def build_urdf_model(
    source: str, *, path: Path | None = None, text: str | None = None
) -> pin.Model:
    """Build and check a free-floating Pinocchio model from a URDF file or text.

    Args:
        source: How messages name the model (the file's path, or a description of the text).
        path: URDF file to read; exactly one of ``path`` and ``text``.
        text: URDF text.

    Returns:
        The model with a free-flyer root joint, its links and bodies checked (see the module's
        description).

    Raises:
        ModelError: Pinocchio cannot read the URDF (with urdfdom's reason), the XML is not
            well formed, or a link or a body fails a check.
    """
    if (path is None) == (text is None):
        raise TypeError("build_urdf_model takes exactly one of path and text")

    def build() -> pin.Model:
        if path is not None:
            return pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        return pin.buildModelFromXML(text, pin.JointModelFreeFlyer())

    try:
        with _capture_fd2() as captured:
            model = build()
    except (RuntimeError, ValueError) as exc:
        reason = _one_line(captured.text)
        detail = f" urdfdom: {reason}" if reason else ""
        raise ModelError(f"Pinocchio cannot read {source}: {exc}{detail}") from exc
    try:
        xml_text = text if text is not None else Path(str(path)).read_bytes()
        check_urdf_links(xml_text, model, source)
        check_body_inertias(model, source)
    except ModelError as exc:
        # urdfdom's complaints (e.g. "mass [nan] is not a float", after which it drops the
        # inertial and carries on) explain the refusal: they belong in the message.
        reason = _one_line(captured.text)
        if reason:
            raise ModelError(f"{exc} (urdfdom: {reason})") from exc
        raise
    _replay(captured.text)
    return model


# ------------------------------------------------------------------------------------------
# Link checks (the XML)
# ------------------------------------------------------------------------------------------


def _number(value: str | None, what: str) -> float:
    """Parse one number of an ``<inertial>``; raise ModelError naming it if it is not one."""
    if value is None:
        raise ModelError(f"{what} is missing")
    try:
        number = float(value)
    except ValueError:
        raise ModelError(f"{what} {value!r} is not a number") from None
    if not math.isfinite(number):
        raise ModelError(f"{what} {value!r} is not finite")
    return number


def _triple(value: str | None, what: str) -> None:
    """Check that an ``xyz``/``rpy`` attribute holds three finite numbers (default zeros)."""
    if value is None:
        return
    parts = value.split()
    if len(parts) != 3:
        raise ModelError(f"{what} {value!r} needs 3 numbers")
    for part in parts:
        _number(part, what + " entry")


def _principal(tensor: NDArray[np.float64]) -> NDArray[np.float64]:
    """Principal moments, ascending [kg m^2]; NaN if the tensor is not finite."""
    if not np.all(np.isfinite(tensor)):
        return np.full(3, np.nan)
    return np.asarray(np.linalg.eigvalsh(0.5 * (tensor + tensor.T)), dtype=float)


def _fmt(values: NDArray[np.float64] | tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{float(v):.6g}" for v in values) + ")"


def _tensor_problem(moments: NDArray[np.float64], scale: float) -> str | None:
    """Why principal moments are not those of a rigid body, or None.

    Args:
        moments: Principal moments, ascending [kg m^2].
        scale: Largest principal moment of the body the tensor belongs to [kg m^2]: the
            violations are measured against ``INERTIA_REL_TOL * scale``.
    """
    tol = INERTIA_REL_TOL * scale
    i1, i2, i3 = (float(m) for m in moments)
    if i1 < -tol:
        return (
            f"rotational inertia is not positive semi-definite: principal moments "
            f"{_fmt(moments)} kg m^2 (smallest < 0)"
        )
    if i1 + i2 < i3 - tol:
        return (
            f"principal moments {_fmt(moments)} kg m^2 break the triangle inequality "
            f"I1 + I2 >= I3 (short by {i3 - i1 - i2:.3g} kg m^2; tolerance {tol:.3g} kg m^2, "
            f"{INERTIA_REL_TOL:g} of the body's largest moment)"
        )
    return None


def _body_scale(model: pin.Model, link: str) -> float:
    """Largest principal moment of the Pinocchio body that ``link`` is merged into [kg m^2]."""
    if not model.existFrame(link, pin.FrameType.BODY):
        return 0.0
    joint = model.frames[model.getFrameId(link, pin.FrameType.BODY)].parentJoint
    moments = _principal(np.asarray(model.inertias[joint].inertia, dtype=float))
    return float(np.max(np.abs(moments))) if np.all(np.isfinite(moments)) else 0.0


def check_urdf_links(text: str | bytes, model: pin.Model, source: str) -> None:
    """Check every link's ``<inertial>`` in a URDF (see the module's description).

    Args:
        text: The URDF text (bytes: decoded as the XML declaration says).
        model: The Pinocchio model built from it (for the bodies the links merge into).
        source: How messages name the model (e.g. the file's path).

    Raises:
        ModelError: The XML is not well formed, or links fail the checks; the message names
            the source, each offending link and its value (the first few of them).
    """
    try:
        robot = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelError(f"{source}: the URDF is not well-formed XML: {exc}") from exc
    links = {link.get("name", ""): link for link in robot.findall("link")}
    parent_joint: dict[str, tuple[str, str]] = {}
    child_joints: dict[str, list[str]] = {}
    for joint in robot.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            continue  # urdfdom refuses such a joint before this runs
        jtype = joint.get("type", "")
        parent_joint[child.get("link", "")] = (joint.get("name", ""), jtype)
        child_joints.setdefault(parent.get("link", ""), []).append(jtype)
    problems: list[str] = []
    for name, link in links.items():
        is_root = name not in parent_joint
        if is_root:
            moved_by: str | None = "the free flyer (it is the root link)"
        else:
            jname, jtype = parent_joint[name]
            moved_by = None if jtype == "fixed" else f"{jtype} joint {jname!r}"
        try:
            _check_link(name, link, moved_by, is_root, child_joints.get(name, []), model)
        except ModelError as exc:
            problems.append(f"link {name!r}: {exc}")
    if problems:
        more = len(problems) - _MAX_LISTED
        listed = "; ".join(problems[:_MAX_LISTED]) + (f"; and {more} more" if more > 0 else "")
        raise ModelError(f"{source}: {listed}")


def _check_link(
    name: str,
    link: ET.Element,
    moved_by: str | None,
    is_root: bool,
    child_types: list[str],
    model: pin.Model,
) -> None:
    """Check one link; raise ModelError (without the link's name) on the first problem.

    Args:
        name: The link's name.
        link: Its XML element.
        moved_by: What moves it ("revolute joint 'x'", the free flyer), None on a fixed joint.
        is_root: The link is the URDF's root (the free flyer's body).
        child_types: Types of the joints whose parent it is.
        model: The Pinocchio model (for the scale of the body the link merges into).
    """
    inertial = link.find("inertial")
    if inertial is None:
        if moved_by is None:
            return  # a massless frame on a fixed joint
        if is_root and child_types == ["fixed"]:
            return  # KDL's massless root welded to the real base; its body is checked later
        raise ModelError(
            f"has no <inertial> but is moved by {moved_by}: its mass would silently be 0 kg; "
            "give it an <inertial> with its mass [kg] and inertia [kg m^2]"
        )
    origin = inertial.find("origin")
    if origin is not None:
        _triple(origin.get("xyz"), "inertial origin xyz [m]")
        _triple(origin.get("rpy"), "inertial origin rpy [rad]")
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise ModelError("<inertial> has no <mass>")
    mass = _number(mass_el.get("value"), "mass [kg]")
    if moved_by is not None and not mass > 0.0:
        raise ModelError(
            f"mass {mass_el.get('value')} kg must be > 0: the link is moved by {moved_by}"
        )
    if mass < 0.0:
        raise ModelError(f"mass {mass_el.get('value')} kg must be >= 0")
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        raise ModelError("<inertial> has no <inertia>")
    ixx, ixy, ixz, iyy, iyz, izz = (
        _number(inertia_el.get(key), f"inertia {key} [kg m^2]") for key in _INERTIA_KEYS
    )
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    moments = _principal(tensor)
    scale = max(float(np.max(np.abs(moments))), _body_scale(model, name))
    problem = _tensor_problem(moments, scale)
    if problem is not None:
        written = " ".join(f"{key}={inertia_el.get(key)}" for key in _INERTIA_KEYS)
        raise ModelError(f"{problem}; written as {written}")


# ------------------------------------------------------------------------------------------
# Body checks (the Pinocchio model)
# ------------------------------------------------------------------------------------------


def body_name(model: pin.Model, joint: int) -> str:
    """The link whose body Pinocchio's joint ``joint`` moves, else the joint's name."""
    for frame in model.frames:
        if (
            frame.type == pin.FrameType.BODY
            and frame.parentJoint == joint
            and model.frames[frame.parentFrame].type != pin.FrameType.FIXED_JOINT
        ):
            return f"link {frame.name!r}"
    return f"the body of joint {model.names[joint]!r}"


def check_body_inertias(model: pin.Model, source: str, *, triangle: bool = True) -> None:
    """Check Pinocchio's bodies (links merged over fixed joints) and the total mass.

    Each body needs a finite mass > 0, a finite centre of mass and a positive-definite
    rotational inertia (its smallest principal moment above ``SINGULAR_REL_TOL`` of its
    largest); with ``triangle`` its principal moments also satisfy ``I1 + I2 >= I3`` within
    ``INERTIA_REL_TOL``.

    Args:
        model: The Pinocchio model.
        source: How messages name the model.
        triangle: Check the triangle inequality too (a physical requirement; the numerical
            algorithms only need the rest).

    Raises:
        ModelError: A body or the total mass fails; the message names the body's link.
    """
    for joint in range(1, model.njoints):
        inertia = model.inertias[joint]
        mass = float(inertia.mass)
        tensor = np.asarray(inertia.inertia, dtype=float)
        lever = np.asarray(inertia.lever, dtype=float)
        merged = "with what its fixed joints carry"
        if not (math.isfinite(mass) and mass > 0.0):
            why = " (no <inertial> in it or its fixed-joint subtree)" if mass == 0.0 else ""
            raise ModelError(
                f"{source}: {body_name(model, joint)} ({merged}) has mass {mass:.6g} kg{why}; "
                "a moving body needs a finite mass > 0"
            )
        if not (np.all(np.isfinite(lever)) and np.all(np.isfinite(tensor))):
            raise ModelError(
                f"{source}: {body_name(model, joint)} has a centre of mass {_fmt(lever)} m or "
                "a rotational inertia that is not finite"
            )
        moments = _principal(tensor)
        scale = float(np.max(np.abs(moments)))
        if not moments[0] > SINGULAR_REL_TOL * scale:
            raise ModelError(
                f"{source}: {body_name(model, joint)} ({merged}) has principal moments "
                f"{_fmt(moments)} kg m^2: a moving body needs a positive-definite inertia"
            )
        if triangle:
            problem = _tensor_problem(moments, scale)
            if problem is not None:
                raise ModelError(f"{source}: {body_name(model, joint)} ({merged}): {problem}")
    total = float(pin.computeTotalMass(model))
    if not (math.isfinite(total) and total > 0.0):
        raise ModelError(f"{source}: total mass {total:.6g} kg must be finite and > 0")


__all__ = [
    "INERTIA_REL_TOL",
    "SINGULAR_REL_TOL",
    "body_name",
    "build_urdf_model",
    "check_body_inertias",
    "check_urdf_links",
]
