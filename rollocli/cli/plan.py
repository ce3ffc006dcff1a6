"""``rollo plan``: the hybrid A* global plan of a mission on its known map."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from rollocli.cli.main import run_guarded
from rollocli.cli.options import json_option, profile_option

__all__ = ["plan"]


@click.command()
@click.argument("mission_name", metavar="MISSION")
@profile_option
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=Path("plan.png"),
    show_default=True,
    help="The picture: top and side views, rolling blue, flying red.",
)
@click.option(
    "--obstacles/--no-obstacles", default=None, help="Removable obstacles in or out (mission's)."
)
@click.option(
    "--mobility",
    type=click.Choice(["hybrid", "roll-only", "fly-only"]),
    default=None,
    help="Override the mission's mobility.",
)
@json_option
def plan(
    mission_name: str,
    profile_name: str,
    out: Path,
    obstacles: bool | None,
    mobility: str | None,
    as_json: bool,
) -> None:
    """Plan where the vehicle rolls and where it flies, with estimated energy and time.

    The plan is made on the mission's known world (every box, as the vehicle would map it), leg by
    leg through the mission's goals.

    \b
    Examples:
      rollo plan test_course
      rollo plan missions/hop_obstacle.yaml --json
      rollo plan test_course --no-obstacles --out plan.png
    """

    def body() -> None:
        from rollocli.autonomy.pipeline import plan_mission  # noqa: PLC0415
        from rollocli.config import load_mission, load_profile  # noqa: PLC0415
        from rollocli.plotting.plan import plot_paths  # noqa: PLC0415

        profile = load_profile(profile_name)
        mission = load_mission(mission_name, obstacles=obstacles, mobility=mobility)
        for line in dict.fromkeys(mission.check_against(profile)):
            click.echo(f"warning: {line}", err=True)
        legs = plan_mission(mission, profile)
        nodes = [n for leg in legs for n in leg.nodes]
        doc: dict[str, Any] = {
            "length_m": sum(leg.length_m for leg in legs),
            "rolling_distance_m": sum(leg.rolling_distance_m for leg in legs),
            "flying_distance_m": sum(leg.flying_distance_m for leg in legs),
            "takeoffs": sum(leg.takeoffs for leg in legs),
            "estimated_energy_j": sum(leg.estimated_energy_j for leg in legs),
            "estimated_time_s": sum(leg.estimated_time_s for leg in legs),
            "planning_time_s": sum(leg.planning_time_s for leg in legs),
            "path": [[x, y, z, mode.value] for x, y, z, mode in nodes],
        }
        points = [n[:3] for n in nodes]
        import numpy as np  # noqa: PLC0415

        plot_paths(
            out,
            f"rollo plan {mission.name} ({mission.mobility.value})",
            mission.boxes(),
            [(np.array(points), [n[3].value for n in nodes])],
            [(x, y) for x, y, _ in mission.waypoints()],
        )
        if as_json:
            click.echo(json.dumps(doc))
            return
        click.echo(
            f"{mission.name}: {doc['length_m']:.1f} m — rolled {doc['rolling_distance_m']:.1f} m, "
            f"flown {doc['flying_distance_m']:.1f} m, {doc['takeoffs']} take-off(s)"
        )
        click.echo(
            f"estimated energy {doc['estimated_energy_j'] / 1000:.1f} kJ "
            f"({doc['estimated_energy_j'] / 3600:.2f} Wh), time {doc['estimated_time_s']:.0f} s; "
            f"planned in {doc['planning_time_s'] * 1000:.0f} ms"
        )
        click.echo(f"picture: {out}")

    run_guarded(body)
