"""``rollo plan``: the hybrid A* global plan of a mission on its known map."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import click

from rollocli.cli.main import run_guarded
from rollocli.cli.options import (
    json_option,
    mobility_option,
    obstacles_option,
    output_file,
    profile_option,
)

__all__ = ["PICTURE_SUFFIXES", "plan"]

#: Picture formats matplotlib writes (with Pillow for JPEG, TIFF and WebP).
PICTURE_SUFFIXES = (
    ".png",
    ".pdf",
    ".svg",
    ".svgz",
    ".eps",
    ".ps",
    ".jpg",
    ".jpeg",
    ".tif",
    ".tiff",
    ".webp",
)


@click.command()
@click.argument("mission_name", metavar="MISSION")
@profile_option
@click.option(
    "--out",
    type=output_file(*PICTURE_SUFFIXES),
    default=Path("plan.png"),
    show_default=True,
    help="The picture: top and side views, rolling blue, flying red.",
)
@obstacles_option
@mobility_option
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
        from rollocli.autonomy.estimate import estimate_mission  # noqa: PLC0415
        from rollocli.config import load_mission, load_profile  # noqa: PLC0415
        from rollocli.plotting.plan import plot_paths  # noqa: PLC0415

        profile = load_profile(profile_name)
        mission = load_mission(mission_name, obstacles=obstacles, mobility=mobility)
        for line in dict.fromkeys(mission.check_against(profile)):
            click.echo(f"warning: {line}", err=True)
        estimate = estimate_mission(mission, profile)
        doc = estimate.to_json()
        nodes = [n for leg in estimate.legs for n in leg.nodes]
        points = [n[:3] for n in nodes]
        import numpy as np  # noqa: PLC0415

        with tempfile.TemporaryDirectory(prefix="rollo-plan-") as scratch:
            # matplotlib's image writers ignore some write errors (a full disk, /dev/full):
            # draw into a scratch file, then copy it with Python's I/O, which reports them.
            drawn = plot_paths(
                Path(scratch) / f"plan{out.suffix or '.png'}",
                f"rollo plan {mission.name} ({mission.mobility.value})",
                mission.boxes(),
                [(np.array(points), [n[3].value for n in nodes])],
                [(x, y) for x, y, _ in mission.waypoints()],
            )
            out.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(drawn, out)
        if as_json:
            click.echo(json.dumps(doc))
            return
        click.echo(
            f"{mission.name}: {doc['length_m']:.1f} m — rolled {doc['rolling_distance_m']:.1f} m, "
            f"flown {doc['flying_distance_m']:.1f} m, {doc['takeoffs']} take-off(s)"
        )
        planning_s = sum(leg.planning_time_s for leg in estimate.legs)
        click.echo(
            f"estimated energy {estimate.energy_j / 1000:.1f} kJ "
            f"({estimate.energy_j / 3600:.2f} Wh), time {estimate.time_s:.0f} s "
            f"(with {estimate.turn_rad:.1f} rad of turns on the spot); "
            f"planned in {planning_s * 1000:.0f} ms"
        )
        for i, r in enumerate(estimate.rolling):  # planning/speed.py's choice per stretch
            speeds = sorted({round(float(v), 2) for v in r.segment_speed_m_s})
            click.echo(
                f"rolling stretch {i + 1}: {r.length_m:.1f} m at "
                f"{'/'.join(f'{v:g}' for v in speeds)} m/s (mean {r.mean_speed_m_s:.2f}), "
                f"{r.energy_j / 1000:.2f} kJ, {int((~r.spot_turn).sum())} arc(s), "
                f"{int(r.spot_turn.sum())} turn(s) on the spot ({r.spot_energy_j / 1000:.2f} kJ)"
            )
        click.echo(f"picture: {out}")

    run_guarded(body)
