"""Heavy dependencies stay put: matplotlib only for plots, pymavlink only on demand."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def test_analysis_and_logs_do_not_load_matplotlib_or_pymavlink() -> None:
    code = (
        "import sys, rollocli.analysis, rollocli.logs, rollocli.cli.analyse\n"
        "print(sorted(m for m in ('matplotlib', 'pymavlink') if m in sys.modules))"
    )
    run = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert run.stdout.strip() == "[]"


def test_pymavlink_is_imported_by_one_log_module_only() -> None:
    package = Path(__file__).resolve().parents[2] / "rollocli"
    users = sorted(
        str(p.relative_to(package))
        for folder in ("logs", "analysis")
        for p in (package / folder).glob("*.py")
        if any(
            line.lstrip().startswith(("from pymavlink", "import pymavlink"))
            for line in p.read_text(encoding="utf-8").splitlines()
        )
    )
    assert users == ["logs/ardupilot.py"]
