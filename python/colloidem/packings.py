"""Packings from other codes: a LIGGGHTS or LAMMPS data file (``write_data``), or a plain
table (CSV, whitespace text, NumPy ``.npy``), read into a :class:`Packing` that
:meth:`colloidem.Simulation.add_packing` adds and relaxes.

Units are taken as they are in the file: SI (LIGGGHTS ``units si``) unless ``scale`` says
how many metres a file length is (e.g. ``1e-6`` for micrometres); velocities scale with
it (the file's time unit is taken to be the second).

>>> import colloidem as cd
>>> p = cd.packings.read_lammps_data("bed.data")          # doctest: +SKIP
>>> ids, report = sim.add_packing(p, "ps")                 # doctest: +SKIP
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from . import _repr

__all__ = ["Packing", "read_lammps_data", "read_table"]


@dataclass(frozen=True)
class Packing:
    """Particles read from a file: ``positions`` (N, 3) m, ``radii`` (N,) m, ``types``
    (N,) the file's particle types (1 for a table without them), ``velocities`` and
    ``angular_velocities`` (N, 3) m/s and rad/s or None, ``box`` ((3,), (3,)) m or None."""

    positions: NDArray[np.float64]
    radii: NDArray[np.float64]
    types: NDArray[np.int64]
    velocities: NDArray[np.float64] | None = None
    angular_velocities: NDArray[np.float64] | None = None
    box: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    def __len__(self) -> int:
        return len(self.positions)

    def __repr__(self) -> str:
        lo, hi = (float(self.radii.min()), float(self.radii.max())) if len(self) else (0.0, 0.0)
        size = _repr.um(lo) if lo == hi else f"{_repr.um(lo)}–{_repr.um(hi)}"
        types = sorted(set(self.types.tolist()))
        return f"Packing({len(self)} particles of radius {size}, types {types})"

    def max_overlap(self, periodic: tuple[bool, bool, bool] = (False, False, False)) -> float:
        """The largest pair overlap over the smaller radius (periodic images along the
        axes ``periodic`` of :attr:`box`); O(N²) memory in blocks, for checks of files of
        up to some 10⁵ particles."""
        x, r = self.positions, self.radii
        length = None
        if any(periodic):
            if self.box is None:
                raise ValueError("periodic: the packing has no box")
            length = np.where(periodic, self.box[1] - self.box[0], np.inf)
        worst = 0.0
        for start in range(0, len(x), 1024):
            d = x[start : start + 1024, None, :] - x[None, :, :]
            if length is not None:
                finite = np.isfinite(length)
                d[..., finite] -= np.round(d[..., finite] / length[finite]) * length[finite]
            dist = np.linalg.norm(d, axis=2)
            rows = np.arange(start, min(start + 1024, len(x)))
            dist[rows - start, rows] = np.inf
            overlap = (r[rows, None] + r[None, :] - dist) / np.minimum(r[rows, None], r[None, :])
            worst = max(worst, float(overlap.max(initial=0.0)))
        return worst


def _path(path: str | os.PathLike[str]) -> str:
    p = os.fspath(path)
    if not os.path.isfile(p):
        raise ValueError(f"{p}: no such file")
    return p


def read_lammps_data(path: str | os.PathLike[str], *, scale: float = 1.0) -> Packing:
    """Reads a LAMMPS or LIGGGHTS data file (``write_data``) of spheres: the atom count,
    the box, the ``Atoms`` section in the granular/sphere style (``id type diameter
    density x y z`` [image flags]) or the atomic style (``id type x y z``, radii then
    NaN: give them with :func:`dataclasses.replace`), and an optional ``Velocities``
    section (``id vx vy vz`` [ωx ωy ωz]). Rows are returned in id order; periodic image
    flags are ignored (the positions are the wrapped ones)."""
    p = _path(path)
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"scale = {scale}: metres per file length, > 0")
    lines = open(p, encoding="utf-8", errors="replace").read().splitlines()
    n = None
    lo, hi = np.zeros(3), np.zeros(3)
    has_box = [False, False, False]
    sections: dict[str, list[list[str]]] = {}
    current: str | None = None
    style: str | None = None
    for number, raw in enumerate(lines[1:], start=2):
        text, _, comment = raw.partition("#")
        words = text.split()
        if not words:
            continue
        head = words[0]
        if head in ("Atoms", "Velocities", "Masses", "Bonds", "Angles", "Ellipsoids"):
            current = head
            sections[current] = []
            if head == "Atoms":
                style = comment.strip() or None
            continue
        if current is None:
            if words[1:2] == ["atoms"]:
                n = int(words[0])
            for axis, name in enumerate("xyz"):
                if words[2:4] == [f"{name}lo", f"{name}hi"]:
                    lo[axis], hi[axis] = float(words[0]), float(words[1])
                    has_box[axis] = True
            continue
        sections[current].append(words)
        if current == "Atoms" and len(words) < 5:
            raise ValueError(f"{p}, line {number}: an Atoms row needs at least 5 columns")
    if n is None:
        raise ValueError(f"{p}: no 'N atoms' line in the header (not a LAMMPS data file?)")
    atoms = sections.get("Atoms")
    if atoms is None:
        raise ValueError(f"{p}: no Atoms section")
    if len(atoms) != n:
        raise ValueError(f"{p}: the header says {n} atoms, the Atoms section has {len(atoms)}")
    width = min(len(w) for w in atoms)
    granular = style in ("granular", "sphere") or (style is None and width >= 7)
    try:
        table = np.array([[float(c) for c in w[: 7 if granular else 5]] for w in atoms])
    except ValueError as e:
        raise ValueError(f"{p}: an Atoms row is not numeric ({e})") from None
    order = np.argsort(table[:, 0], kind="stable")
    table = table[order]
    ids = table[:, 0].astype(np.int64)
    if granular:
        radii = 0.5 * table[:, 2] * scale
        x = table[:, 4:7] * scale
    else:
        radii = np.full(n, np.nan)
        x = table[:, 2:5] * scale
    if granular and not np.all(radii > 0):
        raise ValueError(f"{p}: diameters must be > 0")
    v = w = None
    if "Velocities" in sections:
        rows = sections["Velocities"]
        vt = np.array([[float(c) for c in r] for r in rows])
        if len(vt) != n:
            raise ValueError(f"{p}: {len(vt)} velocity rows for {n} atoms")
        vt = vt[np.argsort(vt[:, 0], kind="stable")]
        if not np.array_equal(vt[:, 0].astype(np.int64), ids):
            raise ValueError(f"{p}: the Velocities ids differ from the Atoms ids")
        v = vt[:, 1:4] * scale
        if vt.shape[1] >= 7:
            w = vt[:, 4:7]
    box = (lo * scale, hi * scale) if all(has_box) else None
    return Packing(
        positions=np.ascontiguousarray(x),
        radii=radii,
        types=table[:, 1].astype(np.int64),
        velocities=v,
        angular_velocities=w,
        box=box,
    )


def read_table(
    path: str | os.PathLike[str], *, radius: float | None = None, scale: float = 1.0
) -> Packing:
    """Reads particles from a table: a ``.npy`` array or a CSV / whitespace text file with
    columns x, y, z and optionally a radius (a fourth column, or a header naming
    ``radius``/``r`` or ``diameter``/``d``). Without a radius column give ``radius`` (m).
    Lengths are multiplied by ``scale`` (m per file unit)."""
    p = _path(path)
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"scale = {scale}: metres per file length, > 0")
    names: list[str] | None = None
    if p.endswith(".npy"):
        data = np.load(p, allow_pickle=False)
    else:
        first = open(p, encoding="utf-8").readline()
        delimiter = "," if "," in first else None
        fields = [f.strip().lower() for f in first.replace(",", " ").split()]
        try:
            [float(f) for f in fields]
            skip = 0
        except ValueError:
            names, skip = fields, 1
        data = np.loadtxt(p, delimiter=delimiter, skiprows=skip, ndmin=2)
    data = np.asarray(data, dtype=np.float64)
    if data.ndim != 2 or data.shape[1] < 3:
        raise ValueError(f"{p}: expected (N, 3) or (N, 4) numbers, got shape {data.shape}")
    col = {n: k for k, n in enumerate(names)} if names else {}
    xyz = [col.get(c, k) for k, c in enumerate("xyz")]
    x = data[:, xyz] * scale
    if "radius" in col or "r" in col:
        r = data[:, col.get("radius", col.get("r"))] * scale
    elif "diameter" in col or "d" in col:
        r = 0.5 * data[:, col.get("diameter", col.get("d"))] * scale
    elif names is None and data.shape[1] >= 4:
        r = data[:, 3] * scale
    elif radius is not None:
        r = np.full(len(x), float(radius))
    else:
        raise ValueError(f"{p}: no radius column; give radius= (m)")
    if not (np.all(np.isfinite(x)) and np.all(r > 0)):
        raise ValueError(f"{p}: positions must be finite and radii > 0")
    return Packing(positions=np.ascontiguousarray(x), radii=r, types=np.ones(len(x), np.int64))
