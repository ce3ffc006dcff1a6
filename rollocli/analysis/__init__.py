"""Power, energy per metre, rolling/flying split and break-even from a normalised log.

Plots live in :mod:`rollocli.plotting.analysis` (the only matplotlib user), imported only on demand.
"""

from rollocli.analysis.breakeven import BreakEven, break_even, hover_power_w
from rollocli.analysis.energy import gap_limit_s, path_segments, power_segments, total_power
from rollocli.analysis.export import write_csv
from rollocli.analysis.modes import mode_series
from rollocli.analysis.report import (
    ModeStats,
    Report,
    analyse,
    format_compare,
    format_text,
    no_log_report,
)

__all__ = [
    "BreakEven",
    "ModeStats",
    "Report",
    "analyse",
    "break_even",
    "format_compare",
    "format_text",
    "gap_limit_s",
    "hover_power_w",
    "mode_series",
    "no_log_report",
    "path_segments",
    "power_segments",
    "total_power",
    "write_csv",
]
