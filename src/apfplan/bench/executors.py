"""Where benchmark tasks run: in this process, on a local process pool, or on Dask.

All three call :func:`apfplan.bench.tasks.execute` on the same :class:`Task` values and
return the rows in task order, so the choice changes only how long the benchmark takes
(and the ``host`` column when Dask workers sit on other machines).

* ``serial`` -- a plain loop; the reference for reproducibility tests.
* ``process`` -- :class:`concurrent.futures.ProcessPoolExecutor` with the ``spawn``
  start method (no forked numba or thread state), one task per worker at a time.
* ``dask`` -- a Dask distributed cluster (optional extra ``apfplan[dask]``): an existing
  scheduler at ``tcp://HOST:PORT`` or ``tls://HOST:PORT`` (:class:`DaskScheduler`, with
  the TLS files from arguments or from Dask's own configuration), or a ``LocalCluster``
  of worker processes started for the run and closed after it.
"""

from __future__ import annotations

import logging
import multiprocessing
import re
import ssl
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, TypeVar

from apfplan.bench.tasks import Task, execute

EXECUTORS: tuple[str, ...] = ("serial", "process", "dask")
T = TypeVar("T")
R = TypeVar("R")


class ExecutorError(RuntimeError):
    """The executor cannot run (Dask missing, scheduler unreachable, ...)."""


#: seconds to connect to a Dask scheduler, and then to wait for its first worker
CONNECT_TIMEOUT_S = 10.0
#: the scheduler protocols apfplan connects over (a bare HOST:PORT is tcp)
SCHEDULER_PROTOCOLS: tuple[str, ...] = ("tcp", "tls")
#: Dask's configuration keys of the client's TLS files, by DaskScheduler field
TLS_CONFIG_KEYS: dict[str, str] = {
    "tls_ca_file": "distributed.comm.tls.ca-file",
    "tls_cert": "distributed.comm.tls.client.cert",
    "tls_key": "distributed.comm.tls.client.key",
}
#: the command-line flags of the same fields (named in the messages)
TLS_FLAGS: dict[str, str] = {
    "tls_ca_file": "--tls-ca-file",
    "tls_cert": "--tls-cert",
    "tls_key": "--tls-key",
}
_ADDRESS = re.compile(
    r"^(?:(?P<proto>[A-Za-z][A-Za-z0-9+.-]*)://)?"  # protocol, optional
    r"(?P<host>\[[^\]]*\]|[^:/\[\]]*)"  # [IPv6] or a name or IPv4
    r"(?::(?P<port>[^:/]*))?$"
)


def parse_scheduler_address(address: str) -> tuple[str, str, int]:
    """``(protocol, host, port)`` of ``tcp://HOST:PORT``, ``tls://HOST:PORT`` or
    ``HOST:PORT`` (tcp); ExecutorError naming what is wrong.

    >>> parse_scheduler_address("tls://10.0.0.5:8786")
    ('tls', '10.0.0.5', 8786)
    """
    usage = "expected tcp://HOST:PORT or tls://HOST:PORT"
    match = _ADDRESS.match(address.strip())
    if match is None:
        raise ExecutorError(f"--scheduler {address!r}: not an address ({usage})")
    proto = (match["proto"] or "tcp").lower()
    host, port_text = match["host"], match["port"]
    if proto not in SCHEDULER_PROTOCOLS:
        raise ExecutorError(f"--scheduler {address!r}: unsupported protocol '{proto}' ({usage})")
    if host in ("", "[]"):
        raise ExecutorError(f"--scheduler {address!r}: no host ({usage})")
    if port_text is None or port_text == "":
        raise ExecutorError(f"--scheduler {address!r}: no port ({usage}; Dask's is 8786)")
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise ExecutorError(
            f"--scheduler {address!r}: port '{port_text}' is not a number from 1 to 65535"
        )
    return proto, host, int(port_text)


