"""Building blocks the study cases (``cases/*.py``) share: the study's particle
materials, a step from the stability bounds, the passages ("throats") of a geometry and
whether deposits block them, and the summary file.

Long runs: every case writes its runs through :func:`output`, which checkpoints with every
frame and, when the case runs with ``--resume`` (:data:`RESUME`), continues each run whose
file exists and is unfinished and skips each finished one. With ``--carry DIR``
(:data:`CARRY`) each run also keeps a compact compressed copy of its latest checkpoint in
``DIR`` (:func:`pack`: everything but the frames, xz-compressed), finished runs too, so
that the case's summary can be written elsewhere; on a machine where the run's file is
missing, ``--resume --carry DIR`` continues from that copy (:func:`unpack`; a finished
run is then taken as it ended). The continued file holds the frames from the restart on,
and the whole run's tables and events. Remove ``DIR`` once the case has finished and its
summary is kept.

A throat is the narrowest open channel between two neighbouring pillars of a row (or the
pore itself); it is **blocked** when, at some cross-section along it, particles cover at
least :data:`BLOCKED_AREA_FRACTION` of its open area (circle cuts of the spheres with the
cross-section, clipped to the throat's width).
"""

from __future__ import annotations

import itertools
import json
import math
import os
from collections.abc import Callable, Sequence
from contextvars import ContextVar
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import materials
from .fluid import Coupling
from .materials import Material
from .simulation import Output

if TYPE_CHECKING:
    from .geometry import Geometry, Region
    from .simulation import Simulation

#: Whether the cases' runs continue their existing files (set by ``colloidem run CASE.py
#: --resume`` and ``python cases/X.py --resume`` through :func:`colloidem.sweep.run_case`).
RESUME: ContextVar[bool] = ContextVar("colloidem_studies_resume", default=False)


def conditions(path: str | os.PathLike[str], study: str) -> dict[str, Any]:
    """A study's own inputs (SPEC §10) from the conditions file ``path``
    (``cases/conditions.toml``): the table ``study``, with its ``departures`` (each
    ``input``, the ``value`` used, the ``study``'s value and the ``reason``)."""
    import tomllib

    with open(path, "rb") as f:
        table = tomllib.load(f)
    if study not in table:
        raise ValueError(f"{path}: no study {study!r} (defined: {sorted(table)})")
    result: dict[str, Any] = dict(table[study])
    result.setdefault("departures", [])
    return result


#: Whether the cases' runs replace existing files (``--overwrite``); without it (and
#: without :data:`RESUME`) a run into an existing file is refused.
OVERWRITE: ContextVar[bool] = ContextVar("colloidem_studies_overwrite", default=False)

#: ``(output folder, carry folder)`` while a case runs with ``--carry`` (see the module
#: documentation): a run file ``output folder/REL`` is carried as ``carry folder/REL.xz``.
CARRY: ContextVar[tuple[Path, Path] | None] = ContextVar("colloidem_studies_carry", default=None)


#: The study names of ``cases/conditions.toml``, in SPEC §9's order, with their titles.
STUDY_TITLES = {
    "clogging_topologies": "1 clogging",
    "pore_backwash": "2 backwash",
    "temperature": "3 temperature",
    "soft_cake": "4 soft cake",
}


def departures_table(path: str | os.PathLike[str]) -> str:
    """The departures of every study of the conditions file ``path`` from the study's own
    inputs, as a Markdown table (study, size, input, value used, study's value, reason):
    what the validation report prints."""
    import tomllib

    with open(path, "rb") as f:
        table = tomllib.load(f)
    lines = [
        "| study | size | input | used | study's | reason |",
        "|---|---|---|---|---|---|",
    ]
    for study, title in STUDY_TITLES.items():
        for size, key in (("full", "departures"), ("quick", "quick_departures")):
            for d in table.get(study, {}).get(key, []):
                cells = [title, size, d["input"], d["value"], d["study"], d["reason"]]
                text = [f"{c:g}" if isinstance(c, float) else str(c) for c in cells]
                lines.append("| " + " | ".join(t.replace("|", "/") for t in text) + " |")
    return "\n".join(lines) + "\n"


