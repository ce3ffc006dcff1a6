"""The spelled-out MAVLink numbers agree with pymavlink's dialect; PX4/ArduPilot encodings."""

from __future__ import annotations

import struct

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav2

from rollocli.link.protocol import (
    ARDUPILOT_MODES,
    ATTITUDE_TARGET_IGNORE_BODY_RATES,
    POSITION_TARGET_POSITION_YAW_ONLY,
    PX4_MODES,
    Autopilot,
    FlightMode,
    LandedState,
    Mav,
    decode_param_value,
    encode_param_value,
    in_mode,
    mode_name,
)


def test_every_constant_matches_pymavlink() -> None:
    for name, value in vars(Mav).items():
        if name.startswith("MSG_"):
            assert getattr(mav2, "MAVLINK_MSG_ID_" + name[4:]) == value, name
        elif name.startswith("MAV_"):
            assert getattr(mav2, name) == value, name
    assert LandedState.ON_GROUND.value == mav2.MAV_LANDED_STATE_ON_GROUND
    assert LandedState.IN_AIR.value == mav2.MAV_LANDED_STATE_IN_AIR


def test_type_masks_are_the_named_bits() -> None:
    assert ATTITUDE_TARGET_IGNORE_BODY_RATES == (
        mav2.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
        | mav2.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
        | mav2.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
    )
    ignored = (
        "VX",
        "VY",
        "VZ",
        "AX",
        "AY",
        "AZ",
        "YAW_RATE",
    )
    want = 0
    for axis in ignored:
        want |= getattr(mav2, f"POSITION_TARGET_TYPEMASK_{axis}_IGNORE")
    assert want == POSITION_TARGET_POSITION_YAW_ONLY


def test_px4_custom_modes_are_main_and_sub_mode_bytes() -> None:
    # px4_custom_mode.h: OFFBOARD main 6 -> 0x00060000; AUTO.LAND main 4 sub 6 -> 0x06040000.
    assert PX4_MODES[FlightMode.ROLLO].custom_mode == 0x0006_0000
    assert PX4_MODES[FlightMode.LAND].custom_mode == 0x0604_0000
    assert (PX4_MODES[FlightMode.LAND].param2, PX4_MODES[FlightMode.LAND].param3) == (4.0, 6.0)
    assert mode_name(Autopilot.PX4, 0x0006_0000) == "OFFBOARD"
    assert mode_name(Autopilot.PX4, 0x0304_0000) == "AUTO.LOITER"
    assert in_mode(Autopilot.PX4, 0x0604_0000, FlightMode.LAND)
    assert not in_mode(Autopilot.PX4, 0x0304_0000, FlightMode.LAND)


def test_ardupilot_mode_numbers() -> None:
    assert ARDUPILOT_MODES[FlightMode.ROLLO].custom_mode == mav2.COPTER_MODE_GUIDED
    assert ARDUPILOT_MODES[FlightMode.LAND].custom_mode == mav2.COPTER_MODE_LAND
    assert ARDUPILOT_MODES[FlightMode.HOLD].custom_mode == mav2.COPTER_MODE_BRAKE
    assert mode_name(Autopilot.ARDUPILOT, 4) == "GUIDED"
    assert mode_name(Autopilot.ARDUPILOT, 99) == "MODE(99)"


@pytest.mark.parametrize("value", [-1, 0, 4, 5, 9, 2**31 - 1, -(2**31)])
def test_px4_integers_travel_bytewise(value: int) -> None:
    wire = encode_param_value(Autopilot.PX4, value, Mav.MAV_PARAM_TYPE_INT32)
    # The float's bytes are the int's bytes (independent truth: struct).
    assert struct.pack("<f", wire) == struct.pack("<i", value)
    assert decode_param_value(Autopilot.PX4, wire, Mav.MAV_PARAM_TYPE_INT32) == value


def test_ardupilot_integers_travel_as_floats() -> None:
    assert encode_param_value(Autopilot.ARDUPILOT, 8, Mav.MAV_PARAM_TYPE_INT8) == 8.0
    assert decode_param_value(Autopilot.ARDUPILOT, 5.0, Mav.MAV_PARAM_TYPE_INT8) == 5
    assert decode_param_value(Autopilot.PX4, 0.5, Mav.MAV_PARAM_TYPE_REAL32) == 0.5
