"""Analysis of particle states (SPEC §8) and the microscopic event log.

Contact graph, clusters and the attached set, coordination numbers, slab profiles along
the flow, solid fractions and backwash efficiency are computed in Rust; this module
converts arrays and reads event logs back from HDF5 files. SI units throughout.

Contact rule: a pair touches when its surface gap D ≤ ``bond_gap`` (plus a 1e-9 relative
rounding guard), a particle touches a wall when its wall gap ≤ ``wall_gap``. For arrays
the gaps default to 0 (touching or overlapping); for a simulation they default to each
pair kind's profile: the barrier position for particle pairs, the end of the secondary
well for walls (see the README, "Analysis and events").
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from ._validate import finite

if TYPE_CHECKING:
    from .simulation import Domain
    from .walls import Wall

#: Event kinds in code order (the ``kind`` code of ``/events`` is the index).
EVENT_KINDS: tuple[str, ...] = tuple(_core.event_kinds())

#: dtype of event tables.
EVENT_DTYPE = np.dtype(
    [
        ("time", "f8"),
        ("step", "u8"),
        ("kind", "U24"),
        ("particle", "i8"),
        ("other", "i8"),
        ("gap", "f8"),
        ("partner", "i8"),
        ("partner_time", "f8"),
    ]
)


@dataclass(frozen=True)
class Events:
    """The microscopic event log of a simulation: observe every ``every`` steps; contact
    thresholds ``bond_gap`` (pairs) and ``wall_gap`` (walls; default ``bond_gap``), m,
    None for the profile defaults; ``glide_speed`` (m/s) above which an attached particle
    touching a wall glides; ``cause_window``: an attachment's cause is the particle whose
    contact with it began within this many observations, this one included (its
    ``partner`` and ``partner_time`` in the log; :func:`attributed`)."""

    every: int = 100
    bond_gap: float | None = None
    wall_gap: float | None = None
    glide_speed: float = 1e-4
    cause_window: int = 2

    def to_config(self) -> dict[str, Any]:
        every = int(self.every)
        if every < 1:
            raise ValueError(f"events.every = {self.every} steps is out of range: valid is >= 1")
        gaps = {}
        for name in ("bond_gap", "wall_gap"):
            value = getattr(self, name)
            if value is not None:
                gap = finite(f"events.{name}", value, "m")
                if gap < 0:
                    raise ValueError(f"events.{name} = {gap} m is out of range: valid is >= 0 m")
                value = gap
            gaps[name] = value
        speed = finite("events.glide_speed", self.glide_speed, "m/s")
        if speed <= 0:
            raise ValueError(f"events.glide_speed = {speed} m/s is out of range: valid is > 0 m/s")
        window = int(self.cause_window)
        if window < 1 or window != self.cause_window:
            raise ValueError(
                f"events.cause_window = {self.cause_window} observations is out of range: "
                "valid is an integer >= 1"
            )
        extra = {} if window == 2 else {"cause_window": window}
        return {"every": every, **gaps, "glide_speed": speed, **extra}


class ContactGraph:
    """Contacts of a state: ``pairs`` (M, 2) particle indices with their ``gaps`` and
    centre ``distances`` (m), ``wall_pairs`` (K, 2) [particle index, wall index] with
    ``wall_gaps``; per particle ``coordination`` (particle contacts), ``clusters``
    (label = smallest particle id of the cluster) and ``attached``; every cluster's
    ``cluster_labels`` and ``cluster_sizes`` (isolated particles included)."""

    def __init__(self, data: dict[str, Any], domain: dict[str, Any]) -> None:
        self.pairs: NDArray[np.int64] = np.asarray(data["pairs"], dtype=np.int64).reshape(-1, 2)
        self.gaps: NDArray[np.float64] = np.asarray(data["gaps"])
        self.distances: NDArray[np.float64] = np.asarray(data["distances"])
        self.wall_pairs: NDArray[np.int64] = np.asarray(data["wall_pairs"], dtype=np.int64).reshape(
            -1, 2
        )
        self.wall_gaps: NDArray[np.float64] = np.asarray(data["wall_gaps"])
        self.coordination: NDArray[np.uint32] = np.asarray(data["coordination"])
        self.clusters: NDArray[np.uint64] = np.asarray(data["clusters"])
        self.cluster_labels: NDArray[np.uint64] = np.asarray(data["cluster_labels"])
        self.cluster_sizes: NDArray[np.int64] = np.asarray(data["cluster_sizes"])
        self.attached: NDArray[np.bool_] = np.asarray(data["attached"], dtype=bool)
        self.domain = domain

    @property
    def n_attached(self) -> int:
        """Number of attached particles."""
        return int(self.attached.sum())

    @property
    def n_clusters(self) -> int:
        """Number of clusters of two particles or more."""
        return int((self.cluster_sizes >= 2).sum())

    def coordination_histogram(self) -> NDArray[np.float64]:
        """Fraction of particles with 0, 1, 2, … particle contacts."""
        if self.coordination.size == 0:
            return np.zeros(0)
        counts = np.bincount(self.coordination.astype(np.int64))
        return counts / self.coordination.size

    def __len__(self) -> int:
        return int(self.coordination.size)

    def __repr__(self) -> str:
        return (
            f"ContactGraph({len(self)} particles, {len(self.pairs)} particle contacts, "
            f"{len(self.wall_pairs)} wall contacts, {self.n_attached} attached, "
            f"{self.n_clusters} clusters)"
        )


def _positions(positions: Any) -> NDArray[np.float64]:
    x = np.ascontiguousarray(positions, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3:
        raise ValueError(f"positions must have shape (N, 3) in m, got {x.shape}")
    return x


def _trajectories(positions: Any) -> NDArray[np.float64]:
    x = np.ascontiguousarray(positions, dtype=np.float64)
    if x.ndim != 3 or x.shape[2] != 3:
        raise ValueError(f"positions must have shape (frames, particles, 3), got {x.shape}")
    return x


def _radii(radii: Any, n: int) -> NDArray[np.float64]:
    try:
        r = np.ascontiguousarray(np.broadcast_to(np.asarray(radii, dtype=np.float64), (n,)))
    except ValueError:
        raise ValueError(f"radii must be one radius or {n} radii (m)") from None
    if not (np.isfinite(r).all() and (r > 0).all()):
        raise ValueError("radii are out of range: valid is finite and > 0 m")
    return r


def _gap(name: str, value: float | None) -> float | None:
    if value is None:
        return None
    gap = finite(name, value, "m")
    if gap < 0:
        raise ValueError(f"{name} = {gap} m is out of range: valid is >= 0 m")
    return gap


def contacts(
    positions: Any,
    radii: Any,
    *,
    domain: Domain | None = None,
    walls: Sequence[Wall] = (),
    bond_gap: float | None = None,
    wall_gap: float | None = None,
    ids: Any = None,
) -> ContactGraph:
    """Contact graph of spheres at ``positions`` (N, 3) m with ``radii`` (N,) m (or one
    radius) in ``domain`` (periodic axes by the minimum image; None: an open box), touching
    ``walls``. Gaps in m (default 0: touching or overlapping; ``wall_gap`` defaults to
    ``bond_gap``). Clusters are labelled by the smallest of ``ids`` (default 0..N-1)."""
    x = _positions(positions)
    r = _radii(radii, len(x))
    if domain is not None:
        dom = domain.to_config()
    else:  # an open box around the spheres
        lo = (x - 2 * r[:, None]).min(axis=0) if len(x) else np.zeros(3)
        hi = (x + 2 * r[:, None]).max(axis=0) if len(x) else np.ones(3)
        dom = {"lo": lo.tolist(), "hi": hi.tolist(), "periodic": [False] * 3}
    data = _core.contacts(
        x,
        r,
        json.dumps(dom),
        json.dumps([w.to_config() for w in walls]),
        _gap("bond_gap", bond_gap),
        _gap("wall_gap", wall_gap),
        None if ids is None else np.ascontiguousarray(ids, dtype=np.uint64),
    )
    return ContactGraph(data, dom)


def slab_profiles(
    positions: Any,
    radii: Any,
    graph: ContactGraph,
    *,
    axis: int = 2,
    lo: float,
    hi: float,
    width: float = 5e-6,
    area: float | None = None,
) -> dict[str, NDArray[Any]]:
    """Profiles in slabs of ``width`` (m) from ``lo`` to ``hi`` (m) along ``axis``: slab
    ``centre``, mean centre–centre ``contact_distance`` of contacts whose midpoint is in the
    slab (m), mean ``coordination`` of particles whose centre is in it, ``solid_fraction``
    (exact sphere–slab volumes over the cross-section ``area``, m², default the graph's
    domain's). NaN where a slab holds no contact or particle."""
    x = _positions(positions)
    r = _radii(radii, len(x))
    if axis not in (0, 1, 2):
        raise ValueError(f"axis = {axis} is out of range: valid is 0, 1 or 2")
    return dict(
        _core.slab_profiles(
            x,
            r,
            json.dumps(graph.domain),
            np.ascontiguousarray(graph.pairs, dtype=np.int64).reshape(-1, 2),
            np.ascontiguousarray(graph.coordination, dtype=np.uint32),
            int(axis),
            finite("lo", lo, "m"),
            finite("hi", hi, "m"),
            finite("width", width, "m"),
            None if area is None else finite("area", area, "m^2"),
        )
    )


def solid_fraction(
    positions: Any,
    radii: Any,
    lo: Sequence[float],
    hi: Sequence[float],
    domain: Domain | None = None,
) -> float:
    """Solid volume fraction of the box [lo, hi] (m): the exact volume of every sphere
    inside it (imaged across ``domain``'s periodic faces) over the box volume. Uses exact
    sphere–slab volumes when the box spans the periodic cross-section on two axes, else
    sphere–box volumes (exact cross-sections, quadrature in height, relative error < 1e-12);
    :func:`solid_fraction_method` says which."""
    return solid_fraction_method(positions, radii, lo, hi, domain)[0]


def solid_fraction_method(
    positions: Any,
    radii: Any,
    lo: Sequence[float],
    hi: Sequence[float],
    domain: Domain | None = None,
) -> tuple[float, str]:
    """:func:`solid_fraction` and the method used (``"slab along axis k"`` or ``"box"``)."""
    x = _positions(positions)
    r = _radii(radii, len(x))
    lo3 = [finite(f"lo[{k}]", v, "m") for k, v in enumerate(lo)]
    hi3 = [finite(f"hi[{k}]", v, "m") for k, v in enumerate(hi)]
    if len(lo3) != 3 or len(hi3) != 3:
        raise ValueError("lo and hi need 3 components (m)")
    dom = None if domain is None else json.dumps(domain.to_config())
    phi, method = _core.solid_fraction(x, r, lo3, hi3, dom)
    return float(phi), str(method)


def backwash_efficiency(n_attached: Any) -> NDArray[np.float64]:
    """η(t) = 1 − N_attached(t)/N_attached(0) of a series of attached counts (SPEC §8)."""
    n = np.ascontiguousarray(n_attached, dtype=np.float64).reshape(-1)
    return np.asarray(_core.backwash_efficiency(n))


def events_table(data: dict[str, Any]) -> NDArray[np.void]:
    """An event table (structured array of :data:`EVENT_DTYPE`) from columns with integer
    ``kind`` codes."""
    codes = np.asarray(data["kind"], dtype=np.int64)
    table = np.zeros(codes.size, dtype=EVENT_DTYPE)
    names = np.asarray(EVENT_KINDS)
    if codes.size and (codes.min() < 0 or codes.max() >= len(EVENT_KINDS)):
        raise ValueError(f"event kind codes must be 0..{len(EVENT_KINDS) - 1}")
    for field in ("time", "step", "particle", "other", "gap"):
        table[field] = np.asarray(data[field])
    # logs written before attachments were attributed have no cause
    table["partner"] = np.asarray(data["partner"]) if "partner" in data else -1
    table["partner_time"] = np.asarray(data["partner_time"]) if "partner" in data else np.nan
    table["kind"] = names[codes] if codes.size else []
    return table


def read_events(path: str | os.PathLike[str]) -> NDArray[np.void]:
    """The ``/events`` of a run file as an event table (empty when it logged none)."""

    from .results import readable

    with readable(path) as f:
        if "events" not in f:
            return np.zeros(0, dtype=EVENT_DTYPE)
        g = f["events"]
        names = str(g["kind"].attrs["names"]).split(",")
        if tuple(names) != EVENT_KINDS[: len(names)]:
            raise ValueError(f"{os.fspath(path)}: unknown event kinds {names}")
        columns = ("time", "step", "kind", "particle", "other", "gap", "partner", "partner_time")
        return events_table({k: g[k][()] for k in columns if k in g})


def event_counts(
    events: NDArray[np.void], bins: int | Sequence[float] | None = None
) -> dict[str, Any]:
    """Number of events of each kind; with ``bins`` (a count or time edges in s, as for
    ``numpy.histogram``), counts per time bin for each kind plus the ``"edges"``."""
    kinds = events["kind"]
    if bins is None:
        return {k: int((kinds == k).sum()) for k in EVENT_KINDS}
    times = events["time"]
    if isinstance(bins, int):
        span = (float(times.min()), float(times.max())) if times.size else (0.0, 1.0)
        edges = np.histogram_bin_edges(times, bins=bins, range=span)
    else:
        edges = np.asarray(bins, dtype=np.float64)
        if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
            raise ValueError("bins must be a count or increasing time edges (s)")
    out: dict[str, Any] = {k: np.histogram(times[kinds == k], bins=edges)[0] for k in EVENT_KINDS}
    out["edges"] = edges
    return out


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a binomial fraction k/n (``z`` = 1.96: 95 %); (0, 1)
    when n = 0."""
    if n == 0:
        return (0.0, 1.0)
    return _core.wilson_interval(int(k), int(n), float(z))


def msd(positions: Any, lags: Sequence[int], domain: Domain | None = None) -> NDArray[np.float64]:
    """Mean-squared displacement per axis (m², one row per lag) of trajectories
    ``positions`` of shape (frames, particles, 3) (m; the same particles in the same order
    in every frame, e.g. sorted by id), over every particle and origin; ``lags`` in frames
    (1 to frames − 1). Jumps across ``domain``'s periodic faces are removed first (valid
    while a particle moves less than half a period between frames)."""
    x = _trajectories(positions)
    dom = None if domain is None else json.dumps(domain.to_config())
    return np.asarray(_core.msd(x, [int(v) for v in lags], dom))


@dataclass(frozen=True)
class DiffusionFit:
    """A diffusion coefficient fitted to a mean-squared displacement (SI units)."""

    #: D, m²/s: the slope of MSD(t) = 2kDt + c over 2k (k axes summed).
    coefficient: float
    #: Standard error of D over ``groups`` disjoint groups of particles, m²/s.
    std_error: float
    #: The intercept c, m² (a position noise or the ballistic start).
    intercept: float
    #: Groups of particles the error is from (particle k in group k mod groups).
    groups: int


def diffusion_coefficient(
    positions: Any,
    frame_dt: float,
    lags: Sequence[int],
    axes: Sequence[int] = (0, 1, 2),
    domain: Domain | None = None,
) -> DiffusionFit:
    """D from the least-squares line through the MSD of ``positions`` (frames, particles,
    3; frames ``frame_dt`` s apart) at ``lags`` (frames, at least two distinct), summing
    the ``axes`` (e.g. ``(2,)`` normal to a wall at z); the error is that of the same fit
    over up to 10 groups of particles (at least 2 particles)."""
    x = _trajectories(positions)
    dom = None if domain is None else json.dumps(domain.to_config())
    fit = _core.diffusion_coefficient(
        x, finite("frame_dt", frame_dt, "s"), [int(v) for v in lags], [int(a) for a in axes], dom
    )
    return DiffusionFit(**fit)


def collector_efficiency(
    attached: int, released: int, area_ratio: float = 1.0, confidence: float = 0.95
) -> tuple[float, float, float]:
    """Single-collector efficiency η = area_ratio · attached/released and its Wilson
    interval at ``confidence``: ``(eta, lower, upper)``. ``area_ratio`` is the release
    area over the collector's projected area (1 when the particles are released over
    it)."""
    return _core.collector_efficiency(
        int(attached), int(released), finite("area_ratio", area_ratio, "1"), float(confidence)
    )


def attributed(
    events: NDArray[np.void],
    kinds: Sequence[str] = ("attach_primary", "secondary_to_primary"),
    walls_only: bool = True,
) -> dict[str, Any]:
    """How many of the attachments of ``kinds`` (by default those into the primary
    minimum; ``walls_only``: at a wall, ``other`` ≥ 0) followed a particle contact that
    began within the cause window (:class:`Events`): ``n``, ``caused``, ``fraction`` and
    its 95 % Wilson interval ``interval`` (SPEC §9.1: collisions push particles over the
    wall's barrier)."""
    sel = np.isin(events["kind"], list(kinds))
    if walls_only:
        sel &= events["other"] >= 0
    n = int(sel.sum())
    k = int((events["partner"][sel] >= 0).sum())
    return {
        "n": n,
        "caused": k,
        "fraction": k / n if n else float("nan"),
        "interval": wilson_interval(k, n),
    }
