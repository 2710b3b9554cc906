"""``apfplan bench --scheduler tls://...``: a real Dask cluster over TLS, run as a user runs it.

The cluster is a ``LocalCluster`` listening on ``tls://`` only, its worker a thread of
this process, with certificates of a throw-away CA made by the ``openssl`` command (as
a shared cluster's are: a CA, and a key and certificate it signed). The command runs in
a child process and reaches it with the files, given as flags or through Dask's
configuration.
"""

from __future__ import annotations

import csv
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
from hostile import run_apfplan, run_entry_point

distributed = pytest.importorskip("distributed")
if shutil.which("openssl") is None:
    pytest.skip(
        "the TLS tests make their certificates with the openssl command", allow_module_level=True
    )

TINY = ["bench", "--set", "paper", "--planners", "rrt", "--seeds", "1", "--reference", "best"]
EC_KEY = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]


def _openssl(*args: str | Path) -> None:
    subprocess.run(["openssl", *map(str, args)], check=True, capture_output=True, timeout=60)


def make_credentials(folder: Path) -> dict[str, Path]:
    """A CA and a key and certificate signed by it (PEM files in ``folder``): ``ca``,
    ``cert``, ``key``. Scheduler, worker and client share the one certificate."""
    folder.mkdir(parents=True, exist_ok=True)
    ca, ca_key = folder / "ca.pem", folder / "ca.key"
    cert, key, request = folder / "node.pem", folder / "node.key", folder / "node.csr"
    _openssl("req", "-x509", *EC_KEY, "-keyout", ca_key, "-out", ca, "-days", "2",
             "-subj", f"/CN=apfplan test CA {folder.name}")  # fmt: skip
    _openssl("req", *EC_KEY, "-keyout", key, "-out", request, "-subj", "/CN=dask-node")
    _openssl("x509", "-req", "-in", request, "-CA", ca, "-CAkey", ca_key, "-CAcreateserial",
             "-out", cert, "-days", "2")  # fmt: skip
    return {"ca": ca, "cert": cert, "key": key}


@pytest.fixture(scope="module")
def tls_cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, dict[str, Path]]]:
    """A one-worker Dask cluster listening on tls:// only, and the client's PEM files."""
    from distributed.security import Security

    files = make_credentials(tmp_path_factory.mktemp("tls"))
    pem = {"tls_ca_file": str(files["ca"])}
    for role in ("client", "scheduler", "worker"):
        pem |= {f"tls_{role}_cert": str(files["cert"]), f"tls_{role}_key": str(files["key"])}
    security = Security(require_encryption=True, **pem)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tls",
        security=security, dashboard_address=None,
    ) as cluster:  # fmt: skip
        address = cluster.scheduler_address
        assert address.startswith("tls://"), address
        yield address, files


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "runs.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def test_bench_runs_on_a_tls_cluster_with_the_flags(
    tls_cluster: tuple[str, dict[str, Path]], tmp_path: Path
) -> None:
    address, files = tls_cluster
    proc = run_apfplan(
        [*TINY, "--scheduler", address, "--tls-ca-file", str(files["ca"]),
         "--tls-cert", str(files["cert"]), "--tls-key", str(files["key"]),
         "--out", "{tmp}/b", "--no-progress"],
        tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    rows = _rows(tmp_path / "b")
    assert [(r["scenario"], r["planner"]) for r in rows] == [("paper", "rrt")]
    assert rows[0]["success"] == "True"


def test_bench_runs_on_a_tls_cluster_with_dasks_config(
    tls_cluster: tuple[str, dict[str, Path]], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    address, files = tls_cluster
    # Dask reads DASK_* variables as configuration: distributed.comm.tls.ca-file, ...
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TLS__CA_FILE", str(files["ca"]))
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT", str(files["cert"]))
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY", str(files["key"]))
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__REQUIRE_ENCRYPTION", "True")
    # a new interpreter: Dask reads DASK_* variables once, at import
    proc = run_entry_point(
        [*TINY, "--scheduler", address, "--out", "{tmp}/b", "--no-progress"], tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    assert len(_rows(tmp_path / "b")) == 1


def test_a_certificate_of_another_ca_is_refused_cleanly(
    tls_cluster: tuple[str, dict[str, Path]], tmp_path: Path
) -> None:
    address, _ = tls_cluster
    stranger = make_credentials(tmp_path / "stranger")
    proc = run_apfplan(
        [*TINY, "--scheduler", address, "--tls-ca-file", str(stranger["ca"]),
         "--tls-cert", str(stranger["cert"]), "--tls-key", str(stranger["key"]),
         "--out", "{tmp}/b", "--no-progress"],
        tmp_path,
    )  # fmt: skip
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == 2, proc.stderr
    message = proc.stderr.strip().splitlines()[-1]
    assert message.startswith(f"apfplan: error: --scheduler {address}: cannot reach"), message
    assert not (tmp_path / "b" / "runs.csv").exists()
