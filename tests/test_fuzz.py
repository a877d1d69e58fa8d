"""The fuzz suite (issue 22): ``tests/fuzz_targets.py`` drives every public constructor
and call with generated inputs (numbers of every kind, arrays of every shape, counts and
sizes up to 1e13, run files with flipped bytes), in a child process under a 4 GiB
address-space limit and a time limit, so that a panic crossing the binding, an abort
(a failed allocation), a hang or a non-finite result fails the test. At least 10,000
cases per run. A hang (a run beyond 300 s) prints every thread's stack and fails. Found
so far, each fixed: a profile of a 1e299 m sphere returned
non-finite energies; profiles of up to 1e8 points took minutes and gigabytes."""

from __future__ import annotations

import resource
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
LIMIT = 4 * 2**30


def limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT, LIMIT))


def test_every_public_call_returns_or_refuses_clearly() -> None:
    r = subprocess.run(
        [sys.executable, str(HERE / "fuzz_targets.py"), "1200"],
        capture_output=True,
        text=True,
        timeout=600,
        preexec_fn=limit_memory,
        cwd=HERE,
    )
    assert r.returncode == 0, f"exit {r.returncode}\n{r.stdout[-3000:]}\n{r.stderr[-6000:]}"
    cases = int(r.stdout.split("cases")[-1])
    assert cases >= 10_000, cases