def output(path: str | os.PathLike[str], every: float, **kw: Any) -> Output:
    """The cases' run output: a frame, the fluid's fields and a checkpoint every ``every``
    s (a killed run loses at most one interval), continuing the file's run with
    :data:`RESUME` (a finished one is left as it is: its run is a no-op that takes the
    simulation to its end state), carried with :data:`CARRY`; ``kw`` as for
    :class:`colloidem.Output`."""
    kw.setdefault("fluid_every", every)
    carry = CARRY.get()
    if carry is not None:
        packed = carried_path(path, *carry)
        if RESUME.get() and not Path(path).exists() and packed.exists():
            unpack(packed, path)
        kw["after_checkpoint"] = lambda p: _carry(p, packed)
    return Output(
        path,
        every=every,
        checkpoint_every=every,
        resume=RESUME.get(),
        overwrite=OVERWRITE.get(),
        **kw,
    )


def carried_path(
    path: str | os.PathLike[str], out: str | os.PathLike[str], carry: str | os.PathLike[str]
) -> Path:
    """Where the run file ``path`` in the output folder ``out`` is carried in ``carry``."""
    try:
        rel = Path(path).resolve().relative_to(Path(out).resolve())
    except ValueError:
        raise ValueError(f"{path}: a carried run's file must lie inside {out}") from None
    return Path(carry) / f"{rel}.xz"


def _carry(path: str, packed: Path) -> None:
    """After a checkpoint of a carried run: its packed copy."""
    pack(path, packed)


def pack(path: str | os.PathLike[str], dest: str | os.PathLike[str]) -> bool:
    """Writes ``dest``: the run file ``path`` without its frames (its configuration, run
    record, tables, events and last checkpoint, whose record of the file's frames is set
    to none), xz-compressed, replaced atomically. Returns whether the run has finished.
    The file is read from a byte copy taken after its checkpoint was flushed (the writer
    keeps it open and locked)."""
    import lzma
    import shutil
    import tempfile

    import h5py

    from .simulation import stored_session

    dest = Path(dest)
    with tempfile.TemporaryDirectory() as tmp:
        copy, slim = Path(tmp) / "copy.h5", Path(tmp) / "slim.h5"
        shutil.copyfile(path, copy)
        finished = bool(stored_session(copy).get("finished"))
        with h5py.File(copy, "r") as src, h5py.File(slim, "w") as dst:
            for k, v in src.attrs.items():
                dst.attrs[k] = v
            for name in src:
                if name in ("frames", "checkpoint_next"):
                    continue
                src.copy(src[name], dst, name)
            dst.create_group("frames")
            ckpt = dst["checkpoint"]
            layout = json.loads(ckpt.attrs["layout"])
            layout["frames"] = 0
            ckpt.attrs["layout"] = json.dumps(layout)
        dest.parent.mkdir(parents=True, exist_ok=True)
        part = dest.with_name(dest.name + ".part")
        with open(slim, "rb") as f, lzma.open(part, "wb", preset=6) as z:
            shutil.copyfileobj(f, z)
        part.replace(dest)
    return finished


def unpack(src: str | os.PathLike[str], path: str | os.PathLike[str]) -> None:
    """Writes the run file ``path`` from a copy :func:`pack` wrote (never over an existing
    file): continuing it (``resume``) takes the run on from the packed checkpoint."""
    import lzma
    import shutil

    path = Path(path)
    if path.exists():
        raise ValueError(f"{path} exists: a carried run is unpacked only where its file is missing")
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_name(path.name + ".part")
    with lzma.open(src, "rb") as z, open(part, "wb") as f:
        shutil.copyfileobj(z, f)
    part.replace(path)


#: Area fraction of a throat's cross-section covered by particles above which it is blocked.
BLOCKED_AREA_FRACTION = 0.5


def polystyrene(
    kind: str = "aps",
    *,
    young: float = 3.6e6,
    poisson: float = 0.45,
    restitution: float = 0.6,
    friction: float = 0.5,
    rolling_friction: float = 0.01,
    density: float = 1000.0,
    **changes: Any,
) -> Material:
    """The study's polystyrene (SPEC §4): Y = 3.6e6 Pa (the study's 1000× reduced modulus
    that allows a larger step), ν = 0.45, e = 0.6, μ = 0.5, μ_r = 0.01, ρ = 1000 kg/m³;
    any other number via ``changes`` (e.g. ``zeta=-37e-3``)."""
    return materials.get(kind).with_(
        young=young,
        poisson=poisson,
        restitution=restitution,
        friction=friction,
        rolling_friction=rolling_friction,
        density=density,
        **changes,
    )


def study_polystyrene(conditions: dict[str, Any], kind: str = "aps", **changes: Any) -> Material:
    """:func:`polystyrene` with a study's own mechanical inputs (``conditions``, as
    :func:`conditions` reads them: ``particle_young``, ``poisson``, ``restitution``,
    ``friction``, ``rolling_friction``); any other number via ``changes``."""
    c = conditions
    return polystyrene(
        kind,
        young=c["particle_young"],
        poisson=c["poisson"],
        restitution=c["restitution"],
        friction=c["friction"],
        rolling_friction=c["rolling_friction"],
        **changes,
    )


