"""Hostile input to ``apfplan bench`` and ``apfplan tune``: each row runs the command in a
child process (``tests/hostile.py``) and must end in exit status 2 and one
``apfplan: error:`` line naming the flag, within the harness's time and memory limits,
before any work (no output folder is filled)."""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from hostile import Accepted, Hostile, check_accepted, check_hostile

TINY = ["--set", "paper", "--planners", "rrt", "--seeds", "1", "--reference", "best"]
BENCH = ["bench", *TINY, "--serial", "--no-progress", "--out", "{tmp}/o"]
TUNE = ["tune", "--set", "paper", "--method", "random", "--budget", "1", "--seeds", "1",
        "--no-progress", "--out", "{tmp}/o"]  # fmt: skip


def _file(name: str, text: str = "not a certificate\n") -> Callable[[Path], None]:
    """A case's setup writing ``text`` to ``name`` in its folder."""

    def setup(tmp: Path) -> None:
        path = tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)

    return setup


def _bench(*extra: str) -> list[str]:
    """A tiny bench with no executor chosen (for the --scheduler and --workers rows)."""
    return ["bench", *TINY, "--no-progress", "--out", "{tmp}/o", *extra]


CASES = [
    # --- a Dask cluster over TLS: what to give, and which file is wrong
    Hostile("tls-no-credentials", _bench("--scheduler", "tls://127.0.0.1:8786"),
            ["--scheduler tls://127.0.0.1:8786", "--tls-ca-file", "--tls-cert",
             "distributed.comm.tls.ca-file", "distributed.comm.tls.client.cert"]),
    Hostile("tls-ca-missing-file",
            _bench("--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "{tmp}/no.pem",
                   "--tls-cert", "{tmp}/c.pem"),
            ["--tls-ca-file {tmp}/no.pem", "cannot read"], _file("c.pem")),
    Hostile("tls-ca-not-pem",
            _bench("--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "{tmp}/ca.pem",
                   "--tls-cert", "{tmp}/ca.pem"),
            ["--tls-ca-file {tmp}/ca.pem", "not a PEM CA certificate"], _file("ca.pem")),
    Hostile("tls-cert-is-a-folder",
            _bench("--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "{tmp}/ca.pem",
                   "--tls-cert", "{tmp}"),
            ["--tls-cert {tmp}", "cannot read"], _file("ca.pem")),
    Hostile("tls-files-without-scheduler", [*BENCH, "--tls-cert", "{tmp}/c.pem"],
            ["--tls-cert", "needs --scheduler tls://"]),
    Hostile("tls-files-with-tcp-scheduler",
            _bench("--scheduler", "tcp://127.0.0.1:8786", "--tls-ca-file", "{tmp}/ca.pem"),
            ["--tls-ca-file", "need a tls:// scheduler"]),
    # --- scheduler addresses: refused in bounded time, naming the flag
    Hostile("scheduler-no-host", _bench("--scheduler", "tcp://"),
            ["--scheduler 'tcp://'", "no host"]),
    Hostile("scheduler-no-port", _bench("--scheduler", "tcp://127.0.0.1"),
            ["--scheduler", "no port"]),
    Hostile("scheduler-port-out-of-range", _bench("--scheduler", "127.0.0.1:70000"),
            ["--scheduler", "1 to 65535"]),
    Hostile("scheduler-other-protocol", _bench("--scheduler", "ucx://127.0.0.1:8786"),
            ["--scheduler", "unsupported protocol 'ucx'"]),
    Hostile("scheduler-refused", _bench("--scheduler", "tcp://127.0.0.1:9"),
            ["--scheduler tcp://127.0.0.1:9", "cannot reach Dask scheduler"]),
    # --- the output folder, checked before the run
    Hostile("out-is-a-file", [*BENCH, "--out", "{tmp}/f"], ["--out {tmp}/f", "is a file"],
            _file("f")),
    Hostile("out-below-a-file", [*BENCH, "--out", "{tmp}/f/sub"], ["--out {tmp}/f/sub"],
            _file("f")),
    Hostile("out-scenarios-is-a-file", BENCH, ["--out {tmp}/o"], _file("o/scenarios")),
    # --- counts and times: the flag and its range
    Hostile("seeds-huge", [*BENCH, "--seeds", "1000000000000"], ["--seeds", "1 to 1000"]),
    Hostile("seeds-not-whole", [*BENCH, "--seeds", "1e12"],
            ["--seeds", "whole number", "1 to 1000"]),
    Hostile("workers-huge", _bench("--workers", "1000000000000"), ["--workers", "per CPU"]),
    Hostile("workers-with-serial", [*BENCH, "--workers", "2"], ["--workers", "--serial"]),
    Hostile("ompl-time-nan", [*BENCH, "--ompl-time", "nan"], ["--ompl-time nan", "> 0 s"]),
    Hostile("reference-time-infinite", [*BENCH, "--reference-time", "inf"],
            ["--reference-time inf", "3600 s"]),
    Hostile("root-seed-huge", [*BENCH, "--root-seed", "1" + "0" * 30],
            ["--root-seed", "0 to 18446744073709551615"]),
    # --- names: the closest one suggested
    Hostile("planner-typo", [*BENCH, "--planners", "rrt,improvd"],
            ["--planners", "unknown planner 'improvd' (did you mean 'improved'?)"]),
    Hostile("set-typo", [*BENCH, "--set", "forrest"], ["--set", "(did you mean 'forest'?)"]),
    Hostile("set-empty", [*BENCH[:1], "--set", ",", *BENCH[3:]], ["--set", "at least one"]),
    Hostile("reference-typo", [*BENCH, "--reference", "bst"],
            ["--reference", "(did you mean 'best'?)", "auto, best"]),
    Hostile("param-count-huge", [*BENCH, "--param", "rrt_max_iter=1e12"],
            ["--param", "rrt_max_iter"]),
    Hostile("unknown-flag", [*BENCH, "--format", "csv"], ["--format"]),
    # --- tune
    Hostile("tune-method-typo", [*TUNE, "--method", "gaa"], ["--method", "(did you mean 'ga'?)"]),
    Hostile("tune-ga-budget-1", [*TUNE, "--method", "ga"], ["--budget 1", "at least 2"]),
    Hostile("tune-budget-huge", [*TUNE, "--budget", "1000000000"], ["--budget", "1 to 1000"]),
    Hostile("tune-seeds-huge", [*TUNE, "--seeds", "100000"], ["--seeds", "1 to 100"]),
    Hostile("tune-out-is-a-file", [*TUNE, "--out", "{tmp}/f"], ["--out {tmp}/f"], _file("f")),
    Hostile("tune-tls-no-credentials", [*TUNE, "--scheduler", "tls://127.0.0.1:8786"],
            ["--scheduler", "--tls-ca-file", "distributed.comm.tls.ca-file"]),
]  # fmt: skip

