"""Unit tests of the engine's layout (uavland.layout): its tables and what a saved file pins."""

from __future__ import annotations

from enum import IntEnum

import numpy as np
import pytest

from uavland import layout
from uavland.layout import (
    LAYOUT_VERSION,
    AbsorberOut,
    Clock,
    ContactOut,
    ContactParam,
    Energy,
    EngineArrays,
    FrictionState,
    Header,
    Param,
)

TABLES: tuple[type[IntEnum], ...] = (
    Header,
    Param,
    ContactParam,
    ContactOut,
    AbsorberOut,
    Energy,
    Clock,
    FrictionState,
)
#: The columns of the saved per-sample tables in layout version 1 (the files written before
#: layout versions existed have these too). Changing one of these tables changes what a saved
#: trajectory means: LAYOUT_VERSION must change with it, and Trajectory.load convert or refuse.
VERSION_1 = {
    "ContactOut": [
        "DEPTH",
        "DEPTH_RATE",
        "NORMAL_FORCE",
        "FRICTION_X",
        "FRICTION_Y",
        "FRICTION_Z",
        "SLIP_SPEED",
        "ACTIVE",
        "NORMAL_X",
        "NORMAL_Y",
        "NORMAL_Z",
        "TANGENTIAL_INVERSE_MASS",
        "APPLIED_NORMAL_FORCE",
        "FRICTION_MODE",
    ],
    "AbsorberOut": ["STROKE", "STROKE_RATE", "FORCE"],
    "Energy": [
        "DISSIPATED",
        "CONTACT_ELASTIC",
        "ABSORBER_ELASTIC",
        "SERVO_WORK",
        "STATUS",
        "BAD_INDEX",
        "MAX_DEPTH",
        "SUBSTEPS",
        "STEP_CONTACT_DISSIPATION",
    ],
    "FrictionState": [
        "MODE",
        "ANCHOR_X",
        "ANCHOR_Y",
        "ANCHOR_Z",
        "SLIP_X",
        "SLIP_Y",
        "SLIP_Z",
        "AGE",
    ],
}


@pytest.mark.parametrize("table", TABLES, ids=lambda t: t.__name__)
def test_every_table_numbers_its_slots_from_zero_without_gaps(table: type[IntEnum]) -> None:
    assert [int(m) for m in table] == list(range(len(table)))


def test_the_widths_are_the_tables_sizes() -> None:
    assert layout.HEADER_SIZE == len(Header) == 85
    assert layout.CONTACT_OUT_WIDTH == len(ContactOut)
    assert layout.ABSORBER_OUT_WIDTH == len(AbsorberOut)
    assert layout.ENERGY_WIDTH == len(Energy)
    assert layout.FRICTION_STATE_WIDTH == len(FrictionState)
    assert layout.N_PARAMS == len(Param) and layout.N_CONTACT_PARAMS == len(ContactParam)


def test_the_header_names_say_which_array_a_block_is_in() -> None:
    for member in Header:
        assert member.name[:2] in ("N_", "I_", "R_", "W_") or member.name in ("NQ", "NV")


def test_the_saved_tables_are_layout_version_1s() -> None:
    assert LAYOUT_VERSION == 1, "a new layout version: add its tables here and a converter"
    for name, columns in VERSION_1.items():
        assert [m.name for m in getattr(layout, name)] == columns


def test_engine_arrays_name_the_blocks() -> None:
    ints = np.zeros(layout.HEADER_SIZE + 2, dtype=np.int64)
    ints[Header.N_CONTACTS] = 2
    ints[Header.W_CONTACT_OUT] = 3
    ints[Header.I_PARENT] = layout.HEADER_SIZE
    work = np.arange(3 + 2 * layout.CONTACT_OUT_WIDTH, dtype=float)
    engine = EngineArrays(ints, np.zeros(1), work)
    assert engine.contact_out.shape == (2, layout.CONTACT_OUT_WIDTH)
    assert engine.contact_out[1, ContactOut.DEPTH] == 3 + layout.CONTACT_OUT_WIDTH
    assert np.shares_memory(engine.contact_out, work)  # a view of the copy it holds
    assert engine.block(Header.I_PARENT, 2).base is ints
    assert engine.arrays == (ints, engine.reals, work)
