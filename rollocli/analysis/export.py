"""The normalised series as CSV (``rollo analyse --csv FILE``)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from rollocli.analysis.energy import total_power
from rollocli.errors import UsageError
from rollocli.logs.series import LogData, Modes

__all__ = ["write_csv"]


def write_csv(path: str | Path, data: LogData, modes: Modes | None) -> int:
    """Write one row per power sample (or per position sample when there is no power).

    Columns: ``t_s``, ``power_w`` (all packs), ``voltage_v[pack]``/``current_a[pack]`` per pack,
    ``east_m``/``north_m``/``up_m`` (ENU, interpolated in time), ``mode``. Unknown values are empty.

    Returns:
        The number of rows written.

    Raises:
        UsageError: the file cannot be written.
    """
    t_p, p_w = total_power(data.batteries)
    if len(t_p):
        t = t_p
    elif data.track is not None:
        t = data.track.t_s
    else:
        t = np.zeros(0)
    columns: dict[str, np.ndarray] = {
        "t_s": t,
        "power_w": p_w if len(t_p) else np.full(len(t), np.nan),
    }
    for pack in data.batteries:
        for name, values in (("voltage_v", pack.voltage_v), ("current_a", pack.current_a)):
            ok = np.isfinite(values)
            col = np.full(len(t), np.nan)
            if ok.sum() >= 1:
                inside = (t >= pack.t_s[ok][0]) & (t <= pack.t_s[ok][-1])
                col[inside] = np.interp(t[inside], pack.t_s[ok], values[ok])
            columns[f"{name}[{pack.name}]"] = col
    for axis, name in enumerate(("east_m", "north_m", "up_m")):
        col = np.full(len(t), np.nan)
        if data.track is not None:
            values = data.track.p_enu_m[:, axis]
            ok = np.isfinite(values)
            if ok.any():
                inside = (t >= data.track.t_s[ok][0]) & (t <= data.track.t_s[ok][-1])
                col[inside] = np.interp(t[inside], data.track.t_s[ok], values[ok])
        columns[name] = col
    mode = modes.at(t) if modes is not None else np.array([""] * len(t))
    try:
        with Path(path).open("w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow([*columns, "mode"])
            for i in range(len(t)):
                row = ["" if not np.isfinite(c[i]) else f"{c[i]:.9g}" for c in columns.values()]
                writer.writerow([*row, str(mode[i])])
    except OSError as exc:
        raise UsageError(f"{path}: cannot write the CSV: {exc.strerror or exc}") from None
    return len(t)