def stable_dt(build: Callable[[float], Simulation], speed: float, fraction: float = 0.5) -> float:
    """``fraction`` of the stable step (s) of the simulation ``build(dt)`` makes, for
    impacts at ``speed`` (m/s); the probe is built with a step far below any bound."""
    probe = build(1e-12)
    return fraction * float(probe.suggest_timestep(speed=speed)["stable"])


#: Fluid step of the studies: the time the fastest mean flow of the run takes to cross
#: this fraction of a cell.
INTERVAL_CFL = 0.1
#: How the studies' voidage and exchange smoothing is integrated (see
#: :class:`colloidem.Coupling`).
SMOOTHING_SCHEME = "implicit"
#: Fluid steps at least per ramp or hold of a run's imposed schedule.
STEPS_PER_SCHEDULE_CHANGE = 20


def numerics(seed: int, coupling_cfl: float = INTERVAL_CFL) -> dict[str, Any]:
    """The numerical parameters every case takes (``--set``), for the convergence table:
    ``seed`` (the feed's random placement; default the case's ``seed``),
    ``dt_fraction`` (the step as a fraction of the stable bound, :func:`stable_dt`) and
    ``coupling_cfl`` (the fluid step, :func:`coupling_every`; default ``coupling_cfl``, a
    case's production interval where its convergence table asks for a finer one)."""
    from .sweep import Parameter

    return {
        "seed": Parameter(float(seed), "1", valid=(0, 2**32), doc="random seed of the feed"),
        "dt_fraction": Parameter(
            0.5, "1", valid=(1e-3, 1.0), doc="DEM step as a fraction of the stable bound"
        ),
        "coupling_cfl": Parameter(
            coupling_cfl,
            "1",
            valid=(1e-3, 1.0),
            doc="fluid step: the fastest mean flow crosses this fraction of a cell",
        ),
    }


def coupling_every(
    dt: float, cell: float, speed: float, changes: float | None = None, cfl: float | None = None
) -> int:
    """DEM steps of ``dt`` (s) per fluid step so that the run's fastest mean flow
    ``speed`` (m/s) moves :data:`INTERVAL_CFL` of a ``cell`` (m) per fluid step: the
    voidage and exchange the fluid sees lag the particles by at most that, and the
    fluid, implicit in its viscous and exchange terms, follows the slowly changing
    deposit quasi-steadily (Re ≪ 1). ``changes`` (s): the shortest ramp or hold of the
    run's imposed schedule, resolved by :data:`STEPS_PER_SCHEDULE_CHANGE` fluid steps (the
    quick pressure steps' permeance drifted 12 % with 5 fluid steps per ramp, 3.6 % with
    a fluid step every 2 τ_p).

    The particle relaxation time τ_p is no bound: between exchanges each particle feels
    the held drag and pressure force linearly in its own velocity, applied exactly by the
    integrator, and refreshed where it moves (``colloidem_fluid::coupling``). Settling
    reaches Stokes within 1 % and hindered settling Richardson–Zaki within 1 % at 40 τ_p
    (``crates/fluid/tests/settling.rs``). What bounds the interval is the deposit: the
    quick 300 mbar gel cake's flux at 0.1 of a cell per fluid step is within 4 % of the
    mean of its runs at 0.01 and 0.02 (which differ by 2.4 % among themselves), and the
    cake compacts beyond (−8 % at 0.15, −17 % at 0.2, measured before the feed entered
    with its flow; the hard cake within 0.5 % up to 0.2), ``tests/test_studies.py``. At
    the studies' filtration speeds this is 30–80 τ_p; at the backwash's 450 mm/s about
    one τ_p. ``cfl`` replaces :data:`INTERVAL_CFL` (a convergence study)."""
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"speed = {speed!r} m/s: the run's fastest mean flow must be > 0")
    t = (INTERVAL_CFL if cfl is None else cfl) * cell / speed
    if changes is not None:
        if not (changes > 0 and math.isfinite(changes)):
            raise ValueError(f"changes = {changes!r} s: the shortest schedule change must be > 0")
        t = min(t, changes / STEPS_PER_SCHEDULE_CHANGE)
    return max(1, int(t / dt))


