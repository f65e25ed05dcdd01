"""The engine's layout: the named slots of the step kernel's arrays, owned by this module alone.

The compiled step (:mod:`uavland.kernel`, :mod:`uavland.aba`, :mod:`uavland.contact_step`)
works on three flat arrays that :class:`~uavland.simulation.Simulation` packs: ``ints``
(integers), ``reals`` (the model's constants) and ``work`` (state, scratch and outputs). Their
layout is named here, one :class:`~enum.IntEnum` per table:

* :class:`Header`: the header of ``ints``: sizes (``N_*``, ``NQ``, ``NV``) and the offsets of
  the blocks of ``ints`` (``I_*``), ``reals`` (``R_*``) and ``work`` (``W_*``): the block of
  slot ``s`` in array ``x`` starts at ``ints[s]``;
* :class:`Param` and :class:`ContactParam`: the step's and the contacts' parameters (offsets
  from ``ints[Header.R_PARAMS]`` and ``ints[Header.R_CONTACT_PARAMS]`` in ``reals``);
* :class:`ContactOut`, :class:`AbsorberOut`, :class:`Energy`, :class:`Clock` and
  :class:`FrictionState`: the columns of the per-footpad, per-absorber, energy, clock and
  friction-state rows in ``work``. The first four are also the columns of a
  :class:`~uavland.trajectory.Trajectory`'s ``contact``, ``absorber``, ``energy`` and
  ``contact_state`` arrays, hence of its saved ``.npz``: :data:`LAYOUT_VERSION` is written in
  every saved trajectory and must change whenever one of those tables does.

numba compiles the members of an :class:`~enum.IntEnum` read in numba-compiled code as
compile-time integer constants (the machine code is the same as with a literal: checked for
this module's use, indexing, offset arithmetic and loop bounds; a member cannot be cast to a
float in compiled code, though). The widths are plain integers. Changing a value here changes
the compiled code: this module is part of the digest of ``uavland._jitcache``.

:class:`EngineArrays` is a copy of a simulation's three arrays with named views, for tests,
the reference integrator and the benchmarks (:meth:`Simulation.engine_arrays
<uavland.simulation.Simulation.engine_arrays>`).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: Version of the layout of the saved trajectory's per-sample tables (:class:`ContactOut`,
#: :class:`AbsorberOut`, :class:`Energy`, :class:`FrictionState`). A file without one was
#: written before it existed, with version 1's layout.
LAYOUT_VERSION = 1


class Header(IntEnum):
    """The header of ``ints``: sizes, then the offsets of the blocks of ints, reals and work."""

    #: Number of joints (with the universe).
    N_JOINTS = 0
    #: Number of points of interest (footpads' centres, absorbers' ends).
    N_POINTS = 1
    #: Number of footpads.
    N_CONTACTS = 2
    #: Number of absorbers.
    N_ABSORBERS = 3
    #: Number of servos.
    N_SERVOS = 4
    #: Number of terrain primitives.
    N_TERRAIN_PRIMITIVES = 5
    #: Heightfield grid size along x (0: none).
    N_HEIGHTFIELD_X = 6
    #: Heightfield grid size along y (0: none).
    N_HEIGHTFIELD_Y = 7
    #: Size of the configuration.
    NQ = 8
    #: Size of the velocity.
    NV = 9
    #: In ints: parent joint of each joint.
    I_PARENT = 10
    #: In ints: joint type code of each joint (kernel.J_*).
    I_JOINT_TYPE = 11
    #: In ints: first index in q of each joint.
    I_IDX_Q = 12
    #: In ints: first index in v of each joint.
    I_IDX_V = 13
    #: In ints: joint carrying each point of interest.
    I_POINT_JOINT = 14
    #: In ints: point of each footpad's centre.
    I_CONTACT_POINT = 15
    #: In ints: point of each absorber's upper end.
    I_ABSORBER_UPPER_POINT = 16
    #: In ints: point of each absorber's lower end.
    I_ABSORBER_LOWER_POINT = 17
    #: In ints: index in q of each servo's joint.
    I_SERVO_IDX_Q = 18
    #: In ints: index in v of each servo's joint.
    I_SERVO_IDX_V = 19
    #: In ints: flags of each joint.
    I_JOINT_FLAGS = 20
    #: In reals: axis of each joint (3 each).
    R_JOINT_AXIS = 21
    #: In reals: rotation of each joint in its parent (9 each).
    R_JOINT_PLACEMENT_ROT = 22
    #: In reals: translation of each joint in its parent [m] (3 each).
    R_JOINT_PLACEMENT_TRANS = 23
    #: In reals: each point of interest in its joint's frame [m] (3 each).
    R_POINT_LOCAL = 24
    #: In reals: each footpad's radius [m].
    R_FOOTPAD_RADIUS = 25
    #: In reals: each absorber's rest length [m].
    R_ABSORBER_REST_LENGTH = 26
    #: In reals: each absorber's stroke at its stops [m].
    R_ABSORBER_MAX_STROKE = 27
    #: In reals: each servo's target [rad or m].
    R_SERVO_TARGET = 28
    #: In reals: each servo's proportional gain.
    R_SERVO_KP = 29
    #: In reals: each servo's derivative gain.
    R_SERVO_KD = 30
    #: In reals: each servo's torque limit [N m or N].
    R_SERVO_TORQUE_LIMIT = 31
    #: In reals: each servo's feed-forward torque [N m or N].
    R_SERVO_FEEDFORWARD = 32
    #: In reals: the terrain's primitive rows (kernel.PRIM_WIDTH each).
    R_TERRAIN_PRIMITIVES = 33
    #: In reals: the heightfield's x grid [m].
    R_HEIGHTFIELD_X = 34
    #: In reals: the heightfield's y grid [m].
    R_HEIGHTFIELD_Y = 35
    #: In reals: the heightfield's heights, row-major (x, y) [m].
    R_HEIGHTFIELD_Z = 36
    #: In reals: the step's parameters (:class:`Param`).
    R_PARAMS = 37
    #: In reals: the contacts' parameters (:class:`ContactParam`).
    R_CONTACT_PARAMS = 38
    #: In reals: the footpads' inverse effective mass, (3 nc, 3 nc) [1/kg].
    R_CONTACT_INVERSE_MASS = 39
    #: In reals: each body's inertia (mass, centre of mass, rotational inertia).
    R_INERTIA = 40
    #: In reals: the armature of each velocity coordinate.
    R_ARMATURE = 41
    #: In reals: the gravity vector [m/s^2].
    R_GRAVITY = 42
    #: In work: each joint's world rotation (9 each).
    W_JOINT_ROT = 43
    #: In work: each joint's world position [m] (3 each).
    W_JOINT_POS = 44
    #: In work: each joint's world angular velocity [rad/s] (3 each).
    W_JOINT_OMEGA = 45
    #: In work: each joint's world origin velocity [m/s] (3 each).
    W_JOINT_VEL = 46
    #: In work: the force accumulated on each joint [N] (3 each).
    W_JOINT_FORCE = 47
    #: In work: the moment accumulated on each joint [N m] (3 each).
    W_JOINT_MOMENT = 48
    #: In work: each point of interest's world position [m] (3 each).
    W_POINT_POS = 49
    #: In work: each point of interest's world velocity [m/s] (3 each).
    W_POINT_VEL = 50
    #: In work: the force on each point of interest [N] (3 each).
    W_POINT_FORCE = 51
    #: In work: the dissipative part of each point's force [N] (3 each).
    W_POINT_DISSIPATIVE_FORCE = 52
    #: In work: per-footpad outputs (:class:`ContactOut` rows).
    W_CONTACT_OUT = 53
    #: In work: per-absorber outputs (:class:`AbsorberOut` rows).
    W_ABSORBER_OUT = 54
    #: In work: energies and status (:class:`Energy`).
    W_ENERGY = 55
    #: In work: each servo's torque [N m or N].
    W_SERVO_TORQUE = 56
    #: In work: ABA's articulated inertias (36 each).
    W_ABA_IA = 57
    #: In work: ABA's bias forces (6 each).
    W_ABA_PA = 58
    #: In work: each body's spatial velocity (6 each).
    W_SPATIAL_VEL = 59
    #: In work: each body's velocity-product acceleration (6 each).
    W_SPATIAL_BIAS_ACC = 60
    #: In work: each body's spatial acceleration (6 each).
    W_SPATIAL_ACC = 61
    #: In work: ABA's motion subspaces (6 per velocity coordinate).
    W_ABA_S = 62
    #: In work: ABA's U = IA S (6 per velocity coordinate).
    W_ABA_U = 63
    #: In work: ABA's 1 / D (one per velocity coordinate).
    W_ABA_DINV = 64
    #: In work: ABA's u (one per velocity coordinate).
    W_ABA_UU = 65
    #: In work: the free flyer's 6 x 6 D inverse.
    W_ABA_DROOT = 66
    #: In work: the second solve's bias forces (6 each).
    W_SOLVE_PA = 67
    #: In work: the second solve's spatial accelerations (6 each).
    W_SOLVE_SPATIAL_ACC = 68
    #: In work: the second solve's u (one per velocity coordinate).
    W_SOLVE_UU = 69
    #: In work: the second solve's acceleration (nv).
    W_SOLVE_ACC = 70
    #: In work: each footpad's contact-free acceleration [m/s^2] (3 each).
    W_FOOT_ACC = 71
    #: In work: the footpads' friction state (:class:`FrictionState` rows).
    W_FRICTION_STATE = 72
    #: In work: the footpads' friction state at the step's end.
    W_FRICTION_NEXT = 73
    #: In work: the footpads' peaks (PEAK_WIDTH each).
    W_CONTACT_PEAKS = 74
    #: In work: the footpads' touchdown and lift-off times (TOUCH_WIDTH each).
    W_CONTACT_TOUCH = 75
    #: In work: each footpad's impulse over the step [N s] (3 each).
    W_CONTACT_IMPULSE = 76
    #: In work: each footpad's normal law at the step's start [N].
    W_NORMAL_LAW_START = 77
    #: In work: the contact integration's scratch.
    W_CONTACT_SCRATCH = 78
    #: In work: the clock (:class:`Clock`).
    W_CLOCK = 79
    #: In work: the step's position correction dq (nv).
    W_POSITION_CORRECTION = 80
    #: In work: the footpads' mean contact forces [N] (3 each).
    W_CONTACT_FORCE = 81
    #: In work: the position correction's footpad forces (3 each).
    W_CORRECTION_FORCE = 82
    #: In work: small scratch (kernel.tmp_size).
    W_SCRATCH = 83
    #: In work: the compiled Delassus matrix's scratch (:func:`uavland.aba.delassus_size`).
    W_DELASSUS_SCRATCH = 84


class Param(IntEnum):
    """The step's parameters, offsets from ``ints[Header.R_PARAMS]`` in ``reals``."""

    #: Absorber stiffness [N/m].
    ABSORBER_STIFFNESS = 0
    #: Absorber damping [N s/m].
    ABSORBER_DAMPING = 1
    #: Absorber preload [N].
    ABSORBER_PRELOAD = 2
    #: Absorber stops' stiffness [N/m].
    STOP_STIFFNESS = 3
    #: Absorber stops' damping [N s/m].
    STOP_DAMPING = 4
    #: Runaway speed [m/s or rad/s].
    MAX_SPEED = 5
    #: Time step [s].
    DT = 6
    #: Servo law's implicitness [-].
    SERVO_THETA = 7
    #: The Delassus matrix is recomputed once a joint or the base turned by more than this since
    #: its last computation [rad] (``uavland.simulation.DELASSUS_ANGLE_TOLERANCE_RAD``).
    DELASSUS_TOLERANCE = 8
    #: ... and only while a footpad is within this of the terrain [m]
    #: (``uavland.simulation.CONTACT_PROXIMITY_M``).
    CONTACT_PROXIMITY = 9