@dataclass(frozen=True)
class DaskScheduler:
    """A running Dask scheduler to connect to, and the client's TLS files for ``tls://``.

    Attributes
    ----------
    address : ``tcp://HOST:PORT``, ``tls://HOST:PORT`` or ``HOST:PORT`` (tcp).
    tls_ca_file, tls_cert, tls_key : PEM files of the cluster's CA certificate, the
        client's certificate and its private key (the key may be in the certificate
        file). None takes the value from Dask's configuration (:data:`TLS_CONFIG_KEYS`,
        e.g. ``~/.config/dask/*.yaml`` or ``DASK_DISTRIBUTED__COMM__TLS__CA_FILE``).
    timeout : s, to connect, and then to wait for the cluster's first worker.
    """

    address: str
    tls_ca_file: str | None = None
    tls_cert: str | None = None
    tls_key: str | None = None
    timeout: float = CONNECT_TIMEOUT_S

    @property
    def protocol(self) -> str:
        """``tcp`` or ``tls`` (ExecutorError on a bad address)."""
        return parse_scheduler_address(self.address)[0]

    def security(self) -> Any:
        """The ``distributed.Security`` to connect with (None for tcp), built from the
        fields and Dask's configuration and checked: every file readable and TLS able to
        load it. ExecutorError says which flag, configuration key or file is wrong."""
        protocol = self.protocol
        try:
            import dask
            from distributed.security import Security
        except ImportError:
            raise ExecutorError(_NO_DASK) from None
        given = {f: getattr(self, f) for f in TLS_FLAGS if getattr(self, f) is not None}
        if protocol == "tcp":
            if given:
                flags = ", ".join(TLS_FLAGS[f] for f in given)
                raise ExecutorError(
                    f"{flags}: TLS files need a tls:// scheduler, not {self.address!r}"
                )
            if dask.config.get("distributed.comm.require-encryption", None):
                raise ExecutorError(
                    f"--scheduler {self.address!r}: Dask's config "
                    "distributed.comm.require-encryption is set, so use tls://HOST:PORT"
                )
            return None
        values: dict[str, tuple[str, str]] = {}  # field -> (value, where it came from)
        for name, config_key in TLS_CONFIG_KEYS.items():
            if name in given:
                values[name] = (given[name], TLS_FLAGS[name])
            elif (value := dask.config.get(config_key, None)) not in (None, ""):
                values[name] = (str(value), f"Dask config {config_key}")
        missing = [n for n in ("tls_ca_file", "tls_cert") if n not in values]
        if missing:
            what = " and ".join(
                "the cluster's CA certificate" if n == "tls_ca_file" else "a client certificate"
                for n in missing
            )
            raise ExecutorError(
                f"--scheduler {self.address}: TLS needs {what}: give --tls-ca-file FILE and "
                "--tls-cert FILE (and --tls-key FILE unless the key is in the cert file), or "
                "set Dask's config distributed.comm.tls.ca-file, "
                "distributed.comm.tls.client.cert and distributed.comm.tls.client.key"
            )
        for value, source in values.values():
            if "\n" not in value:  # Dask also takes PEM text in place of a file name
                _check_readable(source, value)
        ca, ca_source = values["tls_ca_file"]
        try:
            pem = "\n" in ca
            context = ssl.create_default_context(
                cafile=None if pem else ca, cadata=ca if pem else None
            )
        except (ssl.SSLError, OSError, ValueError) as exc:
            raise ExecutorError(
                f"{ca_source} {_short(ca)}: not a PEM CA certificate ({_reason(exc)})"
            ) from None
        cert, cert_source = values["tls_cert"]
        key: str | None = values["tls_key"][0] if "tls_key" in values else None
        key_source = values["tls_key"][1] if "tls_key" in values else ""
        if "\n" not in cert and (key is None or "\n" not in key):
            try:
                context.load_cert_chain(cert, key)
            except (ssl.SSLError, OSError, ValueError) as exc:
                raise ExecutorError(_chain_error(exc, cert, cert_source, key, key_source)) from None
        kwargs = {
            "tls_ca_file": ca,
            "tls_client_cert": cert,
            **({"tls_client_key": key} if key is not None else {}),
        }
        try:
            security = Security(**kwargs)
            security.get_connection_args("client")  # builds the SSL context once
        except (ssl.SSLError, OSError, ValueError) as exc:
            raise ExecutorError(f"--scheduler {self.address}: TLS set-up failed: {exc}") from None
        return security


_NO_DASK = "the dask executor needs Dask distributed: pip install 'apfplan[dask]'"


def _check_readable(source: str, path: str) -> None:
    try:
        with open(path, "rb") as f:
            f.read(1)
    except OSError as exc:
        raise ExecutorError(f"{source} {path}: cannot read ({exc.strerror or exc})") from None