def shortest_change(schedule: Sequence[tuple[float, float]], time_scale: float = 1.0) -> float:
    """The shortest ramp or hold (s) of a schedule [(t s, value)], times ``time_scale``:
    the ``changes`` of :func:`coupling_every`."""
    return time_scale * min(b[0] - a[0] for a, b in itertools.pairwise(schedule))


def coupling(
    dt: float,
    cell: float,
    *,
    speed: float,
    changes: float | None = None,
    min_voidage: float = 0.1,
    smoothing_cells: float = 1.0,
    smoothing_scheme: str | None = None,
    cfl: float | None = None,
    follow_inlet: bool = False,
) -> Coupling:
    """The studies' coupling: Gidaspow drag, divided voidage smoothed over
    ``smoothing_cells`` × ``cell`` (m), a fluid step every :func:`coupling_every` DEM
    steps of ``dt`` (s) for the run's fastest mean flow ``speed`` (m/s) and shortest
    schedule change ``changes`` (s); ``cfl`` as for :func:`coupling_every`. With
    ``follow_inlet`` the same rule follows the inlet's schedule as it goes (the fluid
    step of the current inlet speed, at most ``changes``/:data:`STEPS_PER_SCHEDULE_CHANGE`;
    :class:`colloidem.Coupling`)."""
    follow = None
    if follow_inlet:
        if changes is None:
            raise ValueError("follow_inlet needs the schedule's shortest change (changes, s)")
        follow = (INTERVAL_CFL if cfl is None else cfl, changes / STEPS_PER_SCHEDULE_CHANGE)
    return Coupling(
        every=coupling_every(dt, cell, speed, changes, cfl),
        drag="gidaspow",
        voidage="divided",
        smoothing_length=smoothing_cells * cell,
        smoothing_scheme=smoothing_scheme or SMOOTHING_SCHEME,
        min_voidage=min_voidage,
        follow_inlet=follow,
    )


def throats(geom: Geometry) -> list[Region]:
    """The throats of a built geometry: per pillar row the gaps between pillars across y
    (microchannel arrays; a straight array's channels run its full length), or the pore."""
    p = geom.parameters
    lo, hi = geom.domain.lo, geom.domain.hi
    if geom.name == "single_pore":
        assert geom.clog_region is not None
        return [geom.clog_region]
    if not geom.name.startswith("microchannel_array"):
        raise ValueError(f"{geom.name}: throats are defined for microchannel arrays and pores")
    w, s = p["passage_width"], p["pillar_width"]
    pitch = w + s
    x0 = p["feed_length"]
    out: list[Region] = []
    if p["topology"] == "straight":
        length = p["rows"] * pitch
        for j in range(p["passages"]):
            y0 = (j + 0.5) * pitch + 0.5 * s
            out.append(((x0, y0, lo[2]), (x0 + length, y0 + w, hi[2])))
        return out
    for i in range(p["rows"]):
        xc = x0 + (i + 0.5) * pitch
        shift = 0.5 * pitch if (p["topology"] == "staggered" and i % 2 == 1) else 0.0
        for j in range(p["passages"]):
            y0 = ((j + 0.5) * pitch + shift + 0.5 * s) % (hi[1] - lo[1])
            out.append(((xc - 0.5 * s, y0, lo[2]), (xc + 0.5 * s, y0 + w, hi[2])))
    return out


def _band_area(yc: NDArray[np.float64], r: NDArray[np.float64], y0: float, y1: float) -> Any:
    """Area of circles (centre yc, radius r) between the lines y = y0 and y = y1."""

    def below(t: float) -> Any:
        u = np.clip((t - yc) / np.maximum(r, 1e-300), -1.0, 1.0)
        return r**2 * (u * np.sqrt(1 - u**2) + np.arcsin(u) + math.pi / 2)

    return below(y1) - below(y0)


def throat_coverage(
    geom: Geometry, positions: Any, radii: Any, samples: int = 16
) -> NDArray[np.float64]:
    """Per throat, the largest fraction of its cross-section covered by particles over
    ``samples`` cross-sections along it (periodic images across y included)."""
    x = np.asarray(positions, dtype=float).reshape(-1, 3)
    a = np.asarray(radii, dtype=float).reshape(-1)
    ly = geom.domain.hi[1] - geom.domain.lo[1]
    out = []
    for t_lo, t_hi in throats(geom):
        area = (t_hi[1] - t_lo[1]) * (t_hi[2] - t_lo[2])
        best = 0.0
        for c in np.linspace(t_lo[0], t_hi[0], samples):
            dx = x[:, 0] - c
            cut = np.abs(dx) < a
            if not cut.any():
                continue
            r = np.sqrt(a[cut] ** 2 - dx[cut] ** 2)
            covered = 0.0
            for shift in (-ly, 0.0, ly):
                covered += float(_band_area(x[cut, 1] + shift, r, t_lo[1], t_hi[1]).sum())
            best = max(best, covered / area)
        out.append(min(best, 1.0))
    return np.asarray(out)


