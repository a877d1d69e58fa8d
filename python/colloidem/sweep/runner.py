"""Running the points of a sweep as tasks on ``dask.distributed``.

One task per point. A task runs the case into ``OUT/.partial/<point>.<random>/`` and
renames that folder to ``OUT/<point>/`` when the run is complete (``point.h5`` written
last), so ``OUT/<point>/`` exists only for finished points, and a rename never replaces
a folder that exists (a second finisher of the same point discards its copy). A point
whose folder holds a record with the same ``/config`` is skipped; one whose folder holds
anything else stops the sweep before submission (nothing is ever rewritten). Failed tasks
are retried ``retries`` times; a worker that dies has its task rescheduled by the
scheduler on another worker. Folders of finished points are never touched again.

Needs the ``sweep`` extra (``pip install 'colloidem[sweep]'``: dask[distributed], pandas).
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .case import Case, load_case, read_record, run_case, same_config
from .parameters import Value, check_points, expand_grid, point_name

PARTIAL = ".partial"


class SweepError(RuntimeError):
    """Some points failed after their retries; the others are finished and kept."""

    def __init__(self, message: str, report: SweepReport) -> None:
        super().__init__(message)
        self.report = report


@dataclass
class SweepReport:
    """What a sweep did: ``ran`` and ``skipped`` (already done) point names, ``failed``
    (name → error), and the collected table of this sweep's points."""

    out: Path
    case: Case
    points: dict[str, dict[str, Value]]
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    table: Any = None


def require_dask() -> None:
    """A clear ImportError when the optional ``sweep`` dependencies are missing."""
    try:
        import dask.distributed  # noqa: F401
        import pandas  # noqa: F401
    except ImportError as e:
        raise ImportError(
            f"colloidem sweeps need dask[distributed] and pandas ({e}): "
            "pip install 'colloidem[sweep]'"
        ) from None


def plan(
    case: Case,
    out: Path,
    grid: Mapping[str, Sequence[Any] | Any] | None,
    points: Sequence[Mapping[str, Any]] | None,
    quick: bool,
) -> tuple[dict[str, dict[str, Value]], list[str]]:
    """Checks the request and the output folder: ``(name → full point, names already
    done)``. A point is done when some folder of ``out`` holds a finished record with
    its ``/config`` (whatever the folder is called: a sweep over more parameters finds
    the points of an earlier, smaller one). Every error is raised here, before anything
    is submitted."""
    if (grid is None) == (points is None):
        raise ValueError("give either grid= (a cartesian product) or points= (a list)")
    chosen = (
        expand_grid(grid, case.parameters, case.name)
        if grid is not None
        else check_points(points or [], case.parameters, case.name)
    )
    keys = [k for k in case.parameters if any(k in p for p in chosen)]
    existing = _finished(out)
    named: dict[str, dict[str, Value]] = {}
    done = []
    for point in chosen:
        values = case.resolve(point)
        name = point_name(values, keys)
        config = json.dumps(case.config(values, quick), sort_keys=True)
        if config in existing:  # finished before, maybe under another folder name
            name = existing[config]
            done.append(name)
        elif (out / name).exists():
            record = read_record(out / name)
            if record is None:
                raise ValueError(
                    f"{out / name} exists but is not a finished point (no readable point.h5 "
                    "and summary.json); move it away or choose another --out"
                )
            raise ValueError(
                f"{out / name} holds a different run (its /config is {record[0]}, this "
                f"sweep asks {case.config(values, quick)}); choose another --out"
            )
        named[name] = values
    return named, done


def _finished(out: Path) -> dict[str, str]:
    """Canonical JSON of the ``/config`` of every finished point under ``out`` → its
    folder name."""
    if not out.is_dir():
        return {}
    found = {}
    for folder in sorted(out.iterdir()):
        if folder.is_dir() and not folder.name.startswith("."):
            record = read_record(folder)
            if record is not None:
                found.setdefault(json.dumps(record[0], sort_keys=True), folder.name)
    return found


def run_point(case_path: str, out: str, name: str, params: dict[str, Value], quick: bool) -> float:
    """The task: runs one point into a temporary folder and renames it into place.
    Returns the run's wall time (s); 0 if the point was already finished."""
    case = load_case(case_path)
    final = Path(out) / name
    config = case.config(params, quick)
    record = read_record(final)
    if record is not None and same_config(record[0], config):
        return 0.0
    tmp = Path(out) / PARTIAL / f"{name}.{uuid.uuid4().hex}"
    tmp.mkdir(parents=True)
    start = time.perf_counter()
    run_case(case, tmp, quick=quick, params=params)
    seconds = time.perf_counter() - start
    try:
        os.rename(tmp, final)
    except OSError:
        record = read_record(final)
        if record is None or not same_config(record[0], config):
            raise
        shutil.rmtree(tmp)  # another attempt finished first: keep its files
    return seconds


