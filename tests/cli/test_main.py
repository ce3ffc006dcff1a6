"""The command group: the five jobs in the product's order, then the tools; light imports."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

import rollocli
from rollocli.cli.main import cli


def test_help_lists_the_five_jobs_in_order() -> None:
    result = CliRunner().invoke(cli, ["--help"])
    assert result.exit_code == 0
    names = [
        line.split()[0] for line in result.output.split("Commands:")[1].splitlines() if line.strip()
    ]
    # The five jobs first, in the product's order; then the tools: `sitl` (the plant as a MAVLink
    # vehicle), `sweep` (many sims on Dask) and `log` (recover a killed run's MCAP).
    assert names[:5] == ["plan", "sim", "fly", "analyse", "tune"]
    assert names[5:] == ["sitl", "sweep", "log"]


def test_real_subprocess_help() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "rollocli", "--help"], capture_output=True, text=True, check=True
    )
    assert "tune" in out.stdout


def test_core_packages_do_not_load_heavy_dependencies() -> None:
    code = (
        "import sys, rollocli.config, rollocli.geometry, rollocli.vehicle, rollocli.timing;"
        "bad = [m for m in ('pybullet', 'pymavlink', 'matplotlib') if m in sys.modules];"
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_autonomy_imports_without_physics_mavlink_or_mcap() -> None:
    # The autonomy records through its Sink protocol: a Dask worker or a companion computer can
    # import it (and its runner) without the plant, the link or the MCAP writer.
    code = (
        "import sys, rollocli.autonomy, rollocli.autonomy.runner;"
        "heavy = ('pybullet', 'pymavlink', 'matplotlib', 'mcap', 'zstandard');"
        "print(sorted(m for m in heavy if m in sys.modules))"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == "[]"


def test_output_into_a_closed_pipe_stops_quietly(tmp_path: Path) -> None:
    """`rollo … | head` closing the pipe early: exit 1 and no traceback, not a BrokenPipeError."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "rollocli", "plan", "test_course", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=tmp_path,  # the plan's PNG goes here, not into the checkout
        env={**os.environ, "PYTHONPATH": str(Path(rollocli.__file__).parents[1])},
    )
    assert proc.stdout is not None
    assert proc.stderr is not None
    proc.stdout.close()  # the reader is gone before the first write
    stderr = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 1, stderr
    assert "Traceback" not in stderr
    assert "BrokenPipe" not in stderr
