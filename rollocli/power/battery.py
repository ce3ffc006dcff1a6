"""A LiPo pack: open-circuit voltage curve, internal resistance, coulomb counting.

The pack delivers the electrical power P the vehicle draws. With open-circuit voltage E(soc)
(per-cell curve × cells) and internal resistance R, the terminal voltage is V = E - I R and the
current solves P = V I = (E - I R) I, i.e. R I² - E I + P = 0. The physical root is the small one,

    I = (E - sqrt(E² - 4 R P)) / (2 R)        (I = P / E when R = 0),

which tends to P / E as R → 0; past the pack's maximum power E² / 4R the current saturates at
E / 2R.
State of charge falls by I dt / (3600 C) (coulomb counting, C in Ah). This is what a Pixhawk
power module reports: voltage, current (positive discharging) and remaining charge.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

from rollocli.config.profile import Battery as BatteryConfig

__all__ = ["Battery", "BatteryState", "current_for_power_a"]


@dataclass(frozen=True)
class BatteryState:
    """One battery sample.

    Attributes:
        voltage_v: terminal voltage V = E - I R.
        current_a: current, positive while discharging.
        soc: state of charge after the step, 0..1.
        ocv_v: open-circuit voltage E(soc) of the pack.
    """

    voltage_v: float
    current_a: float
    soc: float
    ocv_v: float


def current_for_power_a(power_w: float, ocv_v: float, resistance_ohm: float) -> float:
    """Return the current that delivers ``power_w`` at the terminals (physical root of P = (E-IR)I).

    Args:
        power_w: electrical power drawn, W (negative charges the pack).
        ocv_v: open-circuit voltage E, V.
        resistance_ohm: internal resistance R, Ω.

    Returns:
        I in A; saturates at E / 2R (the maximum power point) when P > E² / 4R.
    """
    if resistance_ohm <= 0.0:
        return power_w / ocv_v
    disc = ocv_v * ocv_v - 4.0 * resistance_ohm * power_w
    if disc <= 0.0:
        return ocv_v / (2.0 * resistance_ohm)
    # E - sqrt(disc) cancels badly for small P; this form is the same root, well conditioned.
    return 2.0 * power_w / (ocv_v + math.sqrt(disc))


class Battery:
    """A LiPo pack integrated in time.

    Args:
        config: the profile's ``battery`` section.
        soc: initial state of charge (default ``config.initial_soc``).
    """

    def __init__(self, config: BatteryConfig, soc: float | None = None) -> None:
        self._config = config
        self._soc_points = list(config.ocv_soc)
        self._pack_v = [v * config.cells for v in config.ocv_cell_v]
        self._coulombs = config.capacity_ah * 3600.0
        self.soc = float(config.initial_soc if soc is None else soc)
        self.last = BatteryState(self.ocv_v(), 0.0, self.soc, self.ocv_v())

    def ocv_v(self, soc: float | None = None) -> float:
        """Return the pack's open-circuit voltage at ``soc`` (default: now), linear in the table."""
        s = self.soc if soc is None else soc
        xs, ys = self._soc_points, self._pack_v
        if s <= xs[0]:
            return ys[0]
        if s >= xs[-1]:
            return ys[-1]
        i = bisect.bisect_right(xs, s)
        f = (s - xs[i - 1]) / (xs[i] - xs[i - 1])
        return ys[i - 1] + f * (ys[i] - ys[i - 1])

    def step(self, power_w: float, dt_s: float) -> BatteryState:
        """Draw ``power_w`` for ``dt_s`` seconds and return the sample (current at the step start).

        Args:
            power_w: mean electrical power over the step, W.
            dt_s: step length, s.
        """
        ocv = self.ocv_v()
        current = current_for_power_a(power_w, ocv, self._config.internal_resistance_ohm)
        voltage = ocv - current * self._config.internal_resistance_ohm
        self.soc = min(1.0, max(0.0, self.soc - current * dt_s / self._coulombs))
        self.last = BatteryState(voltage, current, self.soc, ocv)
        return self.last