def _check_cluster(scheduler: Any, workers: int | None) -> None:
    if scheduler is not None and workers is not None:
        raise ValueError("workers applies to the local cluster only, not to a scheduler")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers = {workers!r} is out of range: valid is an integer >= 1")


def _start_client(scheduler: Any, workers: int | None) -> tuple[Any, bool, Any]:
    """``(client, whether we own it, our local cluster or None)``."""
    from dask.distributed import Client, LocalCluster

    if isinstance(scheduler, Client):
        return scheduler, False, None
    if scheduler is not None:
        return Client(scheduler), True, None
    cores = os.cpu_count() or 1
    n = cores if workers is None else workers
    cluster = LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        env={"RAYON_NUM_THREADS": str(max(1, cores // n))},
    )
    return Client(cluster), True, cluster


def _dashboard(client: Any) -> str:
    """``", dashboard http://..."`` when the scheduler serves Dask's dashboard (it needs
    bokeh, which colloidem does not install)."""
    import importlib.util

    return f", dashboard {client.dashboard_link}" if importlib.util.find_spec("bokeh") else ""


def _say(progress: bool, text: str) -> None:
    if progress:
        print(text, file=sys.stderr, flush=True)


def run_sweep(
    case: str | os.PathLike[str] | Case,
    out: str | os.PathLike[str],
    *,
    grid: Mapping[str, Sequence[Any] | Any] | None = None,
    points: Sequence[Mapping[str, Any]] | None = None,
    quick: bool = False,
    scheduler: Any = None,
    workers: int | None = None,
    retries: int = 2,
    progress: bool = True,
) -> SweepReport:
    """Runs every point of ``grid`` (parameter → values, cartesian product) or ``points``
    (a list of parameter → value) of ``case`` into ``out/<point>/`` on Dask.

    ``scheduler``: None starts a ``LocalCluster`` of ``workers`` processes (default: one
    per core, one task each); a scheduler address (``"tcp://host:8786"``) or a
    ``distributed.Client`` uses that cluster (workers must see the case file and ``out``
    at the same paths). Points already finished in ``out`` are skipped. Raises
    ValueError on bad input before submitting, SweepError if points still fail after
    ``retries`` retries (the finished ones are kept).
    """
    require_dask()
    from dask.distributed import as_completed

    from .table import collect

    loaded = case if isinstance(case, Case) else load_case(case)
    if not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries = {retries!r} is out of range: valid is an integer >= 0")
    _check_cluster(scheduler, workers)
    folder = Path(out).resolve()
    named, done = plan(loaded, folder, grid, points, quick)
    report = SweepReport(folder, loaded, named, skipped=done)
    todo = [n for n in named if n not in done]
    _say(
        progress,
        f"sweep {loaded.name}: {len(named)} points, {len(done)} already done, "
        f"{len(todo)} to run -> {folder}",
    )
    if todo:
        folder.mkdir(parents=True, exist_ok=True)
        client, owned, cluster = _start_client(scheduler, workers)
        try:
            tag = uuid.uuid4().hex[:8]
            futures = {
                client.submit(
                    run_point,
                    str(loaded.path),
                    str(folder),
                    name,
                    named[name],
                    quick,
                    key=f"colloidem-{loaded.name}-{name}-{tag}",
                    retries=retries,
                    pure=False,
                ): name
                for name in todo
            }
            n_workers = len(client.scheduler_info()["workers"])
            board = _dashboard(client)
            _say(progress, f"  on {client.scheduler.address} ({n_workers} workers){board}")
            start = time.perf_counter()
            for k, future in enumerate(as_completed(futures), start=1):
                name = futures[future]
                if future.status == "finished":
                    report.ran.append(name)
                    status = f"done in {future.result():.1f} s"
                else:
                    report.failed[name] = repr(future.exception())
                    status = f"FAILED: {report.failed[name]}"
                elapsed = time.perf_counter() - start
                _say(progress, f"  [{k}/{len(todo)}] {elapsed:7.1f} s  {name}: {status}")
        finally:
            if owned:
                client.close()
            if cluster is not None:
                cluster.close()
        _clean_partial(folder, [n for n in named if n not in report.failed])
    report.table = collect(folder, names=list(named))
    if report.failed:
        raise SweepError(
            f"{len(report.failed)} of {len(named)} points failed: "
            + "; ".join(f"{n}: {e}" for n, e in report.failed.items()),
            report,
        )
    return report


def _clean_partial(folder: Path, finished: list[str]) -> None:
    """Removes what killed attempts of finished points left in ``.partial``."""
    partial = folder / PARTIAL
    if not partial.is_dir():
        return
    for entry in partial.iterdir():
        if entry.name.rsplit(".", 1)[0] in finished:
            shutil.rmtree(entry, ignore_errors=True)
    try:
        partial.rmdir()
    except OSError:
        pass
