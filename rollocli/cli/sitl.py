"""``rollo sitl``: the pybullet plant as a MAVLink vehicle (PX4 or ArduPilot), in real time."""

from __future__ import annotations

import signal
import time
from types import FrameType
from typing import Any

import click

from rollocli.cli.options import autopilot_option, profile_option, seed_option
from rollocli.config import load_mission, load_profile

__all__ = ["sitl"]


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    del signum, frame
    raise KeyboardInterrupt


@click.command(name="sitl")
@click.argument("mission", required=False, metavar="[MISSION]")
@click.option(
    "--mavlink",
    "url",
    default="udpout:127.0.0.1:14550",
    show_default=True,
    metavar="URL",
    help="Where to serve, as pymavlink takes it: udpout:HOST:PORT (send to a client listening "
    "there), udpin:HOST:PORT or tcpin:HOST:PORT (wait for it).",
)
@autopilot_option(
    "--autopilot",
    "Whose semantics to speak: modes, arming, offboard/guided, land detector, streams.",
    default="px4",
)
@profile_option
@seed_option
@click.option(
    "--px4-sih-current",
    is_flag=True,
    help="Report the battery current as -1 (unknown), as PX4's SIH simulation does.",
)
@click.option(
    "--obstacles/--no-obstacles",
    default=None,
    help="Put the mission's removable obstacles in or out [default: as the mission says].",
)
@click.option(
    "--speed",
    type=click.FloatRange(min=0.1, max=20.0),
    default=1.0,
    show_default=True,
    help="Simulated seconds per wall second; 1 is real time (faster is for tests only: every "
    "MAVLink timeout then elapses faster too).",
)
@click.option(
    "--duration",
    "duration_s",
    type=click.FloatRange(min=0.0, min_open=True),
    metavar="S",
    help="Stop after S simulated seconds [default: run until Ctrl-C].",
)
@autopilot_option(
    "--physics-for",
    "Be the physics of the real autopilot's SITL instead of emulating one: PX4's simulator "
    "interface (PX4 connects to TCP 4560) or ArduPilot's JSON backend (UDP 9002).",
)
@click.option(
    "--physics-endpoint",
    metavar="ADDR",
    help="With --physics-for: where to listen [default: tcpin:127.0.0.1:4560 for px4, "
    "127.0.0.1:9002 for ardupilot].",
)
@click.option(
    "--status-every",
    "status_every_s",
    type=click.FloatRange(min=0.2),
    default=5.0,
    show_default=True,
    metavar="S",
    help="Seconds between status lines on stderr.",
)
def sitl(
    *,
    mission: str | None,
    url: str,
    autopilot: str,
    profile_name: str,
    seed: int,
    px4_sih_current: bool,
    obstacles: bool | None,
    speed: float,
    duration_s: float | None,
    physics_for: str | None,
    physics_endpoint: str | None,
    status_every_s: float,
) -> None:
    """Serve the simulated vehicle over MAVLink 2 as a PX4 or ArduPilot autopilot.

    The plant runs in real time with the mission's world (or an empty floor) and answers as
    system 1, component 1: HEARTBEAT, streams on request, parameters, arming, modes, offboard
    (PX4) or guided (ArduPilot) set-points, land detector and failsafes. Point `rollo fly`, a
    ground station or MAVSDK at it. Ctrl-C stops it.

    \b
    Examples:
      rollo sitl missions/test_course.yaml --autopilot px4
      rollo sitl test_course --autopilot ardupilot --mavlink tcpin:127.0.0.1:5760
      rollo sitl --mavlink udpout:127.0.0.1:14540 --px4-sih-current
    """

    # Imported here: rollocli.cli.main imports every command, so importing it at the top would
    # be a cycle when this module is imported first.
    from rollocli.cli.main import run_guarded  # noqa: PLC0415

    def body() -> None:
        from rollocli.plant import Plant  # noqa: PLC0415  (pybullet)
        from rollocli.sitl import MavlinkPlant  # noqa: PLC0415  (pymavlink)

        profile = load_profile(profile_name)
        boxes = []
        start = None
        yaw = 0.0
        if mission is not None:
            m = load_mission(mission, obstacles=obstacles)
            boxes = m.boxes()
            x, y, ground_z = m.start_p_world_m  # the contact point: the axle is a radius higher
            start = (x, y, ground_z + profile.wheels.radius_m + 1e-4)
            yaw = m.start_yaw_rad
        server: Any
        if physics_for is not None:  # rollo's plant as the real firmware's simulator
            from rollocli.hil import open_bridge  # noqa: PLC0415

            plant, server = open_bridge(
                physics_for,
                profile,
                boxes,
                seed=seed,
                start_p_world_m=start,
                start_yaw_rad=yaw,
                speed=speed,
                endpoint=physics_endpoint,
            )
            what, where = f"physics for {physics_for}", server.endpoint
        else:
            what, where = f"{autopilot} vehicle (system 1)", url
            # No lidar: nothing sends it over MAVLink, and it would cost real time.
            plant = Plant(
                profile, boxes, seed=seed, start_p_world_m=start, start_yaw_rad=yaw, lidar=False
            )
            try:
                server = MavlinkPlant(
                    plant,
                    url=url,
                    autopilot=autopilot,
                    speed=speed,
                    px4_sih_current=px4_sih_current,
                )
            except BaseException:
                plant.close()
                raise
        previous = signal.signal(signal.SIGTERM, _raise_interrupt)
        world = mission if mission is not None else "empty floor"
        click.echo(
            f"rollo sitl: {what} on {where}, {world}, "
            f"profile {profile.name}, {speed:g}x real time; Ctrl-C stops",
            err=True,
        )
        try:
            server.start()
            next_line = time.monotonic() + status_every_s
            while True:
                time.sleep(0.05)
                status = server.status()
                if duration_s is not None and status.t_s >= duration_s:
                    break
                if time.monotonic() >= next_line:
                    next_line += status_every_s
                    click.echo(status.line(), err=True)
        except KeyboardInterrupt:
            pass
        finally:
            server.close()
            plant.close()
            signal.signal(signal.SIGTERM, previous)
        final = server.status()
        click.echo(final.line(), err=True)
        if final.slips:
            click.echo(
                f"warning: fell behind real time {final.slips} times (host too busy)", err=True
            )

    run_guarded(body)
