"""The hostile-input harness: one table row per case, run as a user runs the command.

A case is the ``apfplan`` argument list (``{tmp}`` stands for the case's own folder), an
optional setup that writes the files it needs there, and the words its one-line message
must contain. Each case runs in a child process (forked from the test process, so the
package is imported once), under a wall-clock limit and an address-space limit, so a
case that hangs or allocates without bound fails the test instead of the machine.
The contract checked for every case:

* exit status 2 (bad input), never 1 or a crash;
* stderr is one line, ``apfplan: error: ...``, naming the file or flag and the field
  (argparse's own errors may print their usage lines before it);
* no traceback.

Valid-but-hostile inputs (``Accepted`` rows) must instead exit 0 or 1 with no traceback.
"""

from __future__ import annotations

import os
import re
import resource
import signal
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

#: per case: seconds of wall time, and bytes of address space beyond the test process's
TIME_LIMIT_S = 120.0
MEMORY_LIMIT = 4 * 1024**3


@dataclass(frozen=True)
class Hostile:
    """One bad input: the command, its files, and what its message must say."""

    id: str
    argv: Sequence[str]
    expect: Sequence[str]
    setup: Callable[[Path], None] | None = None
    code: int = 2
    #: run in a new interpreter: for cases that depend on what the environment held when
    #: a package was imported (Dask reads its ``DASK_*`` config once, at import)
    fresh: bool = False


@dataclass(frozen=True)
class Accepted:
    """A hostile but valid input that must keep working (exit 0 or 1)."""

    id: str
    argv: Sequence[str]
    setup: Callable[[Path], None] | None = None
    codes: tuple[int, ...] = field(default=(0, 1))


def run_apfplan(argv: Sequence[str], tmp: Path) -> subprocess.CompletedProcess[str]:
    """Run ``apfplan ARGV`` in ``tmp`` under the time and memory limits.

    The command runs in a forked child of the test process (``apfplan.cli.main``, the
    console script's function, with its exit status and its stdout and stderr): the
    same code path as a user's shell, without paying the package's imports (seconds)
    per case. The child's address space may grow by :data:`MEMORY_LIMIT` at most.
    """
    from apfplan.cli import main

    args = [a.replace("{tmp}", str(tmp)) for a in argv]
    out_path, err_path = tmp / ".stdout", tmp / ".stderr"
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        code = 1
        try:
            os.chdir(tmp)
            with out_path.open("w") as out, err_path.open("w") as err:
                os.dup2(out.fileno(), 1)
                os.dup2(err.fileno(), 2)
            # pytest's capture has replaced sys.stdout / sys.stderr: write to the fds
            sys.stdout = open(1, "w", closefd=False)  # noqa: SIM115
            sys.stderr = open(2, "w", closefd=False)  # noqa: SIM115
            page = os.sysconf("SC_PAGE_SIZE")
            in_use = int(Path("/proc/self/statm").read_text().split()[0]) * page
            limit = in_use + MEMORY_LIMIT
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
            try:
                code = main(args)
            except SystemExit as exc:  # argparse's own errors
                code = exc.code if isinstance(exc.code, int) else 1
            except BaseException:
                traceback.print_exc()
                code = 1
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    deadline = time.monotonic() + TIME_LIMIT_S
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() > deadline:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            raise subprocess.TimeoutExpired(["apfplan", *args], TIME_LIMIT_S)
        time.sleep(0.01)
    return subprocess.CompletedProcess(
        ["apfplan", *args],
        os.waitstatus_to_exitcode(status),
        out_path.read_text(errors="replace"),
        err_path.read_text(errors="replace"),
    )


def run_entry_point(argv: Sequence[str], tmp: Path) -> subprocess.CompletedProcess[str]:
    """Run ``python -m apfplan.cli ARGV`` in a fresh process in ``tmp`` (the real start-up)."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-m", "apfplan.cli", *[a.replace("{tmp}", str(tmp)) for a in argv]],
        cwd=tmp,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIME_LIMIT_S,
        check=False,
    )


def check_hostile(case: Hostile, tmp: Path) -> None:
    """Run ``case`` and assert the bad-input contract (exit 2, one clear line)."""
    if case.setup is not None:
        case.setup(tmp)
    run = run_entry_point if case.fresh else run_apfplan
    proc = run(case.argv, tmp)
    err = proc.stderr.strip()
    assert "Traceback" not in err, err
    assert proc.returncode == case.code, (proc.returncode, err)
    # one message line; argparse's own errors may put their usage lines before it
    lines = [line for line in err.splitlines() if line.strip()]
    message = lines[-1] if lines else ""
    assert re.match(r"apfplan( [a-z]+)?: error: ", message), err
    assert all(line.startswith(("usage:", " ")) for line in lines[:-1]), err
    for word in case.expect:
        assert word.replace("{tmp}", str(tmp)) in message, (word, message)


def check_accepted(case: Accepted, tmp: Path) -> None:
    """Run ``case`` and assert it works: exit 0 or 1, no traceback."""
    if case.setup is not None:
        case.setup(tmp)
    proc = run_apfplan(case.argv, tmp)
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode in case.codes, (proc.returncode, proc.stderr)
