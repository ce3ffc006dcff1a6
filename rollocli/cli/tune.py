"""``rollo tune``: the paper's controller step-response experiments and their metrics."""

from __future__ import annotations

import json
import math
import shlex
import sys
from pathlib import Path

import click

from rollocli.cli.main import run_guarded
from rollocli.cli.options import FINITE, FOLDER, json_option, profile_option, seed_option
from rollocli.config import load_profile, resolve
from rollocli.errors import UsageError
from rollocli.tune.experiments import AXES, StepResult, axis_spec, run_step

__all__ = ["tune"]

_LABELS = {
    "pitch": ("Pitch step, axle pinned (stand test)", "pitch [deg]", True),
    "velocity": ("Forward-velocity step while rolling", "velocity [m/s]", False),
    "yaw": ("Yaw step while rolling", "yaw [deg]", True),
    "altitude": ("Altitude step while flying", "z [m]", False),
}


@click.group()
def tune() -> None:
    """Tune the controllers: the paper's step-response experiments."""


def _plot(result: StepResult, out_dir: Path) -> Path:
    from rollocli.plotting.step import plot_step  # noqa: PLC0415  (matplotlib only here)

    title, unit, degrees = _LABELS[result.axis]
    scale = 57.29577951308232 if degrees else 1.0
    metrics = result.metrics.as_dict()
    if degrees and metrics["steady_state_error"] is not None:
        metrics["steady_state_error"] = metrics["steady_state_error"] * scale
    return plot_step(
        out_dir / f"step_{result.axis}.png",
        title,
        result.t_s,
        result.setpoint * scale,
        result.response * scale,
        unit,
        metrics,
    )


def _line(result: StepResult) -> str:
    m = result.metrics
    unit = result.unit
    scale, shown = (57.29577951308232, "deg") if unit == "rad" else (1.0, unit)

    def fmt(v: float, suffix: str) -> str:
        return "—" if math.isnan(v) else f"{v:.3g}{suffix}"

    return (
        f"{result.axis:9s} rise {fmt(m.rise_time_s, ' s'):>8s}  overshoot "
        f"{fmt(m.overshoot_pct, ' %'):>7s}  settling {fmt(m.settling_time_s, ' s'):>8s}  "
        f"steady-state error {fmt(m.steady_state_error * scale, ' ' + shown)}"
    )


@tune.command("step-response")
@click.argument("log", required=False, type=click.Path(dir_okay=False, path_type=Path))
@profile_option
@click.option(
    "--axis",
    type=click.Choice([*AXES, "all"]),
    default="all",
    show_default=True,
    help="Which experiment to run.",
)
@click.option(
    "--amplitude",
    type=FINITE,
    default=None,
    metavar="A",
    help="Step size: pitch and yaw in degrees, velocity in m/s, altitude in m (one axis only).",
)
@click.option(
    "--out",
    "out_dir",
    type=FOLDER,
    default=Path("runs/tune"),
    show_default=True,
    help="Folder for the PNGs (step_<axis>.png) and the runs' MCAP (step_<axis>.mcap).",
)
@seed_option
@json_option
def step_response(
    log: Path | None,
    profile_name: str,
    axis: str,
    amplitude: float | None,
    out_dir: Path,
    seed: int,
    as_json: bool,
) -> None:
    """Run the paper's step experiments in the plant, or measure the steps in a recorded LOG.

    Per axis: rise time (10–90 %), overshoot, settling time (2 %) and steady-state error, one PNG
    per axis (set-point and response) and the run's MCAP.

    \b
    Examples:
      rollo tune step-response --axis all --out runs/tune
      rollo tune step-response --axis yaw --amplitude 90 --json
      rollo tune step-response runs/tune/step_velocity.mcap
    """

    def body() -> None:
        if log is not None:
            results = _from_log(log, axis)
        else:
            results = _run(profile_name, axis, amplitude, out_dir, seed)
        out_dir.mkdir(parents=True, exist_ok=True)
        pictures = {name: str(_plot(r, out_dir)) for name, r in results.items()}
        if as_json:
            doc = {
                "axes": {name: r.metrics.as_dict() for name, r in results.items()},
                "plots": pictures,
                "logs": {
                    name: (None if r.record_path is None else str(r.record_path))
                    for name, r in results.items()
                },
            }
            click.echo(json.dumps(doc, indent=2))
            return
        for r in results.values():
            click.echo(_line(r))
        click.echo(f"plots and logs in {out_dir}/")

    run_guarded(body)


def _run(
    profile_name: str,
    axis: str,
    amplitude: float | None,
    out_dir: Path,
    seed: int,
) -> dict[str, StepResult]:
    axes = list(AXES) if axis == "all" else [axis]
    if amplitude is not None and len(axes) > 1:
        msg = "--amplitude needs one --axis (its unit depends on the axis)"
        raise UsageError(msg)
    profile = load_profile(profile_name)
    profile_yaml = resolve(profile_name, "profiles").read_text(encoding="utf-8")
    if not profile.has_wheels:
        axes = [a for a in axes if a == "altitude"]
        if not axes:
            msg = f"profile {profile.name!r} has no wheels: only --axis altitude applies"
            raise UsageError(msg)
    command = shlex.join(["rollo", *sys.argv[1:]])
    out_dir.mkdir(parents=True, exist_ok=True)
    results: dict[str, StepResult] = {}
    for name in axes:
        spec = axis_spec(name)
        label = f"{name:9s}"
        with click.progressbar(
            length=int(spec.duration_s),
            label=label,
            file=sys.stderr,
            show_eta=False,
        ) as bar:
            last = [0.0]

            def progress(t_s: float, bar: object = bar, last: list[float] = last) -> None:
                done = int(t_s) - int(last[0])
                if done > 0:
                    bar.update(done)  # type: ignore[attr-defined]
                last[0] = t_s

            results[name] = run_step(
                profile,
                name,
                amplitude,
                seed=seed,
                record_path=out_dir / f"step_{name}.mcap",
                progress=progress,
                command=command,
                profile_yaml=profile_yaml,
            )
    return results


def _from_log(log: Path, axis: str) -> dict[str, StepResult]:
    from rollocli.tune.fromlog import steps_from_log  # noqa: PLC0415

    if not log.is_file():
        raise UsageError(f"{log}: no such file")
    found = steps_from_log(log)
    if axis != "all":
        found = {k: v for k, v in found.items() if k == axis}
    if not found:
        raise UsageError(
            f"{log}: no set-point step found" + ("" if axis == "all" else f" for {axis}")
        )
    return found
