"""``rollo fly``: the autonomy on a real (or SITL) PX4 or ArduPilot autopilot over MAVLink."""

from __future__ import annotations

import dataclasses
import json
import math
import shlex
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import click

from rollocli.cli.options import (
    POSITIVE,
    input_file,
    json_option,
    mobility_option,
    obstacles_option,
    output_file,
    profile_option,
)
from rollocli.errors import LinkError, UsageError

if TYPE_CHECKING:
    from rollocli.config import Mission, Profile
    from rollocli.link import FlightSession, PreflightReport, Supervisor
    from rollocli.link.flight import FlightRequest
    from rollocli.recording import Recorder

__all__ = ["fly"]


@click.command()
@click.argument("mission_name", metavar="MISSION")
@profile_option
@click.option(
    "--connect",
    "url",
    required=True,
    metavar="URL",
    help="MAVLink URL as pymavlink takes it: udpin:0.0.0.0:14540, tcp:127.0.0.1:5760, "
    "/dev/ttyACM0,921600.",
)
@click.option(
    "--autopilot",
    type=click.Choice(["auto", "px4", "ardupilot"]),
    default="auto",
    show_default=True,
    help="Expect this flight stack (auto: from the HEARTBEAT).",
)
@click.option(
    "--out",
    type=output_file(),
    default=Path("runs/fly.mcap"),
    show_default=True,
    help="The run's MCAP log.",
)
@click.option("--yes", is_flag=True, help="Arm without asking.")
@click.option(
    "--dry-run", is_flag=True, help="Shadow mode: no arming, no set-points; log what would be sent."
)
@click.option(
    "--signing-key",
    type=input_file(),
    default=None,
    help="MAVLink 2 signing: a 32-byte key file, or a passphrase file (SHA-256).",
)
@click.option(
    "--timeout",
    "timeout_s",
    type=POSITIVE,
    default=10.0,
    show_default=True,
    help="Seconds to wait for the autopilot's heartbeat.",
)
@click.option(
    "--param",
    "params",
    multiple=True,
    metavar="NAME=VALUE",
    help="Set an autopilot parameter before the pre-flight check (repeatable), e.g. "
    "COM_OBL_RC_ACT=4. Not in a dry run.",
)
@click.option(
    "--pose-udp",
    "pose_udp",
    metavar="HOST:PORT",
    default=None,
    help="Forward an external pose (VIO, motion capture) received as JSON datagrams "
    '{"p_world_m": [x,y,z], "q_wb_xyzw": [x,y,z,w]} (ENU/FLU) on this UDP address to the '
    "autopilot's EKF; the pre-flight then checks EKF2_EV_CTRL / EK3_SRC1_*.",
)
@click.option(
    "--pose-as",
    type=click.Choice(["vision", "odometry"]),
    default="vision",
    show_default=True,
    help="Forward the pose as VISION_POSITION_ESTIMATE or ODOMETRY.",
)
@click.option(
    "--start",
    type=click.Choice(["here", "as-is"]),
    default="here",
    show_default=True,
    help="here: the vehicle, where it stands at the pre-flight, is the mission's start pose "
    "(position and heading; put it down facing the start's heading): the mission, its map and "
    "geofence move with it. as-is: the autopilot's local frame is the mission's (a surveyed "
    "origin, e.g. motion capture); the vehicle must then stand at the start.",
)
@obstacles_option
@mobility_option
@json_option
def fly(
    mission_name: str,
    profile_name: str,
    url: str,
    autopilot: Literal["auto", "px4", "ardupilot"],
    out: Path,
    yes: bool,
    dry_run: bool,
    signing_key: Path | None,
    timeout_s: float,
    params: tuple[str, ...],
    pose_udp: str | None,
    pose_as: str,
    start: Literal["here", "as-is"],
    obstacles: bool | None,
    mobility: str | None,
    as_json: bool,
) -> None:
    """Fly MISSION on a Pixhawk (PX4 OFFBOARD or ArduPilot GUIDED) with rollo's autonomy.

    Connects, prints the pre-flight report (heartbeat, position, battery, start, geofence and the
    autopilot's failsafe, hover and land-detector parameters), asks before arming unless --yes,
    flies, lands and disarms. Ctrl-C lands; a second Ctrl-C force-disarms on the ground and, in
    the air, leaves the landing to the autopilot; Ctrl-\\ force-disarms anywhere (in the air the
    vehicle falls). On PX4, for a mission that rolls, rollo sets COM_OBL_RC_ACT 7 and
    COM_DISARM_LAND/PRFLT -1 while on the ground and restores yours in the air, at the landing
    and at every exit (see the README). Exit code: 0 goal
    reached (landed and disarmed), 3 collision or geofence, 4 time-out, 5 no path, 130
    interrupted, 1 anything else (the JSON's "outcome" says which).

    \b
    Examples:
      rollo fly test_course --connect udpin:0.0.0.0:14540 --dry-run
      rollo fly test_course --connect tcp:127.0.0.1:5760 --autopilot ardupilot --yes
      rollo fly test_course --connect udpin:0.0.0.0:14540 --mobility fly-only --no-obstacles
      rollo fly test_course --connect udpin:0.0.0.0:14540 --start as-is   # mocap frame
    """

    def body() -> int:
        from rollocli.config import load_mission, load_profile  # noqa: PLC0415

        request = _request(url, autopilot, timeout_s, signing_key, dry_run, params, pose_udp)
        request = dataclasses.replace(request, pose_as_odometry=pose_as == "odometry", start=start)
        mission = load_mission(mission_name, obstacles=obstacles, mobility=mobility)
        profile = load_profile(profile_name)
        for line in dict.fromkeys(mission.check_against(profile)):
            click.echo(f"warning: {line}", err=True)
        sources = (mission_name, profile_name)
        return _fly(request, mission, profile, sources, out, yes=yes, as_json=as_json)

    from rollocli.cli.main import run_guarded  # noqa: PLC0415  (no cycle when imported first)

    code = run_guarded(body)
    sys.exit(code or 0)


