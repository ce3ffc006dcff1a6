"""Where the autonomy writes what it did: the channel calls, not the MCAP writer behind them.

The autonomy runs on a laptop, in a Dask worker and beside a Pixhawk; none of them should need the
MCAP and zstandard libraries just to import it. :class:`~rollocli.recording.sink.Sink` holds
rollo's channel calls (``event``, ``mode``, ``state``, ``plan_scene``, …) written once on top of
two abstract ones (a typed record, a Foxglove message) and imports no MCAP;
:class:`~rollocli.recording.Recorder` is the MCAP sink, and a test double or another log format
can be one by supplying those two.
"""

from __future__ import annotations

from rollocli.recording.sink import Sink

__all__ = ["Sink"]
