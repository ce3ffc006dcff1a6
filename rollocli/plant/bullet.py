"""pybullet, imported once and quietly.

pybullet's C code prints its build time on import and ``argv[0]=`` on connect straight to file
descriptor 1, which would corrupt ``--json`` output; both happen inside :func:`quiet_stdout`.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

__all__ = ["bullet_client", "pybullet", "quiet_stdout"]


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Point file descriptor 1 at /dev/null for the duration, then restore it."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # a captured stream without a descriptor
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


with quiet_stdout():
    import pybullet
    from pybullet_utils import bullet_client
