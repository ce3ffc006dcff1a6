"""ArduPilot's ARM record is written when the state changes: a log that starts before arming.

With ``LOG_DISARMED 1`` (needed to see the arming at all: without it the log opens at arming and
has no ARM record of it) the log starts with the vehicle on the ground, disarmed, and its first
ARM record is the arming. That time is idle, not rolling (seen on ArduCopter SITL with rollo's
plant: 43 s before arming read as rolling).
"""

from __future__ import annotations

import numpy as np

from rollocli.logs.ardupilot import _df_armed


def test_before_the_first_arming_record_the_vehicle_was_disarmed() -> None:
    armed = _df_armed({"ARM": np.array([[43.8, 1.0], [118.1, 0.0]])})
    assert armed is not None
    np.testing.assert_array_equal(armed.t_s, [0.0, 43.8, 118.1])
    np.testing.assert_array_equal(armed.value, [0.0, 1.0, 0.0])


def test_a_first_disarmed_record_is_held_backwards() -> None:
    armed = _df_armed({"ARM": np.array([[5.0, 0.0]])})  # the state written when the log opened
    assert armed is not None
    np.testing.assert_array_equal(armed.value, [0.0])