class ContactParam(IntEnum):
    """The contacts' parameters (laws, sub-step control), from ``ints[Header.R_CONTACT_PARAMS]``."""

    #: Normal stiffness [N/m^1.5].
    STIFFNESS = 0
    #: Normal damping.
    DAMPING = 1
    #: Hunt-Crossley coefficient [s/m].
    HUNT_CROSSLEY = 2
    #: Normal law code (uavland.contact).
    LAW = 3
    #: Static friction coefficient [-].
    MU_STATIC = 4
    #: Sliding friction coefficient [-].
    MU_SLIDING = 5
    #: Stribeck speed [m/s].
    STRIBECK_SPEED = 6
    #: Tangential stiffness [N/m].
    TANGENTIAL_STIFFNESS = 7
    #: Tangential damping [N s/m].
    TANGENTIAL_DAMPING = 8
    #: Sub-step x fastest rate in a transient [-].
    SUBSTEP_RATE = 9
    #: Sub-step x fastest rate once settled [-].
    SETTLED_SUBSTEP_RATE = 10
    #: Length of the touchdown transient [time constants].
    TRANSIENT_TIME_CONSTANTS = 11
    #: A footpad's light load [N].
    LIGHT_LOAD = 12


class ContactOut(IntEnum):
    """Columns of a footpad's outputs (a row of ``Header.W_CONTACT_OUT``), at the last state.

    ``NORMAL_FORCE`` is the normal law K delta^1.5 + D delta_dot at the state, clamped (the
    observable the paper plots); ``APPLIED_NORMAL_FORCE`` and ``FRICTION_*`` the mean force the
    step from this state applies (its impulse over dt).
    """

    #: Depth [m] (negative: clearance).
    DEPTH = 0
    #: Depth rate [m/s].
    DEPTH_RATE = 1
    #: The normal law at the state, clamped [N].
    NORMAL_FORCE = 2
    #: Mean friction force of the step, world x [N].
    FRICTION_X = 3
    #: Mean friction force of the step, world y [N].
    FRICTION_Y = 4
    #: Mean friction force of the step, world z [N].
    FRICTION_Z = 5
    #: Tangential speed [m/s].
    SLIP_SPEED = 6
    #: 1 in contact at the state, else 0.
    ACTIVE = 7
    #: Terrain normal, world x.
    NORMAL_X = 8
    #: Terrain normal, world y.
    NORMAL_Y = 9
    #: Terrain normal, world z.
    NORMAL_Z = 10
    #: Mean tangential inverse effective mass [1/kg].
    TANGENTIAL_INVERSE_MASS = 11
    #: Mean normal force of the step [N].
    APPLIED_NORMAL_FORCE = 12
    #: Friction mode at the step's end (-1 none, 0 stick, 1 slide).
    FRICTION_MODE = 13


