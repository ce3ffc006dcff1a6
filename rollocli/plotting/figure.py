"""What every figure module does with a finished figure: make its folder, write it, close it.

Two ways to fail, on purpose: a ``--plot DIR`` folder is the user's choice and rollo names the
files in it, so a folder or file there that cannot be written is bad input (:func:`plot_folder`,
:func:`save_in_folder`: :class:`~rollocli.errors.UsageError`, exit 2). An ``--out FILE`` was
checked while the command line was parsed, so a failure when it is written later is the
environment's (disk full): :func:`save` lets the ``OSError`` reach the CLI's boundary (exit 1).
Either way the figure is closed, so a long ``rollo analyse`` of many logs does not keep them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib as mpl

mpl.use("Agg")

import matplotlib.pyplot as plt

from rollocli.errors import UsageError

__all__ = ["DPI", "plot_folder", "save", "save_in_folder"]

#: Resolution of every PNG rollo writes.
DPI = 110


def plot_folder(out_dir: str | Path) -> Path:
    """``out_dir`` as a folder, created with its parents."""
    folder = Path(out_dir)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        msg = f"{folder}: cannot create the plot folder: {exc.strerror or exc}"
        raise UsageError(msg) from None
    return folder


def save_in_folder(fig: Any, path: Path) -> Path:
    """Write ``fig`` to ``path`` in a :func:`plot_folder` and close it."""
    try:
        fig.savefig(path, dpi=DPI)
    except OSError as exc:
        raise UsageError(f"{path}: cannot write the plot: {exc.strerror or exc}") from None
    finally:
        plt.close(fig)
    return path


def save(fig: Any, path: Path) -> Path:
    """Write ``fig`` to the ``--out`` file ``path`` (its folder created) and close it."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=DPI)
    finally:
        plt.close(fig)
    return path
