"""``rollo sweep``: many ``rollo sim`` runs over seeds, missions and overrides, on Dask.

``rollo sweep FILE`` runs a sweep; ``rollo sweep report DIR`` reports a sweep folder again. The
group forwards a first argument that is not a subcommand to ``run``, so the short form reads as the
issue wrote it.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from pathlib import Path
from types import FrameType
from typing import Any

import click

from rollocli.cli.main import run_guarded
from rollocli.cli.options import FOLDER, json_option

__all__ = ["sweep"]


class _SweepGroup(click.Group):
    """``rollo sweep FILE …`` means ``rollo sweep run FILE …``."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        if args and args[0] not in self.commands and args[0] not in ("-h", "--help"):
            args = ["run", *args]
        return super().parse_args(ctx, args)


@click.group(cls=_SweepGroup)
def sweep() -> None:
    """Run a mission many times over seeds and overrides, on a Dask cluster.

    \b
    Examples:
      rollo sweep examples/sweeps/paper_seeds.yaml
      rollo sweep sweep.yaml --workers 2 --out runs/sweep1/
      rollo sweep sweep.yaml --scheduler tcp://10.0.0.5:8786
      rollo sweep sweep.yaml --resume runs/sweep1/
      rollo sweep report runs/sweep1/ --json --plot runs/sweep1/plots
    """


