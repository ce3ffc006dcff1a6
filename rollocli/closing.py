"""Objects that own a file, a socket or a cluster: ``with`` closes them, whatever happens.

The recorder, the sweep engine and the MAVLink/physics servers each used to spell out the same
``__enter__``/``__exit__`` pair; this is it, once.
"""

from __future__ import annotations

from typing import Self

__all__ = ["Closing"]


class Closing:
    """``with obj:`` gives ``obj`` and calls :meth:`close` on the way out, also when an exception
    (``KeyboardInterrupt`` from SIGINT/SIGTERM included) unwinds the block."""

    def close(self) -> None:
        """Release what the object holds (idempotent)."""
        raise NotImplementedError

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