#: Fraction of its clean-chip flow below which a throat is blocked by the flow measure.
BLOCKED_FLOW_FRACTION = 0.05


def throat_flow(geom: Geometry, fluid: dict[str, Any]) -> NDArray[np.float64]:
    """Per throat (:func:`throats`), the volume flow through its cross-section, m³/s:
    Σ ε u_x Δy Δz (superficial velocity, SPEC §5) over the fluid cells of the layer
    holding the throat's middle whose centres lie inside the throat's y–z extent
    (periodic across y). ``fluid`` is a frame's fluid (:meth:`colloidem.Run.frame`:
    ``velocity`` (nz, ny, nx, 3), ``voidage``, ``origin``, ``spacing``, ``cells``). At the
    studies' 5 µm cells a throat is a few cells wide: the flow is the resolved one."""
    origin, h = np.asarray(fluid["origin"]), np.asarray(fluid["spacing"])
    nx, ny, nz = (int(c) for c in fluid["cells"])
    u = np.asarray(fluid["velocity"])[..., 0]
    eps = np.asarray(fluid["voidage"])
    yc = origin[1] + (np.arange(ny) + 0.5) * h[1]
    zc = origin[2] + (np.arange(nz) + 0.5) * h[2]
    ly = geom.domain.hi[1] - geom.domain.lo[1]
    out = []
    for lo, hi in throats(geom):
        i = int(np.clip((0.5 * (lo[0] + hi[0]) - origin[0]) // h[0], 0, nx - 1))
        in_y = np.mod(yc - lo[1], ly) < hi[1] - lo[1]
        in_z = (zc >= lo[2]) & (zc <= hi[2])
        sel = np.ix_(in_z, in_y)
        flux = (eps[:, :, i] * u[:, :, i])[sel]
        out.append(float(flux.sum() * h[1] * h[2]))
    return np.asarray(out)


def throat_rows(geom: Geometry) -> NDArray[np.int64]:
    """Per throat (:func:`throats`), its pillar row (a straight array's channels: row 0)."""
    p = geom.parameters
    if p.get("topology") == "straight" or geom.name == "single_pore":
        return np.zeros(len(throats(geom)), dtype=np.int64)
    return np.repeat(np.arange(p["rows"]), p["passages"])


def blocked_throats(geom: Geometry, positions: Any, radii: Any) -> NDArray[np.bool_]:
    """Which throats deposits block (coverage ≥ :data:`BLOCKED_AREA_FRACTION`)."""
    return throat_coverage(geom, positions, radii) >= BLOCKED_AREA_FRACTION


def cake_resistance(
    pressure_drop: float, superficial_velocity: float, viscosity: float, membrane_resistance: float
) -> float:
    """Cake resistance R_C = Δp / (η u_s) − R_M (SPEC §5, §8), 1/m, from the pressure drop
    (Pa) and superficial velocity (m/s) across cake and membrane."""
    u = abs(superficial_velocity)
    if u == 0 or viscosity <= 0:
        raise ValueError("cake resistance needs a flow (u_s ≠ 0 m/s) and a viscosity > 0 Pa s")
    return pressure_drop / (viscosity * u) - membrane_resistance


def attempt(run: Callable[..., dict[str, Any]], *args: Any, **kwargs: Any) -> dict[str, Any]:
    """``run(*args, **kwargs)``, or ``{"failed": diagnostic}`` when its simulation blew up
    (the engine's diagnostic: step, particle and cause; the run's file keeps everything it
    wrote), so that one run that blows up does not stop a study's other runs. Any other
    error is raised."""
    try:
        return run(*args, **kwargs)
    except ValueError as e:
        if "blew up at step" not in str(e):
            raise
        return {"failed": str(e)}


def write_summary(out: Path, summary: dict[str, Any]) -> dict[str, Any]:
    """Writes ``summary.json`` (SI units) in ``out``; returns the summary as plain JSON
    types (numpy numbers converted), which is what a case's ``run`` returns."""
    out.mkdir(parents=True, exist_ok=True)
    text = json.dumps(summary, indent=2, default=_plain)
    path = out / "summary.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(text)
    tmp.replace(path)
    result: dict[str, Any] = json.loads(text)
    return result


def _plain(x: Any) -> Any:
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"{type(x).__name__} is not JSON")
