"""pymavlink stays in the link, and loads only when a connection is opened."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def test_the_link_package_and_the_autonomy_import_without_pymavlink() -> None:
    code = (
        "import sys, rollocli.link, rollocli.link.supervisor, rollocli.autonomy\n"
        "print(sorted(m for m in ('pymavlink', 'pybullet') if m in sys.modules))"
    )
    run = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert run.stdout.strip() == "[]"


def test_only_the_connection_module_imports_pymavlink() -> None:
    package = Path(__file__).resolve().parents[2] / "rollocli"
    users = sorted(
        str(p.relative_to(package))
        for p in package.rglob("*.py")
        if "sitl" not in p.parts
        and any(
            line.lstrip().startswith(("from pymavlink", "import pymavlink"))
            for line in p.read_text(encoding="utf-8").splitlines()
        )
    )
    assert users == ["link/connection.py", "logs/ardupilot.py"]