class AbsorberOut(IntEnum):
    """Columns of an absorber's outputs (a row of ``Header.W_ABSORBER_OUT``)."""

    #: Stroke [m].
    STROKE = 0
    #: Stroke rate [m/s].
    STROKE_RATE = 1
    #: Force [N] (positive pushing the attachments apart).
    FORCE = 2


class Energy(IntEnum):
    """Slots of the energy block (``Header.W_ENERGY``)."""

    #: Cumulative dissipated energy [J].
    DISSIPATED = 0
    #: Contacts' elastic energy, normal and tangential [J].
    CONTACT_ELASTIC = 1
    #: Absorbers' elastic energy [J].
    ABSORBER_ELASTIC = 2
    #: Cumulative servo work [J].
    SERVO_WORK = 3
    #: Status code (kernel.STATUS_*).
    STATUS = 4
    #: The offending coordinate of a failure.
    BAD_INDEX = 5
    #: The largest footpad depth [m] (negative: clearance).
    MAX_DEPTH = 6
    #: The contact sub-steps of the last step.
    SUBSTEPS = 7
    #: Energy the contacts dissipate over the step from the state [J].
    STEP_CONTACT_DISSIPATION = 8


class Clock(IntEnum):
    """Slots of the clock (``Header.W_CLOCK``); the run's time offset is not stored."""

    #: Steps since the run began.
    STEPS = 0


