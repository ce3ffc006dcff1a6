"""A server that runs its loop in one background thread: the shared start/stop/close life cycle.

The MAVLink sitl and the two firmware physics bridges all serve a plant from a thread that the CLI
or a test starts and stops; this keeps that life cycle in one place.
"""

from __future__ import annotations

import threading

from rollocli.closing import Closing

__all__ = ["ThreadedServer"]


class ThreadedServer(Closing):
    """Start, stop and close a serving loop run in a daemon thread.

    Subclasses set ``_thread``, ``_stop`` and ``_closed`` in their constructor and give
    :meth:`_serve` (the loop, which returns when ``_stop`` is set) and :meth:`_release` (close the
    transport; the plant is the caller's to close).
    """

    _thread_name = "rollo-server"
    _thread: threading.Thread | None
    _stop: threading.Event
    _closed: bool

    def _serve(self) -> None:
        raise NotImplementedError

    def _release(self) -> None:
        raise NotImplementedError

    def start(self) -> None:
        """Serve in a background thread (stop with :meth:`stop` or :meth:`close`)."""
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._serve, name=self._thread_name, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop serving and join the background thread."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None

    def close(self) -> None:
        """Stop and close the transport (the plant is the caller's to close)."""
        if self._closed:
            return
        self.stop()
        self._closed = True
        self._release()
