"""Seeded generators of hostile inputs, shared by ``tests/fuzz`` and ``bench/fuzz.py``.

Every generator takes a :class:`random.Random`, so a run is reproducible from its seed. Configs
start from the bundled missions and profiles and are mutated the way a user (or a bad script)
breaks them: a value of the wrong kind or size, a key removed or added, a list multiplied, then
text-level damage (a BOM, a Latin-1 byte, a duplicate key, deep nesting, a huge integer, a cut).
Logs start from the shared real logs and are cut, byte-flipped and renamed.

``check_*`` run one input through rollo's own entry points and return what happened; they raise
``AssertionError`` (with the input) when rollo broke its promise: any exception other than
rollo's one error root, or a report that is wrong about being partial.
"""

from __future__ import annotations

import copy
import math
import random
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from rollocli.config import bounds
from rollocli.config.loader import bundled_dir
from rollocli.errors import RolloError

__all__ = [
    "LOG_FILES",
    "Outcome",
    "check_log",
    "check_mission",
    "check_profile",
    "check_sweep",
    "cut_points",
    "dataflash_boundaries",
    "log_mutation",
    "mission_text",
    "profile_text",
    "sweep_text",
]

#: Shared logs the fuzz mutates (the small ones: each read is well under a second).
LOG_FILES = (
    "px4/auterion_esc_status_log.ulg",
    "px4/sample_log_small.ulg",
    "ardupilot/ardusub_log_tools_small.BIN",
    "ardupilot/pymavlink_test.BIN",
    "tlog/ardusub_log_tools_small.tlog",
)

_HOSTILE: list[Any] = [
    0,
    -1,
    -0.0,
    1,
    2,
    7,
    0.5,
    3.0,
    1e-300,
    1e5,
    2000.0,
    1e308,
    -1e308,
    math.nan,
    math.inf,
    -math.inf,
    2**63,
    10**30,
    True,
    None,
    "",
    "x",
    "3e-1",
    "é",
    [],
    [1],
    [1, 2, 3],
    [0.0, 0.0],
    {},
    {"a": 1},
]

_TEXT_DAMAGE = (
    "bom16",
    "latin1",
    "duplicate",
    "nesting",
    "bigint",
    "cut",
    "tab",
    "nul",
    "float12",
    "anchor",
)


