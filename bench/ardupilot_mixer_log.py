"""Which axis makes ArduCopter raise the collective while rolling: read from its own DataFlash log.

ArduCopter's mixer (``AP_MotorsMatrix::output_armed_stabilizing``) lifts the collective above
the throttle asked (``CTUN.ThO``) to ``-rpy_low`` so that the lowest motor can give the roll,
pitch and yaw asked (``RATE.ROut/POut/YOut``), up to ``throttle_avg_max`` (``MOTB.ThrAvMx``); the
result is ``MOTB.ThrOut``. This script takes every ``RATE`` sample of a log while the vehicle is
armed, on its wheels (downward range finder within 0.3 m of its level while disarmed) and between
0.01 and 0.4 × hover thrust (zero is the armed wait before the motors run, reported apart),
re-mixes it with rollo's port of that mixer (:class:`rollocli.plant.autopilot.ArduCopterMixer`)
as logged and with one input removed at a time, and prints the mean collective of each: the
axis whose removal brings the collective back to ``ThO`` is the one that raised it. It also
prints how long the vehicle sat armed before ArduCopter output any thrust and after the last,
which ``rollo analyse`` counts as rolling.

Run: ``python bench/ardupilot_mixer_log.py LOG.BIN [LOG.BIN …]`` (e.g. the ``logs/*.BIN`` that
``bench/firmware_in_loop.py --only ardupilot`` keeps). Pure log reading: CPU seconds.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

import numpy as np
from pymavlink import mavutil

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rollocli.config import load_profile  # noqa: E402
from rollocli.plant.autopilot import ArduCopterMixer  # noqa: E402

#: As rollocli.analysis.modes: on the ground below this height, and below this share of hover.
GROUND_HEIGHT_M = 0.3
SUPPORT_SHARE = 0.4
#: Re-mixes: name → which of (roll, roll integrator, pitch, yaw, yaw integrator) to drop.
VARIANTS = {
    "as logged": (),
    "without yaw": ("yaw",),
    "without yaw I": ("yaw_i",),
    "without roll": ("roll",),
    "without roll I": ("roll_i",),
    "without pitch": ("pitch",),
    "without roll, pitch, yaw": ("roll", "pitch", "yaw"),
}


@dataclasses.dataclass
class Sample:
    """One RATE sample with the latest of the other messages."""

    t_s: float
    tho: float
    throut: float
    avg_max: float
    roll: float
    pitch: float
    yaw: float
    roll_i: float
    yaw_i: float
    height_m: float


def read(path: Path) -> tuple[list[Sample], float, float, float]:
    """Samples, MOT_THST_HOVER, seconds armed before the first thrust and after the last."""
    log: Any = mavutil.mavlink_connection(str(path))
    types = ["ARM", "CTUN", "MOTB", "RATE", "PIDR", "PIDY", "RFND", "PARM"]
    last: dict[str, Any] = {}
    samples: list[Sample] = []
    hover = float("nan")
    armed = False
    t_arm = t_first = t_last = t_disarm = None
    rest: list[float] = []
    while (msg := log.recv_match(type=types)) is not None:
        kind = msg.get_type()
        t = msg.TimeUS / 1e6
        if kind == "PARM":
            if msg.Name == "MOT_THST_HOVER":
                hover = float(msg.Value)
            continue
        if kind == "ARM":
            armed = msg.ArmState == 1
            if armed and t_arm is None:
                t_arm = t
            elif not armed and t_arm is not None and t_disarm is None:
                t_disarm = t
            continue
        if kind == "RFND" and msg.Orient != 25:  # the downward one only
            continue
        last[kind] = msg
        if kind == "RFND" and not armed:
            rest.append(float(msg.Dist))
        if kind == "CTUN" and armed and t_disarm is None and msg.ThO > 0.01:
            t_first = t if t_first is None else t_first
            t_last = t
        if kind == "RATE" and armed and all(k in last for k in types[1:-1]):
            c, m, r = last["CTUN"], last["MOTB"], msg
            samples.append(
                Sample(t, c.ThO, m.ThrOut, m.ThrAvMx, r.ROut, r.POut, r.YOut,
                       last["PIDR"].I, last["PIDY"].I, float(last["RFND"].Dist))
            )  # fmt: skip
    level = float(np.median(rest)) if rest else 0.0
    for s in samples:
        s.height_m -= level
    before = (t_first - t_arm) if t_first is not None and t_arm is not None else float("nan")
    after = (t_disarm - t_last) if t_disarm is not None and t_last is not None else float("nan")
    return samples, hover, before, after


def remix(mixer: ArduCopterMixer, s: Sample, drop: tuple[str, ...]) -> float:
    """The collective ArduCopter's mixer gives this sample with the named inputs removed.

    RATE's outputs are FRD; the port's factors are FLU, so pitch and yaw change sign.
    """
    roll = 0.0 if "roll" in drop else s.roll - (s.roll_i if "roll_i" in drop else 0.0)
    pitch = 0.0 if "pitch" in drop else s.pitch
    yaw = 0.0 if "yaw" in drop else s.yaw - (s.yaw_i if "yaw_i" in drop else 0.0)
    mixer.mix(s.tho, roll, -pitch, -yaw)
    return mixer.throttle_out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("logs", nargs="+", type=Path)
    opts = parser.parse_args()
    profile = load_profile()
    for path in opts.logs:
        samples, hover, before, after = read(path)
        mixer = ArduCopterMixer(profile)
        if np.isfinite(hover):
            mixer.hover_throttle = hover
        ground = [
            s
            for s in samples
            if s.height_m < GROUND_HEIGHT_M and 0.01 < s.tho < SUPPORT_SHARE * mixer.hover_throttle
        ]
        print(f"{path}: {len(ground)} RATE samples on the wheels (MOT_THST_HOVER {hover:.3f})")
        if not ground:
            continue
        tho = np.mean([s.tho for s in ground])
        throut = np.mean([s.throut for s in ground])
        raised = np.mean([s.throut > s.tho + 0.01 for s in ground])
        print(
            f"  logged: asked (CTUN.ThO) {tho:.3f}, collective (MOTB.ThrOut) {throut:.3f}, "
            f"raised > 0.01 in {raised:.0%} of samples; |roll I| "
            f"{np.mean([abs(s.roll_i) for s in ground]):.3f}, |yaw out| "
            f"{np.mean([abs(s.yaw) for s in ground]):.3f}"
        )
        for name, drop in VARIANTS.items():
            mean = np.mean([remix(mixer, s, drop) for s in ground])
            print(f"  re-mixed {name:26s} collective {mean:.3f} (raise {mean - tho:+.3f})")
        print(f"  armed at zero thrust: {before:.1f} s after arming, {after:.1f} s before disarm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