def _request(
    url: str,
    autopilot: Literal["auto", "px4", "ardupilot"],
    timeout_s: float,
    signing_key: Path | None,
    dry_run: bool,
    params: tuple[str, ...],
    pose_udp: str | None,
) -> FlightRequest:
    """Validate the options (one-line errors, exit 2) before anything is opened."""
    from rollocli.link import load_signing_key  # noqa: PLC0415
    from rollocli.link.flight import FlightRequest  # noqa: PLC0415

    return FlightRequest(
        url=url,
        autopilot=autopilot,
        timeout_s=timeout_s,
        signing_key=None if signing_key is None else load_signing_key(signing_key),
        dry_run=dry_run,
        params=tuple(_parse_param(text) for text in params),
        pose_address=None if pose_udp is None else _address(pose_udp),
    )


def _fly(
    request: FlightRequest,
    mission: Mission,
    profile: Profile,
    sources: tuple[str, str],
    out: Path,
    *,
    yes: bool,
    as_json: bool,
) -> int:
    from rollocli.config import resolve  # noqa: PLC0415
    from rollocli.link import PreflightRefusedError  # noqa: PLC0415
    from rollocli.link.flight import fly_mission  # noqa: PLC0415
    from rollocli.recording import Recorder  # noqa: PLC0415

    mission_name, profile_name = sources

    def open_recorder() -> Recorder:
        out.parent.mkdir(parents=True, exist_ok=True)
        return Recorder(
            out,
            command=shlex.join(["rollo", *sys.argv[1:]]),
            profile_name=profile.name,
            mission_name=mission.name,
            profile_yaml=resolve(profile_name, "profiles").read_text(encoding="utf-8"),
            mission_yaml=resolve(mission_name, "missions").read_text(encoding="utf-8"),
        )

    def run_autonomy(
        session: FlightSession, recorder: Recorder, supervisor: Supervisor, flight: Profile
    ) -> str:
        """Run the autonomy — the pipeline ``rollo sim`` runs — on the flight session, with the
        flight's profile (the autopilot's measured hover throttle)."""
        from rollocli.autonomy import run_mission  # noqa: PLC0415

        del supervisor  # the session applies it to every set-point; the runner needs only `active`
        return run_mission(session, mission, flight, recorder).value

    reports: list[PreflightReport] = []

    def on_report(report: PreflightReport) -> None:
        reports.append(report)
        if not as_json:
            click.echo(report.text())

    try:
        result = fly_mission(
            request,
            mission,
            profile,
            open_recorder=open_recorder,
            run_autonomy=run_autonomy,
            on_report=on_report,
            confirm=(lambda _mode: None) if yes else _confirm,
            notify=lambda text: click.echo(f"  {text}", err=True),
        )
    except PreflightRefusedError:
        if as_json and reports:
            # A script needs the report exactly when arming was refused.
            doc = {"preflight": reports[0].to_dict(), "outcome": "preflight_refused", "log": None}
            click.echo(json.dumps(doc))
        raise
    if result.warning:
        click.echo(f"warning: {result.warning}", err=True)
    if as_json:
        click.echo(json.dumps(result.to_dict()))
    else:
        click.echo(f"autonomy: {result.autonomy}")
        for t, phase, text in result.history:
            click.echo(f"  {t:9.2f} s  {phase:10s} {text}")
        click.echo(f"outcome: {result.outcome} (exit {result.exit_code})")
        click.echo(f"log: {result.log}")
    return result.exit_code


def _address(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        msg = f"--pose-udp expects HOST:PORT, got {text!r}"
        raise UsageError(msg)
    return host, int(port)


def _parse_param(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = float("nan")
    if not sep or not name.strip() or math.isnan(number):
        msg = f"--param expects NAME=NUMBER, got {text!r}"
        raise UsageError(msg)
    return name.strip().upper(), number


def _confirm(mode: str) -> None:
    if not sys.stdin.isatty():
        msg = "refusing to arm: no terminal to ask on (pass --yes to arm without asking)"
        raise UsageError(msg)
    if not click.confirm(f"Arm and fly in {mode}?", default=False, err=True):
        msg = "not armed: the operator declined"
        raise LinkError(msg)
