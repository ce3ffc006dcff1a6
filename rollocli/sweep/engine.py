"""The sweep's engine: Dask ``distributed``, and the only module of rollo that imports it.

By default a :class:`~distributed.LocalCluster` of worker *processes* with one thread each (pybullet
and the GIL make threads useless for simulations), one per core. With an address it joins any
running Dask cluster instead — ``dask scheduler`` and ``dask worker`` by hand, dask-jobqueue on
SLURM, Kubernetes — and leaves it running afterwards.

A worker that dies (killed, out of memory, its machine gone) has its task rescheduled by Dask on
another worker, up to ``allowed_failures`` times (Dask's ``distributed.scheduler.allowed-failures``;
the engine sets it on the clusters it starts, a joined cluster keeps its own). The scheduler counts
how often a task was running on a worker that died; the engine hands that count back with each
result, so the report can say which runs were retried.
"""

from __future__ import annotations

import contextlib
import logging
import os
import uuid
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Self

import dask
from distributed import Client, Future, LocalCluster, as_completed

from rollocli.closing import Closing
from rollocli.sweep.errors import SweepError

__all__ = ["Engine", "Finished", "default_workers"]


@dataclass(frozen=True)
class Finished:
    """One task done: its key, the function's result or the error, and worker deaths during it.

    ``result`` is None when the task raised or was lost (its worker died more often than allowed).
    """

    key: str
    result: Any
    error: str
    lost: bool
    worker_deaths: int


def default_workers() -> int:
    """One worker per core this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class Engine(Closing):
    """A Dask cluster to map a function over keyed inputs, as a context manager.

    Args:
        workers: worker processes of the local cluster (default: one per core).
        scheduler: address of a running Dask scheduler to join instead (``tcp://host:8786``).
        allowed_failures: how often a task may be on a dying worker before it is given up.
        connect_timeout_s: how long to try to reach ``scheduler``.

    Raises:
        SweepError: the scheduler cannot be reached, or the local cluster does not start.
    """

    def __init__(
        self,
        *,
        workers: int | None = None,
        scheduler: str | None = None,
        allowed_failures: int = 3,
        connect_timeout_s: float = 10.0,
    ) -> None:
        self._workers = workers
        self._address = scheduler
        self._allowed_failures = allowed_failures
        self._timeout_s = connect_timeout_s
        self._cluster: LocalCluster | None = None
        self._client: Client | None = None
        self._futures: list[Future[Any]] = []
        # Task keys are unique to this engine: a driver that was killed may have left a task of
        # the same run still finishing on a worker, and Dask keys must not collide with it.
        self._token = uuid.uuid4().hex[:8]

    def __enter__(self) -> Self:
        config = {
            "distributed.scheduler.allowed-failures": self._allowed_failures,
            # One task per single-threaded worker at a time: a worker that dies takes down
            # only the run it was actually running.
            "distributed.scheduler.worker-saturation": 1.0,
        }
        try:
            with dask.config.set(config), warnings.catch_warnings():
                # The scheduler's HTTP routes (health, metrics) take another port when 8787 is
                # busy, and say so in a Python warning: not the user's concern here.
                warnings.filterwarnings("ignore", message="Port .* is already in use")
                if self._address is None:
                    self._cluster = LocalCluster(  # type: ignore[no-untyped-call]
                        n_workers=self._workers or default_workers(),
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=None,
                        silence_logs=logging.CRITICAL,
                    )
                    self._client = Client(self._cluster)  # type: ignore[no-untyped-call]
                else:
                    self._client = Client(  # type: ignore[no-untyped-call]
                        self._address, timeout=self._timeout_s
                    )
        except (OSError, TimeoutError) as exc:
            self.close()
            where = self._address or "a local cluster"
            msg = f"cannot start or reach the Dask scheduler ({where}): {exc}"
            raise SweepError(msg) from None
        return self

    @property
    def address(self) -> str:
        """The scheduler's address."""
        assert self._client is not None
        return str(self._client.scheduler_info()["address"])

    @property
    def n_workers(self) -> int:
        """Workers connected now."""
        assert self._client is not None
        return len(self._client.scheduler_info(n_workers=-1)["workers"])

    def map(
        self, func: Callable[..., Any], items: Sequence[tuple[str, tuple[Any, ...]]]
    ) -> Iterator[Finished]:
        """Run ``func(*args)`` for each ``(key, args)`` and yield each as it finishes.

        Keys must be unique. Closing the iterator early (Ctrl-C) cancels what has not run.
        """
        client = self._client
        assert client is not None
        ours = {f"{key}-{self._token}": key for key, _ in items}
        # Priorities keep the given order (the sweep's seed-major order) as far as Dask can.
        self._futures = [
            client.submit(
                func,
                *args,
                key=f"{key}-{self._token}",
                pure=False,
                retries=0,
                priority=len(items) - i,
            )
            for i, (key, args) in enumerate(items)
        ]
        for future in as_completed(self._futures):  # type: ignore[no-untyped-call]
            dask_key = str(future.key)
            key = ours[dask_key]
            if future.status == "finished":
                deaths = self._deaths(dask_key)
                yield Finished(key, future.result(), "", lost=False, worker_deaths=deaths)
            elif future.status == "cancelled":
                continue
            else:
                exc = future.exception()
                name = type(exc).__name__
                lost = name == "KilledWorker"
                error = (
                    f"lost: its worker died {self._allowed_failures + 1} times while running it"
                    if lost
                    else f"{name}: {exc}".splitlines()[0]
                )
                deaths = self._deaths(dask_key) if not lost else self._allowed_failures + 1
                yield Finished(key, None, error, lost=lost, worker_deaths=deaths)
            future.release()

    def _deaths(self, key: str) -> int:
        """How often ``key`` was running on a worker that died (the scheduler's count)."""
        assert self._client is not None

        # Nested, so that it travels by value: a scheduler machine need not have rollo installed.
        def suspicious(key: str, dask_scheduler: Any = None) -> int:
            task = dask_scheduler.tasks.get(key)
            return 0 if task is None else int(task.suspicious)

        try:
            return int(self._client.run_on_scheduler(suspicious, key))  # type: ignore[no-untyped-call]
        except Exception:  # only a figure for the report: never let it end the sweep
            return 0

    def close(self) -> None:
        """Cancel what is left, disconnect, and stop the local cluster (a joined one stays)."""
        client, cluster = self._client, self._cluster
        self._client = self._cluster = None
        if client is not None:
            pending = [f for f in self._futures if not f.done()]  # type: ignore[no-untyped-call]
            if pending:
                with contextlib.suppress(OSError, TimeoutError, RuntimeError):
                    client.cancel(pending)  # type: ignore[no-untyped-call]
            client.close(timeout=10)  # type: ignore[no-untyped-call]
        self._futures = []
        if cluster is not None:
            cluster.close(timeout=20)