class FrictionState(IntEnum):
    """Columns of a footpad's friction state (a row of ``Header.W_FRICTION_STATE``)."""

    #: Friction mode (-1 none, 0 stick, 1 slide).
    MODE = 0
    #: Anchor of the tangential spring, world x [m].
    ANCHOR_X = 1
    #: Anchor of the tangential spring, world y [m].
    ANCHOR_Y = 2
    #: Anchor of the tangential spring, world z [m].
    ANCHOR_Z = 3
    #: The slider's velocity (the slip), world x [m/s].
    SLIP_X = 4
    #: The slider's velocity (the slip), world y [m/s].
    SLIP_Y = 5
    #: The slider's velocity (the slip), world z [m/s].
    SLIP_Z = 6
    #: The contact's age [s].
    AGE = 7


HEADER_SIZE = len(Header)
N_PARAMS = len(Param)
N_CONTACT_PARAMS = len(ContactParam)
CONTACT_OUT_WIDTH = len(ContactOut)
ABSORBER_OUT_WIDTH = len(AbsorberOut)
ENERGY_WIDTH = len(Energy)
CLOCK_WIDTH = len(Clock)
FRICTION_STATE_WIDTH = len(FrictionState)
#: Per footpad in the peaks block: the supremum of the normal law and its time, the largest
#: mean normal force a step applied and its step's start, the largest depth and its time.
PEAK_WIDTH = 6
#: Per footpad in the touch block: the first touchdown and the last lift-off [s] (-1: none).
TOUCH_WIDTH = 2


