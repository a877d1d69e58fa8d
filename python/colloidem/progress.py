"""Progress of a run and its log: a bar per stage (``tqdm``: a terminal or Jupyter) with
the simulated time, the rate and the time left, and ``<output>.log`` beside the run file
(appended to, never replaced): starts, resumes, stages, checkpoints, stops and the
warnings issued during the run."""

from __future__ import annotations

import logging
import os
import sys
import warnings
from typing import Any

LOG = logging.getLogger("colloidem.run")


def shown(progress: bool | None) -> bool:
    """Whether a bar shows: as asked, else on a terminal or in a Jupyter kernel."""
    if progress is not None:
        return progress
    return sys.stderr.isatty() or "ipykernel" in sys.modules


class Bar:
    """The bar of one stage from ``start`` to ``end`` (s of simulated time)."""

    def __init__(self, label: str, start: float, end: float, show: bool) -> None:
        from tqdm.auto import tqdm  # only when a run starts: importing colloidem stays light

        self.start, self.done = start, 0.0
        self.bar = tqdm(
            total=max(end - start, 0.0),
            desc=label,
            disable=not show,
            leave=True,
            file=sys.stderr,
            bar_format="{desc}: {percentage:5.1f}%|{bar:30}| {postfix} [{elapsed}<{remaining}]",
        )

    def update(self, time: float) -> None:
        done = time - self.start
        self.bar.set_postfix_str(f"t = {time:.4g} s", refresh=False)
        self.bar.update(done - self.done)
        self.done = done

    def close(self) -> None:
        self.bar.close()


class RunLog:
    """The log beside the run file ``path`` for one call of ``run``; warnings issued
    meanwhile are logged too (and shown as usual)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.handler = logging.FileHandler(os.path.splitext(os.fspath(path))[0] + ".log")
        self.handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
        LOG.addHandler(self.handler)
        LOG.setLevel(logging.INFO)
        self.show = warnings.showwarning

        def show(message: Any, category: Any, filename: Any, lineno: Any, *rest: Any) -> None:
            LOG.warning("%s: %s", category.__name__, message)
            self.show(message, category, filename, lineno, *rest)

        warnings.showwarning = show

    def info(self, text: str, *args: Any) -> None:
        LOG.info(text, *args)

    def close(self) -> None:
        warnings.showwarning = self.show
        LOG.removeHandler(self.handler)
        self.handler.close()
