"""The hostile-input harness: one table row per case, run as a user runs the command.

A case is the ``apfplan`` argument list (``{tmp}`` stands for the case's own folder), an
optional setup that writes the files it needs there, and the words its one-line message
must contain. Each case runs in a child process, as a user's shell would run it, under a
wall-clock limit and an address-space limit, so a case that hangs or allocates without
bound fails the test instead of the machine. The contract checked for every case:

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
import subprocess
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

#: per case: seconds of wall time and bytes of address space (numba and LLVM need ~1.5 GB)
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


@dataclass(frozen=True)
class Accepted:
    """A hostile but valid input that must keep working (exit 0 or 1)."""

    id: str
    argv: Sequence[str]
    setup: Callable[[Path], None] | None = None
    codes: tuple[int, ...] = field(default=(0, 1))


def _limit() -> None:  # runs in the child before exec
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def run_apfplan(argv: Sequence[str], tmp: Path) -> subprocess.CompletedProcess[str]:
    """Run ``python -m apfplan.cli ARGV`` in ``tmp`` under the time and memory limits."""
    args = [a.replace("{tmp}", str(tmp)) for a in argv]
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONFAULTHANDLER": "0"}
    return subprocess.run(
        [sys.executable, "-m", "apfplan.cli", *args],
        cwd=tmp,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIME_LIMIT_S,
        preexec_fn=_limit,
        check=False,
    )


def check_hostile(case: Hostile, tmp: Path) -> None:
    """Run ``case`` and assert the bad-input contract (exit 2, one clear line)."""
    if case.setup is not None:
        case.setup(tmp)
    proc = run_apfplan(case.argv, tmp)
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
