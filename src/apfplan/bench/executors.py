"""Where benchmark tasks run: in this process, on a local process pool, or on Dask.

All three call :func:`apfplan.bench.tasks.execute` on the same :class:`Task` values and
return the rows in task order, so the choice changes only how long the benchmark takes
(and the ``host`` column when Dask workers sit on other machines).

* ``serial`` -- a plain loop; the reference for reproducibility tests.
* ``process`` -- :class:`concurrent.futures.ProcessPoolExecutor` with the ``spawn``
  start method (no forked numba or thread state), one task per worker at a time.
* ``dask`` -- a Dask distributed cluster (optional extra ``apfplan[dask]``): an existing
  scheduler at ``tcp://HOST:PORT``, or a ``LocalCluster`` of worker processes started
  for the run and closed after it.
"""

from __future__ import annotations

import logging
import multiprocessing
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

from apfplan.bench.tasks import Task, execute

EXECUTORS: tuple[str, ...] = ("serial", "process", "dask")
T = TypeVar("T")
R = TypeVar("R")


class ExecutorError(RuntimeError):
    """The executor cannot run (Dask missing, scheduler unreachable, ...)."""


def run_tasks(
    tasks: list[Task],
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = False,
) -> list[dict[str, Any]]:
    """Execute ``tasks`` and return their rows in task order.

    ``workers``: processes for ``process`` and a local Dask cluster (None: the CPU
    count). ``scheduler``: address of a running Dask scheduler (``dask`` only; None
    starts a local cluster). ``progress``: show a progress bar (tqdm) on stderr.
    """
    return map_ordered(execute, tasks, executor, workers, scheduler, progress, "runs")


def map_ordered(
    func: Callable[[T], R],
    items: list[T],
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = False,
    unit: str = "runs",
) -> list[R]:
    """``[func(item) for item in items]`` on the chosen executor, results in order.

    ``func`` and the items must be picklable for ``process`` and ``dask`` (a module-level
    function and frozen dataclasses are). Starts and stops the executor; to run several
    batches on one, use :class:`Pool`.
    """
    with Pool(executor, workers, scheduler) as pool:
        return pool.map(func, items, progress, unit)


class Pool:
    """An executor started once and reused for several batches (a GA's generations).

    >>> with Pool("serial") as pool:
    ...     pool.map(abs, [-1, 2, -3])
    [1, 2, 3]
    """

    def __init__(
        self, executor: str = "process", workers: int | None = None, scheduler: str | None = None
    ) -> None:
        if executor not in EXECUTORS:
            raise ExecutorError(
                f"unknown executor '{executor}' (choose from {', '.join(EXECUTORS)})"
            )
        if scheduler is not None and executor != "dask":
            raise ExecutorError("a scheduler address needs the dask executor")
        if workers is not None and workers < 1:
            raise ExecutorError("workers must be >= 1")
        self.executor, self.workers, self.scheduler = executor, workers, scheduler
        self._pool: ProcessPoolExecutor | None = None
        self._client: Any = None
        self._cluster: Any = None

    def __enter__(self) -> Pool:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown()
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._pool = self._client = self._cluster = None

    def map(
        self,
        func: Callable[[T], R],
        items: list[T],
        progress: bool = False,
        unit: str = "runs",
    ) -> list[R]:
        """``[func(item) for item in items]``, results in order; the executor is started
        on first use and kept until the ``with`` block ends."""
        results: dict[int, R] = {}
        with _progress(len(items), progress, unit) as bar:
            if self.executor == "serial" or not items:
                for i, item in enumerate(items):
                    results[i] = func(item)
                    bar(1)
            elif self.executor == "process":
                for i, value in self._process(func, items):
                    results[i] = value
                    bar(1)
            else:
                for i, value in self._dask(func, items):
                    results[i] = value
                    bar(1)
        return [results[i] for i in range(len(items))]

    def _process(self, func: Callable[[T], R], items: list[T]) -> Iterator[tuple[int, R]]:
        if self._pool is None:
            context = multiprocessing.get_context("spawn")
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=context)
        futures = {self._pool.submit(func, item): i for i, item in enumerate(items)}
        for future in as_completed(futures):
            yield futures[future], future.result()

    def _dask(self, func: Callable[[T], R], items: list[T]) -> Iterator[tuple[int, R]]:
        try:
            from distributed import Client, LocalCluster
            from distributed import as_completed as dask_completed
        except ImportError:
            raise ExecutorError(
                "the dask executor needs Dask distributed: pip install 'apfplan[dask]'"
            ) from None
        if self._client is None:
            if self.scheduler is None:
                self._cluster = LocalCluster(
                    n_workers=self.workers or multiprocessing.cpu_count(),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                )
                self._client = Client(self._cluster)
            else:
                try:
                    self._client = Client(self.scheduler, timeout=10)
                except (OSError, TimeoutError) as err:
                    raise ExecutorError(
                        f"cannot reach Dask scheduler {self.scheduler}: {err}"
                    ) from None
        futures = self._client.map(func, items, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for future in dask_completed(futures):
            yield index[future.key], future.result()


class _progress:
    """A tqdm progress bar when asked for (on stderr), else nothing; used as a context
    whose value is the ``update(n)`` function."""

    def __init__(self, total: int, enabled: bool, unit: str) -> None:
        self.total, self.enabled, self.unit = total, enabled, unit
        self._bar: Any = None

    def __enter__(self) -> Callable[[int], object]:
        if not self.enabled:
            return lambda n: None
        from tqdm import tqdm

        self._bar = tqdm(total=self.total, unit=unit_name(self.unit), dynamic_ncols=True)
        return self._bar.update  # type: ignore[no-any-return]

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.close()


def unit_name(unit: str) -> str:
    """tqdm's unit label (singular)."""
    return unit[:-1] if unit.endswith("s") else unit
