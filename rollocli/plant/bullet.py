"""pybullet, imported once and quietly.

pybullet's C code prints its build time on import (stderr) and ``argv[0]=`` on connect (stdout)
straight to the file descriptors, which would corrupt ``--json`` output and the one-line error
contract; both happen inside :func:`quiet_stdio`.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator

__all__ = ["bullet_client", "pybullet", "quiet_stdio"]


def _flush_c_stdio() -> None:
    """Flush the C library's stdio buffers (a pipe makes printf fully buffered until exit)."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def quiet_stdio() -> Iterator[None]:
    """Point file descriptors 1 and 2 at /dev/null for the duration, then restore them."""
    # The C code writes to the process's descriptors 1 and 2 whatever sys.stdout is (click's
    # test runner swaps in streams without a descriptor), so those are the ones to silence.
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, OSError, ValueError):
            stream.flush()
    fds = [1, 2]
    saved = [os.dup(fd) for fd in fds]
    try:
        with open(os.devnull, "wb") as null:
            for fd in fds:
                os.dup2(null.fileno(), fd)
            try:
                yield
            finally:
                _flush_c_stdio()
    finally:
        for fd, copy in zip(fds, saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)


with quiet_stdio():
    import pybullet
    from pybullet_utils import bullet_client