@dataclass
class Outcome:
    """What one input did: ``ok`` (accepted), ``error`` (one RolloError), and the time taken."""

    kind: str
    message: str
    seconds: float


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out: list[tuple[Any, ...]] = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((*prefix, k))
            out.extend(_paths(v, (*prefix, k)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((*prefix, i))
            out.extend(_paths(v, (*prefix, i)))
    return out


def _parent(data: Any, path: tuple[Any, ...]) -> Any:
    for key in path[:-1]:
        data = data[key]
    return data


def _mutate_structure(rng: random.Random, data: dict[str, Any]) -> dict[str, Any]:
    data = copy.deepcopy(data)
    for _ in range(rng.choice((1, 1, 2, 3))):
        paths = _paths(data)
        if not paths:
            break
        numbers = [
            p
            for p in paths
            if isinstance(_parent(data, p)[p[-1]], int | float)
            and not isinstance(_parent(data, p)[p[-1]], bool)
        ]
        if numbers and rng.random() < 0.5:
            # A plausible edit: a number scaled, so that more inputs get past validation and
            # reach the planner with odd but legal values.
            path = rng.choice(numbers)
            parent = _parent(data, path)
            value = parent[path[-1]] * rng.choice((0.0, 0.1, 0.5, 0.9, 1.1, 2.0, 10.0, -1.0))
            parent[path[-1]] = int(value) if isinstance(parent[path[-1]], int) else value
            continue
        path = rng.choice(paths)
        parent = _parent(data, path)
        key = path[-1]
        op = rng.random()
        if op < 0.55:
            parent[key] = copy.deepcopy(rng.choice(_HOSTILE))
        elif op < 0.7 and isinstance(parent, dict):
            del parent[key]
        elif op < 0.8 and isinstance(parent, dict):
            parent[rng.choice(("extra", "x_m", "Height_m", "count"))] = rng.choice(_HOSTILE)
        elif op < 0.9 and isinstance(parent[key], list) and parent[key]:
            parent[key] = parent[key] * rng.choice((2, 50, 1500))
        else:
            value = parent[key]
            if isinstance(value, int | float) and not isinstance(value, bool):
                parent[key] = value * rng.choice((-1, 10, 1000, 1e6, 1e300))
            else:
                parent[key] = rng.choice(_HOSTILE)
    return data


def _damage_text(rng: random.Random, text: str) -> bytes:
    kind = rng.choice(_TEXT_DAMAGE)
    if kind == "bom16":
        return b"\xff\xfe" + text.encode("utf-16-le")
    if kind == "latin1":
        return text.encode() + b"# caf\xe9\n"
    if kind == "duplicate":
        lines = text.splitlines()
        top = [ln for ln in lines if ln and not ln.startswith((" ", "#", "-"))]
        return (text + "\n" + rng.choice(top) + "\n").encode() if top else text.encode()
    if kind == "nesting":
        depth = rng.choice((10, 70, 3000))
        return (text + f"\nextra: {'[' * depth}{']' * depth}\n").encode()
    if kind == "bigint":
        return (text + f"\nextra: 1{'0' * rng.choice((30, 400, 5000))}\n").encode()
    if kind == "cut":
        raw = text.encode()
        return raw[: rng.randrange(len(raw) + 1)]
    if kind == "tab":
        return text.replace("  ", "\t", 1).encode()
    if kind == "nul":
        raw = text.encode()
        i = rng.randrange(len(raw) + 1)
        return raw[:i] + b"\x00" + raw[i:]
    if kind == "float12":
        return text.replace(".0", "e0", 3).encode()
    return (text + "\na: &a [1, 2]\nb: [*a, *a, *a]\n").encode()


def _base(kind: str, rng: random.Random) -> dict[str, Any]:
    files = sorted(bundled_dir(kind).glob("*.yaml"))
    loaded = yaml.safe_load(rng.choice(files).read_text(encoding="utf-8"))
    assert isinstance(loaded, dict)
    return loaded


def mission_text(rng: random.Random) -> bytes:
    """A mutated bundled mission as file bytes."""
    data = _mutate_structure(rng, _base("missions", rng))
    text = yaml.safe_dump(data, allow_unicode=True, sort_keys=False)
    return _damage_text(rng, text) if rng.random() < 0.35 else text.encode()


def profile_text(rng: random.Random) -> bytes:
    """A mutated bundled profile as file bytes."""
    data = _mutate_structure(rng, _base("profiles", rng))
    text = yaml.safe_dump(data, allow_unicode=True, sort_keys=False)
    return _damage_text(rng, text) if rng.random() < 0.25 else text.encode()


def sweep_text(rng: random.Random) -> bytes:
    """A mutated example sweep (examples/sweeps) as file bytes."""
    files = sorted((bundled_dir("examples/sweeps")).glob("*.yaml"))
    loaded = yaml.safe_load(rng.choice(files).read_text(encoding="utf-8"))
    assert isinstance(loaded, dict)
    data = _mutate_structure(rng, loaded)
    text = yaml.safe_dump(data, allow_unicode=True, sort_keys=False)
    return _damage_text(rng, text) if rng.random() < 0.25 else text.encode()


def _timed(func: Callable[[], str]) -> Outcome:
    start = time.perf_counter()
    try:
        message = func()
    except RolloError as error:
        text = str(error)
        assert "\n" not in text, f"a multi-line error: {text!r}"
        assert text, "an empty error"
        return Outcome("error", text, time.perf_counter() - start)
    return Outcome("ok", message, time.perf_counter() - start)


def check_mission(path: Path, *, plan: bool = True) -> Outcome:
    """Load a mission, check it against the Rollocopter, and plan it when the world is small."""
    from rollocli.autonomy.estimate import estimate_mission  # noqa: PLC0415
    from rollocli.config import load_mission, load_profile  # noqa: PLC0415

    def run() -> str:
        mission = load_mission(path)
        profile = load_profile()
        mission.check_against(profile)
        world = mission.world
        small = bounds.map_voxels(world.x_m, world.y_m, world.height_m) < 500_000
        if plan and small and len(mission.waypoints()) <= 20:
            estimate = estimate_mission(mission, profile)
            assert math.isfinite(estimate.energy_j), estimate
        return mission.name

    return _timed(run)


def check_sweep(path: Path) -> Outcome:
    """Load a sweep file and expand it into its runs (nothing is run)."""
    from rollocli.sweep.spec import expand, load_sweep  # noqa: PLC0415

    def run() -> str:
        sweep = load_sweep(path)
        runs = expand(sweep)
        assert len(runs) <= bounds.MAX_SWEEP_RUNS
        return f"{sweep.name}: {len(runs)} runs"

    return _timed(run)


def check_profile(path: Path) -> Outcome:
    """Load a profile and plan the open floor with it (the profile's numbers in use)."""
    from rollocli.autonomy.estimate import estimate_mission  # noqa: PLC0415
    from rollocli.config import load_mission, load_profile  # noqa: PLC0415
    from rollocli.timing import Scheduler  # noqa: PLC0415

    def run() -> str:
        profile = load_profile(path)
        scheduler = Scheduler(profile.rates.physics_hz)
        s = profile.sensors
        for name, rate in (
            ("imu", s.imu.rate_hz),
            ("estimator", s.estimator.rate_hz),
            ("down", s.height_down.rate_hz),
            ("up", s.height_up.rate_hz),
            ("wheels", s.wheel_encoder_rate_hz),
            ("lidar", s.lidar.rate_hz),
            ("controller", profile.rates.controller_hz),
            ("autopilot", profile.rates.autopilot_hz),
            ("map", 10.0),
            ("global", 2.0),
            ("record_map", 1.0),
        ):
            # A validated profile's every rate divides the physics rate: this must not raise.
            scheduler.add(name, rate, lambda t: None)
        mission = load_mission("open_floor")
        try:
            mission.check_against(profile)
        except RolloError:
            return profile.name  # the vehicle does not fit this world: a clean refusal
        estimate_mission(mission, profile)
        return profile.name

    return _timed(run)


# ------------------------------------------------------------------------------------------ logs


def dataflash_boundaries(data: bytes) -> set[int]:
    """Offsets at which a DataFlash log's messages end, by walking its FMT-declared lengths."""
    lengths = {0x80: 89}
    ends = {0}
    ofs = 0
    while ofs + 3 <= len(data) and data[ofs] == 0xA3 and data[ofs + 1] == 0x95:
        kind = data[ofs + 2]
        if kind not in lengths:
            break
        if kind == 0x80 and ofs + 5 <= len(data):
            lengths[data[ofs + 3]] = data[ofs + 4]
        ofs += lengths[kind]
        if ofs <= len(data):
            ends.add(ofs)
    return ends


def cut_points(rng: random.Random, size: int, count: int) -> list[int]:
    """Offsets to cut a file at: the first bytes, seeded random ones, and the last bytes."""
    fixed = [0, 1, 7, 8, 15, 16, 17, 30, 64, size - 1, size - 2, size // 2]
    picks = [rng.randrange(1, size) for _ in range(max(0, count - len(fixed)))]
    return sorted({p for p in fixed + picks if 0 <= p < size})


def log_mutation(rng: random.Random, data: bytes) -> tuple[str, bytes]:
    """One mutation of a log: a cut, byte flips, a zeroed block or inserted junk."""
    op = rng.random()
    if op < 0.45:
        cut = rng.randrange(0, len(data))
        return f"cut@{cut}", data[:cut]
    raw = bytearray(data)
    if op < 0.75:
        n = rng.choice((1, 5, 200))
        for _ in range(n):
            raw[rng.randrange(len(raw))] ^= 1 << rng.randrange(8)
        return f"flip×{n}", bytes(raw)
    if op < 0.9:
        start = rng.randrange(len(raw))
        length = rng.choice((16, 1000, 20_000))
        raw[start : start + length] = bytes(len(raw[start : start + length]))
        return f"zero@{start}+{length}", bytes(raw)
    start = rng.randrange(len(raw))
    junk = bytes(rng.randrange(256) for _ in range(rng.choice((1, 13, 300))))
    return f"junk@{start}+{len(junk)}", bytes(raw[:start]) + junk + bytes(raw[start:])


def _is_boundary(fmt: str, data: bytes, cut: int) -> bool:
    """Whether a cut falls exactly between two records (such a log cannot be told partial)."""
    from rollocli.logs.ardupilot import scan_tlog  # noqa: PLC0415

    piece = data[:cut]
    if fmt == "ulog":
        ofs = 16
        while ofs + 3 <= len(piece):
            ofs += 3 + int.from_bytes(piece[ofs : ofs + 2], "little")
        return ofs == len(piece)
    if fmt == "tlog":
        frames = scan_tlog(piece)
        return not frames.truncated and frames.skipped_bytes == 0
    if fmt == "dataflash":
        return cut in dataflash_boundaries(data)
    return False


def check_log(path: Path, original: bytes, mutation: str) -> Outcome:
    """Read and analyse a mutated log; a cut that is not on a record boundary must be partial."""
    from rollocli.analysis import analyse  # noqa: PLC0415
    from rollocli.logs import detect_format, read_log  # noqa: PLC0415

    def run() -> str:
        data = read_log(path)
        report = analyse(data, mass_kg=4.2, drone_power_w=650.0, drone_power_source="fuzz")
        assert report.partial == data.partial
        if mutation.startswith("cut@"):
            cut = int(mutation.removeprefix("cut@"))
            fmt = detect_format(path, str(path))
            if not data.partial:
                assert _is_boundary(fmt, original, cut), (
                    f"{path.name} cut at {cut} of {len(original)} read as complete"
                )
        return f"partial={data.partial}"

    return _timed(run)