UNTIDY = ["bench", "--set", " paper, ", "--planners", "rrt,,rrt ", "--seeds", "1",
          "--reference", "best", "--serial", "--no-progress",
          "--root-seed", "18446744073709551615", "--out", "{tmp}/o"]  # fmt: skip
ACCEPTED = [
    # spaces, empty items and a repeated planner are tidied, not refused; the top seed
    Accepted("bench-untidy-lists", UNTIDY, codes=(0,)),
    Accepted("tune-random-budget-1", TUNE, codes=(0,)),
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_hostile_bench_and_tune_input_is_refused(case: Hostile, tmp_path: Path) -> None:
    check_hostile(case, tmp_path)
    runs = tmp_path / "o" / "runs.csv"
    assert not runs.exists(), "the run started before the input was refused"


@pytest.mark.parametrize("case", ACCEPTED, ids=[c.id for c in ACCEPTED])
def test_hostile_but_valid_bench_and_tune_input_runs(case: Accepted, tmp_path: Path) -> None:
    check_accepted(case, tmp_path)
    if case.argv[0] == "bench":
        lines = (tmp_path / "o" / "runs.csv").read_text().splitlines()
        assert len(lines) == 2, lines  # the header and one rrt run: the repeat is dropped
    else:
        assert (tmp_path / "o" / "best.yaml").exists()


@pytest.fixture
def not_dask() -> Iterator[str]:
    """The address of a server that answers like a web server (as a proxy, or a
    dashboard's port, does): distributed reads its reply as a frame length."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    stop = threading.Event()

    def serve() -> None:
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                conn, _ = server.accept()
            except OSError:
                continue
            with conn:
                conn.sendall(b"HTTP/1.1 400 Bad Request\r\ncontent-length: 0\r\n\r\n")

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    thread.join()
    server.close()


def test_a_server_that_is_not_dask_is_refused(not_dask: str, tmp_path: Path) -> None:
    case = Hostile("not-dask", _bench("--scheduler", not_dask),
                   [f"--scheduler {not_dask}", "does not speak Dask's protocol"])  # fmt: skip
    check_hostile(case, tmp_path)


# a new interpreter: Dask reads DASK_* variables once, when it is imported, and the
# forked children of the other rows share this process's Dask
def test_required_encryption_needs_a_tls_address(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__REQUIRE_ENCRYPTION", "True")
    case = Hostile("require-encryption", _bench("--scheduler", "tcp://127.0.0.1:8786"),
                   ["--scheduler", "distributed.comm.require-encryption", "tls://"],
                   fresh=True)  # fmt: skip
    check_hostile(case, tmp_path)


def test_a_scheduler_without_workers_is_refused(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=0, processes=False, protocol="tcp", dashboard_address=None
    ) as cluster:  # a scheduler alone: its tasks would wait for ever
        address = cluster.scheduler_address
        case = Hostile("no-workers", _bench("--scheduler", address),
                       [f"--scheduler {address}", "has no workers"])  # fmt: skip
        check_hostile(case, tmp_path)