@dataclass(frozen=True, slots=True)
class EngineArrays:
    """A copy of a simulation's three engine arrays, with named views into its blocks.

    Built by :meth:`uavland.simulation.Simulation.engine_arrays`: the arrays are the caller's own
    (writable, so that the compiled functions of :mod:`uavland.kernel` and :mod:`uavland.aba` can
    run on them: ``kernel.kinematics(q, v, *engine.arrays)``), never the simulation's. The views
    below share the copy's memory: they show what such a call wrote.

    Attributes:
        ints: The integer array (the :class:`Header`, then the integer blocks).
        reals: The model's constants.
        work: State, scratch and outputs.
    """

    ints: NDArray[np.int64]
    reals: NDArray[np.float64]
    work: NDArray[np.float64]

    @property
    def arrays(self) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        """``(ints, reals, work)``, the compiled functions' last three arguments."""
        return self.ints, self.reals, self.work

    def size(self, slot: Header) -> int:
        """A size of the header (``Header.N_*``, ``Header.NQ``, ``Header.NV``)."""
        return int(self.ints[slot])

    def block(self, slot: Header, size: int) -> NDArray[Any]:
        """The ``size`` values of a block (a view), in ints (``I_*``), reals (``R_*``) or work."""
        array: NDArray[Any] = {"I": self.ints, "R": self.reals, "W": self.work}[slot.name[0]]
        start = int(self.ints[slot])
        return array[start : start + size]

    def _rows(self, slot: Header, count: Header, width: int) -> NDArray[np.float64]:
        n = self.size(count)
        return self.block(slot, n * width).reshape(n, width)

    @property
    def contact_out(self) -> NDArray[np.float64]:
        """Per-footpad outputs, (n_contacts, CONTACT_OUT_WIDTH), columns :class:`ContactOut`."""
        return self._rows(Header.W_CONTACT_OUT, Header.N_CONTACTS, CONTACT_OUT_WIDTH)

    @property
    def absorber_out(self) -> NDArray[np.float64]:
        """Per-absorber outputs, (n_absorbers, ABSORBER_OUT_WIDTH), columns :class:`AbsorberOut`."""
        return self._rows(Header.W_ABSORBER_OUT, Header.N_ABSORBERS, ABSORBER_OUT_WIDTH)

    @property
    def energy(self) -> NDArray[np.float64]:
        """The energy block (ENERGY_WIDTH,), slots :class:`Energy` [J]."""
        return self.block(Header.W_ENERGY, ENERGY_WIDTH)

    @property
    def friction_state(self) -> NDArray[np.float64]:
        """The footpads' friction state, (n_contacts, FRICTION_STATE_WIDTH): FrictionState."""
        return self._rows(Header.W_FRICTION_STATE, Header.N_CONTACTS, FRICTION_STATE_WIDTH)

    @property
    def point_positions(self) -> NDArray[np.float64]:
        """World positions of the points of interest, (n_points, 3) [m]."""
        return self._rows(Header.W_POINT_POS, Header.N_POINTS, 3)

    @property
    def point_velocities(self) -> NDArray[np.float64]:
        """World velocities of the points of interest, (n_points, 3) [m/s]."""
        return self._rows(Header.W_POINT_VEL, Header.N_POINTS, 3)

    @property
    def contact_inverse_mass(self) -> NDArray[np.float64]:
        """The footpads' inverse effective mass, (3 n_contacts, 3 n_contacts) [1/kg]."""
        n3 = 3 * self.size(Header.N_CONTACTS)
        return self.block(Header.R_CONTACT_INVERSE_MASS, n3 * n3).reshape(n3, n3)