def _sigterm(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt


@sweep.command("run")
@click.argument("sweep_file", metavar="FILE")
@click.option(
    "--out",
    type=FOLDER,
    default=None,
    help="Output folder (default runs/sweep-<name>/).",
)
@click.option(
    "--resume",
    type=FOLDER,
    default=None,
    metavar="DIR",
    help="Finish the sweep in DIR: runs already there are not run again.",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Worker processes of the local cluster (default: one per core).",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Join a running Dask cluster (tcp://host:8786) instead of starting one.",
)
@click.option(
    "--retries",
    type=click.IntRange(min=0),
    default=3,
    show_default=True,
    help="How often a run may be on a worker that dies before it is given up (local cluster).",
)
@json_option
def run(
    sweep_file: str,
    out: Path | None,
    resume: Path | None,
    workers: int | None,
    scheduler: str | None,
    retries: int,
    as_json: bool,
) -> None:
    """Run a sweep file; results land in DIR/results/ (Parquet) as each run finishes.

    Each run is the run ``rollo sim`` makes for the same mission, profile, overrides and seed.
    Ctrl-C stops cleanly: finished runs stay, and ``--resume DIR`` runs only what is left.
    """

    def body() -> int:
        from rollocli.sweep import Store, expand, load_sweep  # noqa: PLC0415

        if out is not None and resume is not None and out != resume:
            from rollocli.errors import UsageError  # noqa: PLC0415

            msg = "give --out or --resume, not both"
            raise UsageError(msg)
        spec = load_sweep(sweep_file)
        folder = resume or out or Path("runs") / f"sweep-{spec.name}"
        store = Store(folder, resume=resume is not None)
        copy = folder / "sweep.yaml"
        if not copy.exists():
            copy.write_text(Path(spec.source).read_text(encoding="utf-8"), encoding="utf-8")
        runs = expand(spec)
        done = store.finished()
        todo = [r for r in runs if r.key not in done]
        skipped = len(runs) - len(todo)
        click.echo(
            f"sweep {spec.name}: {len(runs)} run(s) in {len({r.group for r in runs})} group(s)"
            + (f", {skipped} already finished" if skipped else "")
            + f"; results in {folder}/results",
            err=True,
        )
        signal.signal(signal.SIGTERM, _sigterm)
        interrupted = False
        if todo:
            index = {r.key: i for i, r in enumerate(runs)}
            interrupted = _execute(todo, index, store, folder, workers, scheduler, retries)
        rows = store.read().to_pylist()
        keys = {r.key for r in runs}
        _report_out([r for r in rows if r["key"] in keys], as_json=as_json, plot=None)
        if interrupted:
            click.echo(
                f"interrupted: {len(store.finished() & keys)} of {len(runs)} run(s) done; "
                f"finish with: rollo sweep {sweep_file} --resume {folder}",
                err=True,
            )
            return 130
        return 0

    code = run_guarded(body)
    sys.exit(code or 0)


def _execute(
    todo: list[Any],
    index: dict[str, int],
    store: Any,
    folder: Path,
    workers: int | None,
    scheduler: str | None,
    retries: int,
) -> bool:
    """Run ``todo`` on the engine, writing each row as it comes; True when interrupted.

    Progress is one line per finished run on stderr (runs done, failures, estimated time left), so
    it reads the same in a terminal and in a batch job's log.
    """
    from rollocli.sweep import Engine, execute, row  # noqa: PLC0415

    by_key = {r.key: r for r in todo}
    failed = 0
    out_dir = str(folder.resolve())
    with Engine(workers=workers, scheduler=scheduler, allowed_failures=retries) as engine:
        click.echo(f"dask: {engine.n_workers} worker(s) at {engine.address}", err=True)
        start = time.monotonic()
        results = engine.map(execute, [(r.key, (r, out_dir)) for r in todo])
        try:
            for done, finished in enumerate(results, start=1):
                spec = by_key[finished.key]
                result = finished.result
                if result is None:
                    status = "lost" if finished.lost else "failed"
                    result = {"key": spec.key, "status": status, "error": finished.error}
                record = row(
                    spec,
                    result,
                    run_index=index[spec.key],
                    worker_deaths=finished.worker_deaths,
                    finished_unix_s=time.time(),
                )
                store.write(record)
                failed += record["status"] != "ok"
                left_s = (time.monotonic() - start) / done * (len(todo) - done)
                what = record["outcome"] if record["status"] == "ok" else record["status"]
                retried = f", retried after {finished.worker_deaths} worker death(s)"
                click.echo(
                    f"[{done}/{len(todo)}] {spec.group} seed {spec.seed}: {what}"
                    + (retried if finished.worker_deaths else "")
                    + f" ({failed} failed, about {_duration(left_s)} left)",
                    err=True,
                )
        except KeyboardInterrupt:
            results.close()  # type: ignore[attr-defined]
            return True
    return False


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def _report_out(rows: list[dict[str, Any]], *, as_json: bool, plot: Path | None) -> None:
    from rollocli.sweep import format_table, group_reports  # noqa: PLC0415

    reports = group_reports(rows)
    if as_json:
        doc = {
            "runs": len(rows),
            "failed": sum(1 for r in rows if r["status"] == "failed"),
            "lost": sum(1 for r in rows if r["status"] == "lost"),
            "groups": [g.to_json() for g in reports],
        }
        click.echo(json.dumps(doc))
    else:
        for line in format_table(reports):
            click.echo(line)
    if plot is not None:
        from rollocli.plotting.sweep import plot_sweep  # noqa: PLC0415

        written = plot_sweep(rows, reports, plot)
        click.echo(f"plots: {', '.join(str(p) for p in written)}", err=True)


@sweep.command("report")
@click.argument("folder", metavar="DIR", type=FOLDER)
@json_option
@click.option(
    "--plot",
    type=FOLDER,
    default=None,
    metavar="DIR",
    help="Draw J/m per group and energy against each swept value into DIR.",
)
def report(folder: Path, as_json: bool, plot: Path | None) -> None:
    """Report a sweep folder again: the table, its JSON, and its pictures.

    \b
    Examples:
      rollo sweep report runs/sweep1/
      rollo sweep report runs/sweep1/ --json --plot runs/sweep1/plots
    """

    def body() -> None:
        from rollocli.sweep import read_results  # noqa: PLC0415

        _report_out(read_results(folder).to_pylist(), as_json=as_json, plot=plot)

    run_guarded(body)
