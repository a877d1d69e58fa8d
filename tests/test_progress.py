"""The progress bar of a run and the log beside its file."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest
from small import small_sim

import colloidem as cd


def test_the_bar_reaches_the_end_with_the_time_and_what_is_left(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """A labelled bar with the simulated time and the wall time elapsed and left, at
    100 % when the run ends (the bar moved only at frames before, with no time left)."""
    small_sim().run(until=2e-7, progress=True)
    err = capsys.readouterr().err
    assert "run: 100.0%" in err and "t = 2e-07 s" in err and "<" in err, err[-500:]
    small_sim().run(until=2e-7, progress=False)
    assert capsys.readouterr().err == ""


def test_a_run_keeps_a_log_beside_its_file(tmp_path: Path) -> None:
    """``run.log`` beside ``run.h5``: the start, each checkpoint and the end, a warning
    issued during the run (still shown as a warning), and a further chunk appended to
    the same log, never replacing it."""
    sim = small_sim()
    path = tmp_path / "run.h5"

    def warn(s: cd.Simulation) -> None:
        warnings.warn("a feed fell short", RuntimeWarning, stacklevel=1)

    with pytest.warns(RuntimeWarning, match="fell short"):
        sim.run(
            until=2e-7,
            output=cd.Output(path, every=1e-7, checkpoint_every=1e-7),
            callback=warn,
            callback_every=1.5e-7,
        )
    sim.run(until=3e-7, output=cd.Output(path, every=1e-7))
    log = (tmp_path / "run.log").read_text()
    for text in (
        "started at t = 0 s, 5 particles",
        "checkpoint at t = 1e-07 s",
        "finished at t = 2e-07 s",
    ):
        assert text in log, log
    assert "RuntimeWarning: a feed fell short" in log
    assert "appended from t = 2e-07 s" in log and "finished at t = 3e-07 s" in log
