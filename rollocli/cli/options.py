"""Options shared by several commands, as decorators (the pip-tools pattern)."""

from __future__ import annotations

import click

from rollocli.config import DEFAULT_PROFILE

__all__ = [
    "json_option",
    "mobility_option",
    "obstacles_option",
    "out_option",
    "profile_option",
    "seed_option",
]

profile_option = click.option(
    "--profile",
    "profile_name",
    default=DEFAULT_PROFILE,
    show_default=True,
    metavar="P",
    help="Vehicle profile: a YAML path or a bundled name (rollocopter, quad-no-wheels).",
)

json_option = click.option(
    "--json", "as_json", is_flag=True, help="Print one JSON document for machines, nothing else."
)

seed_option = click.option(
    "--seed", default=0, show_default=True, type=int, help="Seed of every random generator."
)


def out_option(default: str, help_text: str) -> object:
    """An ``--out`` option with a per-command default."""
    return click.option("--out", "out", default=default, show_default=True, help=help_text)


obstacles_option = click.option(
    "--obstacles/--no-obstacles",
    default=None,
    help="Removable obstacles in or out (default: the mission's).",
)

mobility_option = click.option(
    "--mobility",
    type=click.Choice(["hybrid", "roll-only", "fly-only"]),
    default=None,
    help="Override the mission's mobility.",
)
