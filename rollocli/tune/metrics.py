"""Step-response metrics: rise time, overshoot, settling time, steady-state error.

Compute first, plot second (the python-control pattern): :func:`step_metrics` returns a
:class:`StepMetrics` and plotting lives in :mod:`rollocli.plotting`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["StepMetrics", "step_metrics"]


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of one step, in the response's units.

    Attributes:
        rise_time_s: time from 10 % to 90 % of the step (NaN if never reached).
        overshoot_pct: peak beyond the final set-point, percent of the step (≥ 0).
        settling_time_s: time after the step until the response stays within ``band`` of the
            step around the set-point (NaN if it never settles in the window).
        steady_state_error: set-point − mean response over the last ``tail_fraction`` of the
            window, in the response's units.
    """

    rise_time_s: float
    overshoot_pct: float
    settling_time_s: float
    steady_state_error: float

    def as_dict(self) -> dict[str, float | None]:
        """JSON-ready values (NaN becomes None)."""
        return {k: (None if math.isnan(v) else float(v)) for k, v in asdict(self).items()}

    @property
    def settled(self) -> bool:
        """Whether the response settled inside the window."""
        return not math.isnan(self.settling_time_s)


def step_metrics(
    t_s: ArrayLike,
    response: ArrayLike,
    t_step_s: float,
    initial: float,
    final: float,
    band: float = 0.02,
    tail_fraction: float = 0.2,
) -> StepMetrics:
    """Measure one step of ``response`` from ``initial`` to ``final`` applied at ``t_step_s``.

    Args:
        t_s: sample times, shape (N,), ascending.
        response: measured output at ``t_s``, shape (N,).
        t_step_s: when the set-point stepped.
        initial, final: set-point before and after the step.
        band: settling band as a fraction of |final − initial| (2 % by default).
        tail_fraction: fraction of the post-step window used for the steady-state error.

    Returns:
        The metrics; the direction of the step is handled (a negative step works the same).
    """
    t = np.asarray(t_s, dtype=float)
    y = np.asarray(response, dtype=float)
    step = final - initial
    if step == 0:
        msg = "step_metrics needs final != initial"
        raise ValueError(msg)
    after = t >= t_step_s
    t_a = t[after] - t_step_s
    # Normalised progress: 0 at the initial value, 1 at the final one.
    x = (y[after] - initial) / step

    def first_crossing(level: float) -> float:
        idx = np.nonzero(x >= level)[0]
        if idx.size == 0:
            return math.nan
        i = int(idx[0])
        if i == 0:
            return float(t_a[0])
        # Linear interpolation between the samples around the crossing.
        x0, x1 = x[i - 1], x[i]
        frac = (level - x0) / (x1 - x0) if x1 != x0 else 0.0
        return float(t_a[i - 1] + frac * (t_a[i] - t_a[i - 1]))

    rise = first_crossing(0.9) - first_crossing(0.1)
    overshoot = max(0.0, float(np.max(x)) - 1.0) * 100.0 if x.size else math.nan
    outside = np.nonzero(np.abs(x - 1.0) > band)[0]
    if x.size == 0:
        settling = math.nan
    elif outside.size == 0:
        settling = 0.0
    elif int(outside[-1]) == x.size - 1:
        settling = math.nan
    else:
        settling = float(t_a[int(outside[-1]) + 1])
    tail = max(1, round(x.size * tail_fraction))
    sse = float(final - np.mean(y[after][-tail:])) if x.size else math.nan
    return StepMetrics(rise, overshoot, settling, sse)
