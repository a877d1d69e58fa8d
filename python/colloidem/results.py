"""Reading a run's HDF5 file (DESIGN "HDF5 layout"): configuration, the geometry and
protocols of ``/run``, series, the protocol table, frames and events.

>>> run = cd.open("clog.h5")
>>> run.series["time"], run.protocol["pressure_drop"], run.frame(-1)["position"]
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # h5py is imported where a file is read: numpy is the one import-time dependency
    import h5py


@dataclass
class Run:
    """An output file, read eagerly except for frames."""

    path: str
    config: dict[str, Any]
    run: dict[str, Any]
    attrs: dict[str, Any]
    series: dict[str, NDArray[np.float64]]
    protocol: dict[str, NDArray[np.float64]]
    frame_names: list[str]
    frame_times: NDArray[np.float64]
    has_checkpoint: bool
    #: Start times of the protocol stages begun (column ``start``, s).
    protocol_stages: dict[str, NDArray[np.float64]]
    #: Simulated time of the checkpoint, s (None without one).
    checkpoint_time: float | None
    #: Whether the run reached its end (None: the file cannot tell, e.g. no checkpoint).
    finished: bool | None
    #: Unit of every column of the tables, by ``"<table>/<column>"`` (``"series/time"``:
    #: ``"s"``; ``"1"`` for counts and fractions).
    units: dict[str, str] = field(default_factory=dict)

    def __repr__(self) -> str:
        rows = {
            g: len(next(iter(t.values())))
            for g, t in (("series", self.series), ("protocol", self.protocol))
            if t
        }
        state = {True: ", finished", False: ", unfinished", None: ""}[self.finished]
        checkpoint = (
            "" if self.checkpoint_time is None else f", checkpoint at {self.checkpoint_time:.4g} s"
        )
        tables = "".join(f", {g} {n} rows" for g, n in rows.items())
        return (
            f"Run({self.path!r}: {len(self.frame_names)} frames over {self.duration:.4g} s"
            f"{tables}{checkpoint}{state})"
        )

    def frame(self, k: int) -> dict[str, Any]:
        """Frame ``k`` (negative counts from the end): ``time``, ``step`` and the
        particle datasets (``position``, ``velocity``, ``radius``, ``id``, ...), and its
        ``fluid`` when it has one (``velocity``, ``pressure``, ``voidage`` and the grid's
        ``origin``, ``spacing``, ``cells``, ``time``)."""
        if not self.frame_names:
            raise ValueError(f"{self.path} holds no frames")
        n = len(self.frame_names)
        if not -n <= k < n:
            raise ValueError(f"frame = {k} is out of range: {self.path} holds frames 0 to {n - 1}")
        name = self.frame_names[k]
        with readable(self.path) as f:
            g = f["frames"][name]
            out: dict[str, Any] = {"time": float(g.attrs["time"]), "step": int(g.attrs["step"])}
            for key, ds in g["particles"].items():
                out[key] = ds[()]
            if "fluid" in g:
                fl = g["fluid"]
                out["fluid"] = {key: ds[()] for key, ds in fl.items()}
                out["fluid"] |= {key: fl.attrs[key] for key in ("origin", "spacing", "cells")}
                out["fluid"]["time"] = float(fl.attrs["time"])
        return out

    def frame_at(self, time: float) -> dict[str, Any]:
        """The frame nearest to ``time`` (s)."""
        if not self.frame_names:
            raise ValueError(f"{self.path} holds no frames")
        return self.frame(int(np.argmin(np.abs(self.frame_times - time))))

    def events(self) -> Any:
        """The event log (see :func:`colloidem.analysis.read_events`)."""
        from . import analysis

        return analysis.read_events(self.path)

    @property
    def duration(self) -> float:
        """Simulated time covered by the frames, s."""
        return float(self.frame_times[-1] - self.frame_times[0]) if len(self.frame_times) else 0.0

    def info(self) -> str:
        """A human-readable summary (what ``colloidem info`` prints)."""
        lines = [f"{self.path}"]
        for k, v in self.attrs.items():
            lines.append(f"  {k}: {v}")
        species = ", ".join(s["name"] for s in self.config.get("species", []))
        lines.append(f"  species: {species}; walls: {len(self.config.get('walls', []))}")
        lines.append(f"  dt: {self.config.get('dt')} s; seed: {self.config.get('seed')}")
        if "geometry" in self.run:
            lines.append(f"  geometry: {self.run['geometry']['name']}")
        for p in self.run.get("protocols", []):
            lines.append(
                f"  protocol: {p['kind']} from {p['start']:.4g} s for {p['duration']:.4g} s"
            )
        lines.append(
            f"  frames: {len(self.frame_names)} over {self.duration:.4g} s; "
            f"checkpoint: {'yes' if self.has_checkpoint else 'no'}"
            + ("" if self.checkpoint_time is None else f" at {self.checkpoint_time:.4g} s")
            + {True: "; finished", False: "; unfinished (resumable)", None: ""}[self.finished]
        )
        for group, table in (("series", self.series), ("protocol", self.protocol)):
            if table:
                lines.append(f"  {group}: {len(next(iter(table.values())))} rows")
                for key, col in table.items():
                    if len(col):
                        lines.append(
                            f"    {key:<22} first {col[0]:.4g}  last {col[-1]:.4g}  "
                            f"min {np.nanmin(col):.4g}  max {np.nanmax(col):.4g}"
                        )
        try:
            ev = self.events()
        except (KeyError, ValueError, ImportError, AttributeError):
            ev = None
        if ev is not None and len(ev):
            kinds, counts = np.unique(ev["kind"], return_counts=True)
            lines.append(
                "  events: " + ", ".join(f"{k} {c}" for k, c in zip(kinds, counts, strict=True))
            )
        return "\n".join(lines)


def _table(f: h5py.File, name: str) -> dict[str, NDArray[np.float64]]:
    if name not in f:
        return {}
    return {k: np.asarray(v[()], dtype=float) for k, v in f[name].items()}


def _units(f: h5py.File, *tables: str) -> dict[str, str]:
    """The ``unit`` attribute of every column of ``tables``, by ``"<table>/<column>"``."""
    out: dict[str, str] = {}
    for name in tables:
        for k, v in f[name].items() if name in f else ():
            unit = v.attrs.get("unit")
            if unit is not None:
                out[f"{name}/{k}"] = unit.decode() if isinstance(unit, bytes) else str(unit)
    return out


def open(path: str | os.PathLike[str]) -> Run:  # noqa: A001 - mirrors h5py/builtin open
    """Opens a run file written by :meth:`Simulation.run`, also while a simulation is
    writing it (then as of the writer's last complete write: :func:`readable`)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise ValueError(f"no such run file: {path}")
    return _read(path)


#: Size and modification time of each run file whose heaps were checked.
_HEAPS_CHECKED: dict[str, tuple[int, int]] = {}


def check_heaps(path: str | os.PathLike[str]) -> None:
    """Refuses a run file whose HDF5 global heaps would make the HDF5 library loop for
    ever (``_core.check_run_file``), before h5py reads it; a file is scanned again only
    when its size or time changed (a run reads its file once per frame)."""
    from . import _core

    st = os.stat(path)
    key, version = os.path.realpath(path), (st.st_size, st.st_mtime_ns)
    if _HEAPS_CHECKED.get(key) != version:
        _core.check_run_file(path)
        _HEAPS_CHECKED[key] = version


@contextlib.contextmanager
def readable(path: str | os.PathLike[str]) -> Iterator[h5py.File]:
    """The run file ``path`` open for reading; while a simulation writes it (the writer
    holds HDF5's lock), a byte copy of it taken between two of the writer's flushes: the
    file unchanged in size and time for :data:`QUIET_S` before and during the copy, so
    that the copy is the state after a complete write (every frame, row and checkpoint is
    flushed), never one torn by a write in progress."""
    import h5py

    path = os.fspath(path)
    if os.path.isdir(path):
        raise ValueError(f"{path} is a directory, not a run file")
    if not os.path.exists(path):
        raise ValueError(f"{path}: no such run file")
    check_heaps(path)
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        if "lock" not in str(e):
            if "signature" in str(e):
                raise ValueError(f"{path} is not an HDF5 run file (no HDF5 signature)") from e
            raise ValueError(
                f"{path} is not a readable run file: truncated or damaged ({e})"
            ) from e
    else:
        with f:
            yield f
        return
    with tempfile.TemporaryDirectory() as tmp:
        copy = os.path.join(tmp, "snapshot.h5")
        snapshot(path, copy)
        try:
            f = h5py.File(copy, "r", locking=False)
        except OSError as e:
            raise ValueError(
                f"{path} is not a readable run file: truncated or damaged ({e})"
            ) from e
        with f:
            yield f


#: How long a file being written must stay unchanged around a snapshot, s.
QUIET_S = 0.2
#: How long a snapshot is tried for, s.
SNAPSHOT_TIMEOUT_S = 60.0


def snapshot(path: str, copy: str) -> None:
    """Copies ``path`` to ``copy`` while nothing writes to it (size and modification
    time unchanged for :data:`QUIET_S` before and across the copy); a ValueError after
    :data:`SNAPSHOT_TIMEOUT_S` of writes."""
    import shutil
    import time

    deadline = time.monotonic() + SNAPSHOT_TIMEOUT_S
    while time.monotonic() < deadline:
        before = os.stat(path)
        if time.time() - before.st_mtime < QUIET_S:
            time.sleep(QUIET_S / 4)
            continue
        shutil.copyfile(path, copy)
        after = os.stat(path)
        if (after.st_size, after.st_mtime_ns) == (before.st_size, before.st_mtime_ns):
            return
    raise ValueError(f"{path} is being written without a pause of {QUIET_S:g} s to read it")


def _read(path: str) -> Run:
    with readable(path) as f:
        if "config" not in f:
            raise ValueError(f"{path} is not a colloidem run file (no /config)")
        config = json.loads(f["config"][()])
        run = json.loads(f["run"][()]) if "run" in f else {}
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        ckpt = f.get("checkpoint")
        session = json.loads(ckpt.attrs["session"]) if ckpt and "session" in ckpt.attrs else None
        names = sorted(f["frames"].keys()) if "frames" in f else []
        times = np.array([float(f["frames"][n].attrs["time"]) for n in names])
        return Run(
            path=path,
            config=config,
            run=run,
            attrs=attrs,
            series=_table(f, "series"),
            protocol=_table(f, "protocol"),
            frame_names=names,
            frame_times=times,
            has_checkpoint=ckpt is not None,
            protocol_stages=_table(f, "protocol_stages"),
            checkpoint_time=None if ckpt is None else float(ckpt.attrs["time"]),
            finished=None if session is None else bool(session["finished"]),
            units=_units(f, "series", "protocol", "protocol_stages"),
        )


def rewrite_intact(path: str | os.PathLike[str]) -> None:
    """Rewrites a run file whose last write failed part-way (the disk filled up, the
    machine stopped) into a clean copy of what it holds intact: every object except the
    unfinished next checkpoint (``/checkpoint_next``; the complete one before it is kept),
    with the root attributes. HDF5 can then leave the file's index of links damaged, so
    that a resume cannot delete from it, although every dataset still reads; the copy
    resumes from its checkpoint. The damaged original is kept as ``<path>.damaged``."""
    path = os.fspath(path)
    import h5py

    tmp = path + ".intact"
    try:
        with h5py.File(path, "r") as src, h5py.File(tmp, "w") as dst:
            if "checkpoint" not in src:
                raise ValueError(f"{path} holds no complete checkpoint to continue from")
            for k, v in src.attrs.items():
                dst.attrs[k] = v
            for name in src:
                if name != "checkpoint_next":
                    src.copy(src[name], dst, name=name)
    except (OSError, RuntimeError, KeyError) as e:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise ValueError(
            f"{path} cannot be continued: it is damaged beyond its checkpoint ({e})"
        ) from e
    os.replace(path, path + ".damaged")
    os.replace(tmp, path)
