"""``rollo fly`` end to end on the real PX4 / ArduCopter SITL firmware, rollo's plant as physics.

For each autopilot whose SITL build you give (this project holds no copy of either autopilot and
no recipe that builds one; see the README, "Real firmware in the loop"):

1. ``rollo sitl test_course --physics-for px4|ardupilot`` serves the wheeled pybullet plant as the
   firmware's simulator (PX4: simulator MAVLink on TCP 4560; ArduPilot: JSON on UDP 9002);
2. the firmware starts (PX4 ``PX4_SIM_MODEL=none_iris``; ArduCopter ``--model JSON``);
3. the EKF origin is set to the bridge's home, so the autopilot's local frame is the mission's
   world (``rollo fly``'s pre-flight compares the position with the mission's start);
4. ``rollo fly test_course --connect …`` flies the course with the obstacles: roll, hop the
   three obstacles, land, reach the goal;
5. ``rollo analyse`` of the MCAP and of the autopilot's own log (ULog / DataFlash) is put beside
   ``rollo sim`` of the same mission, per mode (rolling, flying): time, energy and J/m, each
   within 15 % or not. The firmware logs carry rollo's energy because the bridges pass the
   plant's battery in (PX4: ``BATTERY_STATUS`` to a MAVLink port, battery simulator off;
   ArduPilot: rollo's Lua battery script, ``BATT_MONITOR 29``).

Paths: ``--px4 DIR`` or ``ROLLO_PX4_SITL`` (PX4's build directory, ``…/build/px4_sitl_default``);
``--ardupilot FILE`` or ``ROLLO_ARDUPILOT_SITL`` (``…/build/sitl/bin/arducopter``). With neither,
it says in one line what is missing and exits 2.

Run: ``python bench/firmware_in_loop.py [--only px4|ardupilot]``; the firmware runs under
``nice -n 10`` (real time: the course takes 1–2 min per autopilot, plus the firmware's boot and
GPS lock). Both interfaces are lockstep, so a loaded host slows the run down rather than
changing it.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import yaml  # noqa: E402

from rollocli.config import load_mission, load_profile  # noqa: E402
from rollocli.config.loader import load_yaml_mapping  # noqa: E402
from rollocli.hil import LAYOUTS, Home  # noqa: E402
from rollocli.hil.ardupilot import write_battery_script  # noqa: E402
from rollocli.hil.motors import ArduPilotThrust  # noqa: E402
from rollocli.plant.autopilot import ardupilot_params  # noqa: E402

MISSION = "test_course"
TARGET = 0.15
#: The modes the issue's criterion compares (transitions are reported, not judged).
MODES = ("rolling", "flying")
#: Where rollo fly connects: PX4's offboard MAVLink instance; ArduPilot's SERIAL0 (TCP 5760).
CONNECT = {"px4": "udpin:127.0.0.1:14540", "ardupilot": "tcp:127.0.0.1:5760"}
#: rollo fly --param for each autopilot (see the README's table: why each one).
FLY_PARAMS = {
    "px4": [
        "COM_OBL_RC_ACT=4",  # offboard lost: land
        # The pre-flight's advice: > 0. rollo itself sets COM_DISARM_LAND/PRFLT -1 only while
        # rolling (link/safety.py) and restores these; a -1 here would be the "user's" value
        # put back in the air, leaving PX4 armed on the ground after a landing rollo did not
        # finish. 2 s is PX4's default; COM_DISARM_PRFLT keeps PX4's (any value is fine).
        "COM_DISARM_LAND=2",
        "COM_RC_IN_MODE=4",  # no RC transmitter in SITL
        "NAV_RCL_ACT=0",
        "NAV_DLL_ACT=0",
        "THR_MDL_FAC=0",  # the bridge's thrust curve (Px4Thrust default)
        # On the ground the wheels hold the roll: PX4's roll-rate integrator winds up against
        # them (0.2 of 0.3 seen) and eats the motor range the yaw needs for turns on the spot.
        "MC_RR_INT_LIM=0.05",
        # An external BATTERY_STATUS never fills battery_status.time_remaining_s (0 s left), so
        # the remaining-flight-time failsafe would RTL at once; the charge-level ones stay.
        "COM_FLTT_LOW_ACT=1",
    ],
    # + ardupilot_params(profile) (rollocli/plant/autopilot.py): ArduCopter's yaw and roll
    # loops made the sim's rolling law (README: why; --param ATC_…=default runs without them).
    "ardupilot": ["GUID_OPTIONS=8", "FS_GCS_ENABLE=5", "MAV_GCS_SYSID=245"],
}
#: PX4 parameters that must be set before boot (``PX4_PARAM_<NAME>`` environment variables).
PX4_BOOT_PARAMS = {"SIM_BAT_ENABLE": "0"}  # the bridge's BATTERY_STATUS is the only pack


def _px4_geometry_params() -> list[str]:
    """CA_ROTORn_PX/PY/KM of the profile's rotors in PX4's motor order (FRD, KM sign = spin)."""
    profile = load_profile()
    layout = LAYOUTS["px4"]
    rotors = layout.rotor_of_motor(profile.rotor_positions_m)
    km = profile.rotors.drag_torque_per_thrust_m
    out = []
    for motor, rotor in enumerate(rotors):
        x, y, _ = profile.rotor_positions_m[rotor]
        out += [
            f"CA_ROTOR{motor}_PX={x:.4f}",
            f"CA_ROTOR{motor}_PY={-y:.4f}",
            f"CA_ROTOR{motor}_KM={km * layout.spins[motor]:.4f}",
        ]
    return out


def _ardupilot_defaults(home: Home) -> str:
    """The parameter file ArduCopter starts with (``--defaults``)."""
    profile = load_profile()
    s = profile.sensors
    curve = ArduPilotThrust()
    lines = {
        "FRAME_CLASS": 1,  # quad
        "FRAME_TYPE": 1,  # X (AP_MotorsMatrix MOTOR_FRAME_TYPE_X)
        "MOT_PWM_MIN": curve.pwm_min,
        "MOT_PWM_MAX": curve.pwm_max,
        "MOT_SPIN_MIN": curve.spin_min,
        "MOT_SPIN_MAX": curve.spin_max,
        "MOT_THST_EXPO": curve.thst_expo,
        "MOT_BAT_VOLT_MAX": 0,  # the plant's motors have no voltage sag to compensate
        "MOT_THST_HOVER": round(profile.hover_throttle, 3),
        "SERVO1_FUNCTION": 33,
        "SERVO2_FUNCTION": 34,
        "SERVO3_FUNCTION": 35,
        "SERVO4_FUNCTION": 36,
        "RNGFND1_TYPE": 100,  # SITL: JSON rng_1
        "RNGFND1_ORIENT": 25,  # down
        "RNGFND1_MIN": s.height_down.min_range_m,
        "RNGFND1_MAX": s.height_down.max_range_m,
        "RNGFND2_TYPE": 100,  # rng_2
        "RNGFND2_ORIENT": 24,  # up
        "RNGFND2_MIN": s.height_up.min_range_m,
        "RNGFND2_MAX": s.height_up.max_range_m,
        "SIM_GPS1_LCKTIME": 30,  # lock late, so the EKF origin can be set first
        "FS_THR_ENABLE": 0,  # no RC transmitter
        "GUID_OPTIONS": 8,
        "FS_GCS_ENABLE": 5,
        "SCR_ENABLE": 1,  # rollo's battery script (rollocli/hil/ardupilot.py)
        "BATT_MONITOR": 29,  # scripting backend: the plant's pack
        "BATT_CAPACITY": round(profile.battery.capacity_ah * 1000.0),
        "LOG_DISARMED": 1,  # the log starts before arming, so its ARM event is in it
    }
    del home
    return "".join(f"{k} {v:g}\n" for k, v in lines.items())


def _sim_profile(autopilot: str, tmp: Path) -> list[str]:
    """``rollo sim --profile`` for the sim an autopilot's run is judged against.

    ArduCopter's mixer raises the collective for yaw headroom where rollo's emulated autopilot
    keeps it (README, "Real firmware in the loop"): a user who flies ArduCopter says so in the
    profile (``autopilot: {emulate: ardupilot}``) and ``rollo sim`` then predicts what it
    draws. PX4 keeps the collective, as the default does.
    """
    if autopilot != "ardupilot":
        return []
    data = dict(load_yaml_mapping(ROOT / "profiles" / "rollocopter.yaml", "rollocopter"))
    data["autopilot"] = {**data.get("autopilot", {}), "emulate": "ardupilot"}
    path = tmp / "rollocopter-ardupilot.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return ["--profile", str(path)]


@contextlib.contextmanager
def _process(args: list[str], log: Path, **kw: Any) -> Iterator[subprocess.Popen[bytes]]:
    with log.open("wb") as out:
        proc = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT, **kw)
        try:
            yield proc
        finally:
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()


def _rollo(*args: str, timeout_s: float) -> tuple[int, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run = subprocess.run(
        [sys.executable, "-m", "rollocli", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=timeout_s,
        check=False,
    )
    return run.returncode, run.stdout if run.returncode == 0 else run.stdout + run.stderr


def analyse(log: Path) -> dict[str, Any]:
    code, out = _rollo("analyse", str(log), "--json", timeout_s=120)
    if code != 0:
        return {"error": out.strip().splitlines()[-1] if out.strip() else f"exit {code}"}
    doc: dict[str, Any] = json.loads(out)
    per_mode = {k: v for k, v in doc["per_mode"].items() if v}
    per_mode["total"] = {"time_s": doc.get("duration_s"), "energy_j": doc.get("energy_j")}
    return per_mode


def _plant_energy_j(bridge_log: Path) -> float | None:
    """The plant's own energy at the bridge's last status line (``energy=… kJ``), the truth."""
    found = re.findall(r"energy=([0-9.]+) kJ", bridge_log.read_text(encoding="utf-8"))
    return 1000.0 * float(found[-1]) if found else None


def _firmware(
    autopilot: str, path: Path, work: Path, home: Home
) -> tuple[list[str], dict[str, str]]:
    env = dict(os.environ)
    nice = ["nice", "-n", "10"]
    if autopilot == "px4":
        env["PX4_SIM_MODEL"] = "none_iris"
        env.update({f"PX4_PARAM_{k}": v for k, v in PX4_BOOT_PARAMS.items()})
        rootfs = work / "rootfs"
        rootfs.mkdir()
        return [*nice, str(path / "bin" / "px4"), "-d", str(path / "etc"), "-w", str(rootfs)], env
    params = work / "rollo.parm"
    params.write_text(_ardupilot_defaults(home), encoding="utf-8")
    write_battery_script(work)
    home_arg = f"{home.lat_deg},{home.lon_deg},{home.alt_m},0"
    return [
        *nice,
        str(path),
        "--model",
        "JSON:127.0.0.1",
        "--speedup",
        "1",
        "-I0",
        "--home",
        home_arg,
        "--defaults",
        str(params),
    ], env


def _set_origin(autopilot: str, home: Home, deadline_s: float) -> str:
    """Make the autopilot's local frame the mission's world: its EKF origin at the bridge's home.

    ArduPilot's EKF3 takes an origin only before it has one (before its GPS checks pass) and may
    not answer while it initialises, so this asks again every second until the origin reported
    is the one asked for.
    """
    from rollocli.link import Link  # noqa: PLC0415

    last = "no answer"
    while time.monotonic() < deadline_s:
        try:
            link = Link.connect(CONNECT[autopilot], autopilot=autopilot, timeout_s=10.0)  # type: ignore[arg-type]
        except Exception as exc:  # the firmware may still be booting
            last = str(exc)
            time.sleep(2.0)
            continue
        try:
            while time.monotonic() < deadline_s:
                result = link.commands.set_gps_global_origin(
                    home.lat_deg, home.lon_deg, home.alt_m, timeout_s=2.0
                )
                if bool(getattr(result, "matches", result)):
                    return "EKF origin set to the bridge's home"
                time.sleep(1.0)
        finally:
            link.close()
    return f"EKF origin not confirmed ({last})"


def _logs(autopilot: str, work: Path) -> list[Path]:
    pattern = "rootfs/log/**/*.ulg" if autopilot == "px4" else "logs/*.BIN"
    return sorted(work.glob(pattern))


#: What the table compares per mode: (key in ``rollo analyse --json``, heading, scale).
QUANTITIES = (
    ("time_s", "time s", 1.0),
    ("energy_j", "energy kJ", 1000.0),
    ("energy_per_metre_j_m", "J/m", 1.0),
)


def _cell(value: float | None, base: float | None, scale: float) -> tuple[str, bool | None]:
    """``12.3 (+4 %)`` and whether it is within 15 % of the sim (None: cannot tell)."""
    if value is None:
        return "–", None
    if not base:
        return f"{value / scale:.1f}", None
    dev = (value - base) / base
    ok = abs(dev) <= TARGET
    return f"{value / scale:.1f} ({dev:+.0%}{'' if ok else '!'})", ok


def report(sim: dict[str, Any], rows: list[tuple[str, dict[str, Any]]]) -> list[str]:
    """The per-mode table (sim, then each log against it) and the 15 % verdict, as lines.

    A ``!`` marks a figure more than 15 % from the sim; ``–`` one the log cannot give (no
    current sensor: energy unknown). The verdict is met only when every figure of every mode of
    every log is known and within 15 %.
    """
    lines = []
    header = f"  {'source':16s} {'mode':8s}" + "".join(f" {h:>16s}" for _, h, _ in QUANTITIES)
    lines.append(header)
    failed: list[str] = []
    for name, per_mode in [("rollo sim", sim), *rows]:
        if "error" in per_mode:
            lines.append(f"  {name:16s} {per_mode['error']}")
            failed.append(f"{name}: {per_mode['error']}")
            continue
        for mode in MODES:
            v = per_mode.get(mode, {})
            ref = sim.get(mode, {})
            cells: list[str] = []
            off: list[str] = []
            unknown: list[str] = []
            for key, heading, scale in QUANTITIES:
                text, ok = _cell(v.get(key), None if name == "rollo sim" else ref.get(key), scale)
                cells.append(f" {text:>16s}")
                if name != "rollo sim" and ok is not True:
                    (unknown if ok is None else off).append(heading.split()[0])
            if off:
                failed.append(f"{name} {mode} {'/'.join(off)} > 15 %")
            if unknown:
                failed.append(f"{name} {mode} {'/'.join(unknown)} unknown")
            lines.append(f"  {name:16s} {mode:8s}" + "".join(cells))
    if failed:
        lines.append("  verdict: NOT within 15 % per mode (" + "; ".join(failed) + ")")
    else:
        lines.append("  verdict: within 15 % per mode (time, energy, J/m) for every log")
    return lines


def run_one(
    autopilot: str,
    path: Path,
    sim: dict[str, Any],
    out_dir: Path,
    overrides: tuple[str, ...] = (),
) -> None:
    home = Home()
    mission = load_mission(MISSION)
    work = Path(tempfile.mkdtemp(prefix=f"rollo-{autopilot}-", dir=out_dir))
    args, env = _firmware(autopilot, path, work, home)
    bridge_log, fw_log = work / "bridge.log", work / "firmware.log"
    rollo_env = {**os.environ, "PYTHONPATH": str(ROOT)}
    bridge_cmd = [sys.executable, "-m", "rollocli", "sitl", MISSION, "--physics-for", autopilot]
    with (
        _process(bridge_cmd, bridge_log, env=rollo_env),
        _process(args, fw_log, env=env, cwd=work),
    ):
        status = _set_origin(autopilot, home, time.monotonic() + 90.0)
        print(f"{autopilot}: firmware up, {status}")
        fly = [
            "fly",
            MISSION,
            "--connect",
            CONNECT[autopilot],
            "--autopilot",
            autopilot,
            "--yes",
            "--json",
            "--out",
            str(work / "fly.mcap"),
            "--timeout",
            "30",
        ]
        params = list(FLY_PARAMS[autopilot])
        if autopilot == "px4":
            hover = f"MPC_THR_HOVER={load_profile().hover_throttle:.3f}"
            params += [*_px4_geometry_params(), hover]
        else:
            params += [f"{k}={v:g}" for k, v in ardupilot_params(load_profile()).items()]
        # --param NAME=VALUE of the bench replaces the default of the same name (tuning runs).
        names = {o.split("=", 1)[0] for o in overrides}
        params = [p for p in params if p.split("=", 1)[0] not in names] + list(overrides)
        for p in params:
            fly += ["--param", p]
        # The EKF needs its GPS lock (and ArduPilot SIM_GPS1_LCKTIME) before the pre-flight's
        # position checks pass: retry a refused pre-flight a few times.
        for _ in range(6):
            code, out = _rollo(*fly, timeout_s=mission.time_limit_s + 240.0)
            if "refused" not in out.lower():
                break
            time.sleep(10.0)
    try:
        doc = json.loads(out.strip().splitlines()[-1])
        how = f"{doc['autonomy']} (phase {doc['phase']}, reason {doc['reason']})"
    except (ValueError, IndexError, KeyError):
        how = f"rollo fly exit {code}: " + " | ".join(out.strip().splitlines()[-3:])
    print(f"{autopilot}: {how}")
    rows = [("rollo fly MCAP", analyse(work / "fly.mcap"))]
    logs = _logs(autopilot, work)
    rows.append((f"{autopilot} log", analyse(logs[-1]) if logs else {"error": "no log found"}))
    for line in report(sim, rows):
        print(line)
    truth = _plant_energy_j(bridge_log)
    totals = [
        f"{name} {v['total']['energy_j'] / 1000.0:.1f} kJ over {v['total']['time_s']:.0f} s"
        for name, v in rows
        if v.get("total", {}).get("energy_j") is not None
    ]
    if truth is not None:
        print(
            f"  energy, whole log: plant (truth, firmware boot to stop) {truth / 1000.0:.1f} kJ; "
            + "; ".join(totals)
        )
    print(f"  logs kept in {work}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--px4", type=Path, default=os.environ.get("ROLLO_PX4_SITL"))
    parser.add_argument("--ardupilot", type=Path, default=os.environ.get("ROLLO_ARDUPILOT_SITL"))
    parser.add_argument("--only", choices=["px4", "ardupilot"])
    parser.add_argument("--out", type=Path, default=Path(tempfile.gettempdir()))
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="rollo fly --param for the firmware run, replacing the bench's default of that name",
    )
    opts = parser.parse_args()
    builds = {"px4": opts.px4, "ardupilot": opts.ardupilot}
    wanted = [opts.only] if opts.only else ["px4", "ardupilot"]
    missing = []
    for name in wanted:
        path = builds[name]
        exe = None if path is None else (path / "bin" / "px4" if name == "px4" else path)
        if exe is None or not exe.is_file():
            hint = (
                "ROLLO_PX4_SITL=…/build/px4_sitl_default"
                if name == "px4"
                else ("ROLLO_ARDUPILOT_SITL=…/build/sitl/bin/arducopter")
            )
            missing.append(f"{name} ({'not given' if path is None else f'no {exe}'}; set {hint})")
    if len(missing) == len(wanted):
        print("firmware_in_loop: no SITL build to run: " + "; ".join(missing))
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        sims: dict[tuple[str, ...], dict[str, Any]] = {}
        for name in wanted:
            if any(m.startswith(name) for m in missing):
                print(f"{name}: skipped, " + next(m for m in missing if m.startswith(name)))
                continue
            profile = tuple(_sim_profile(name, Path(tmp)))
            for key in {(), profile}:
                if key not in sims:
                    sim_log = Path(tmp) / f"sim-{len(sims)}.mcap"
                    _rollo("sim", MISSION, *key, "--out", str(sim_log), "--json", timeout_s=900)
                    sims[key] = analyse(sim_log)
            if profile:
                d = sims[()]
                print(
                    f"{name}: judged against rollo sim {' '.join(profile)} (autopilot.emulate: "
                    f"{name}); with the default profile the sim gives "
                    + ", ".join(
                        f"{m} {d[m]['time_s']:.1f} s / {d[m]['energy_j'] / 1000.0:.1f} kJ"
                        for m in MODES
                        if m in d
                    )
                )
            run_one(name, builds[name], sims[profile], opts.out, tuple(opts.param))
    return 0


if __name__ == "__main__":
    sys.exit(main())