def _chain_error(
    exc: BaseException, cert: str, cert_source: str, key: str | None, key_source: str
) -> str:
    """What is wrong with a client certificate and key that TLS could not load."""
    reason = _reason(exc)
    if key is None:
        return (
            f"{cert_source} {cert}: not a PEM certificate followed by its private key "
            f"({reason}); give the key with --tls-key FILE or Dask config "
            f"{TLS_CONFIG_KEYS['tls_key']}"
        )
    if "KEY_VALUES_MISMATCH" in reason:
        return f"{key_source} {key}: not the private key of {cert_source} {cert}"
    return f"{cert_source} {cert} with {key_source} {key}: not a PEM certificate and key ({reason})"


def _short(value: str) -> str:
    return "(PEM text)" if "\n" in value else value


def _reason(exc: BaseException) -> str:
    return str(getattr(exc, "reason", None) or getattr(exc, "strerror", None) or exc)


def run_tasks(
    tasks: list[Task],
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | DaskScheduler | None = None,
    progress: bool = False,
) -> list[dict[str, Any]]:
    """Execute ``tasks`` and return their rows in task order.

    ``workers``: processes for ``process`` and a local Dask cluster (None: the CPU
    count). ``scheduler``: a running Dask scheduler, its address or a
    :class:`DaskScheduler` with TLS files (``dask`` only; None starts a local cluster).
    ``progress``: show a progress bar (tqdm) on stderr.
    """
    return map_ordered(execute, tasks, executor, workers, scheduler, progress, "runs")


def map_ordered(
    func: Callable[[T], R],
    items: list[T],
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | DaskScheduler | None = None,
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
        self,
        executor: str = "process",
        workers: int | None = None,
        scheduler: str | DaskScheduler | None = None,
    ) -> None:
        if executor not in EXECUTORS:
            raise ExecutorError(
                f"unknown executor '{executor}' (choose from {', '.join(EXECUTORS)})"
            )
        if scheduler is not None and executor != "dask":
            raise ExecutorError("a scheduler address needs the dask executor")
        if workers is not None and workers < 1:
            raise ExecutorError("workers must be >= 1")
        if isinstance(scheduler, str):
            scheduler = DaskScheduler(scheduler)
        if scheduler is not None:
            parse_scheduler_address(scheduler.address)  # a bad address fails before any work
        self.executor, self.workers = executor, workers
        self.scheduler: DaskScheduler | None = scheduler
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
        try:
            for future in as_completed(futures):
                yield futures[future], future.result()
        except BaseException:
            # one failed task (a bad parameter, Ctrl-C) ends the batch now, not after the
            # queued rest has run: only the tasks already running finish
            for future in futures:
                future.cancel()
            raise

    def _dask(self, func: Callable[[T], R], items: list[T]) -> Iterator[tuple[int, R]]:
        try:
            from distributed import Client, LocalCluster
            from distributed import as_completed as dask_completed
        except ImportError:
            raise ExecutorError(_NO_DASK) from None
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
                self._client = _connect(Client, self.scheduler)
        futures = self._client.map(func, items, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for future in dask_completed(futures):
                yield index[future.key], future.result()
        except BaseException:
            self._client.cancel(futures)  # as for the process pool: stop the queued rest
            raise


def _connect(client_class: Any, scheduler: DaskScheduler) -> Any:
    """A ``distributed.Client`` of ``scheduler`` with at least one worker, within
    ``scheduler.timeout`` s to connect and as long again for a worker; ExecutorError."""
    address, security = scheduler.address, scheduler.security()
    try:
        client = client_class(address, security=security, timeout=scheduler.timeout)
    except MemoryError:
        # Dask read a non-Dask reply's first bytes as a frame length (an HTTP server, ...)
        raise ExecutorError(
            f"--scheduler {address}: cannot reach Dask scheduler: the server there does not "
            "speak Dask's protocol (is it a Dask scheduler's port?)"
        ) from None
    except Exception as err:  # any failure to connect (refused, timed out, TLS, protocol)
        reason = str(err) or type(err).__name__
        raise ExecutorError(
            f"--scheduler {address}: cannot reach Dask scheduler: {reason}"
        ) from None
    try:
        client.wait_for_workers(1, timeout=scheduler.timeout)
    except Exception:  # distributed's TimeoutError, or the scheduler went away
        client.close()
        raise ExecutorError(
            f"--scheduler {address}: the Dask scheduler has no workers "
            f"(waited {scheduler.timeout:g} s for one)"
        ) from None
    return client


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
