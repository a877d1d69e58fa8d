"""Figures (matplotlib, Agg when no display): the geometry with particles (top and side
views), snapshots coloured by attached / cluster / speed, and the analysis quantities of
SPEC §8 — pressure drop and superficial velocity against time, backwash efficiency against
velocity, coordination distribution, slab profiles, event counts.

Every figure has one style (:data:`STYLE`, :func:`figure`), axes labelled with their
units ("(–)" for a fraction or ratio) and constrained layout, so its labels stay inside
a plain ``savefig``."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .geometry import Geometry
    from .results import Run


def _plt() -> Any:
    import matplotlib

    if not os.environ.get("DISPLAY") and matplotlib.get_backend().lower() != "agg":
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: The figures' style (matplotlib rc parameters): type sizes for a journal column, a
#: light grid, the resolution of saved files.
STYLE: dict[str, Any] = {
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "legend.fontsize": 8,
    "legend.framealpha": 0.85,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "lines.linewidth": 1.5,
    "lines.markersize": 4,
    "savefig.dpi": 150,
}

#: Label of a dimensionless axis quantity's unit.
DIMENSIONLESS = "–"


@contextlib.contextmanager
def style() -> Iterator[None]:
    """The block draws in :data:`STYLE`."""
    with _plt().rc_context(STYLE):
        yield


def figure(nrows: int = 1, ncols: int = 1, **kw: Any) -> tuple[Figure, Any]:
    """A figure in :data:`STYLE` with constrained layout and its axes (``plt.subplots``
    arguments)."""
    plt = _plt()
    with style():
        return plt.subplots(nrows, ncols, layout="constrained", **kw)  # type: ignore[no-any-return]


def axis_label(quantity: str, unit: str | None) -> str:
    """``"pressure drop (Pa)"``; a unit of ``"1"`` or ``""`` is shown as "(–)", None
    omits it."""
    if unit is None:
        return quantity
    return f"{quantity} ({DIMENSIONLESS if unit in ('1', '') else unit})"


def save(fig: Figure, path: str | None) -> Figure:
    """Saves to ``path`` if given and then releases the figure from pyplot (scripts draw
    hundreds); the returned figure can still be saved again."""
    if path is not None:
        with style():
            fig.savefig(path)
        _plt().close(fig)
    return fig


def _wall_patches(ax: Axes, geom: Geometry, view: str) -> None:
    """Draws the walls projected on the view's plane ("top": x–y, "side": x–z)."""
    from matplotlib.patches import Polygon, Rectangle
    from matplotlib.ticker import FuncFormatter

    a, b = (0, 1) if view == "top" else (0, 2)
    lo, hi = geom.domain.lo, geom.domain.hi
    for w in geom.walls:
        shape = w.shape_config()
        kind, s = next(iter(shape.items()))
        if kind == "SolidBox":
            ax.add_patch(
                Rectangle(
                    (s["lo"][a], s["lo"][b]),
                    s["hi"][a] - s["lo"][a],
                    s["hi"][b] - s["lo"][b],
                    color="0.55",
                    alpha=0.9 if view == "top" else 0.35,
                )
            )
        elif kind == "Pillar":
            axis = s["axis"]
            others = [k for k in range(3) if k != axis]
            box_lo, box_hi = [0.0] * 3, [0.0] * 3
            box_lo[axis], box_hi[axis] = s["from"], s["to"]
            for k, c, h in zip(others, s["centre"], s["half_width"], strict=True):
                box_lo[k], box_hi[k] = c - h, c + h
            ax.add_patch(
                Rectangle(
                    (box_lo[a], box_lo[b]),
                    box_hi[a] - box_lo[a],
                    box_hi[b] - box_lo[b],
                    color="0.55",
                    alpha=0.9 if view == "top" else 0.35,
                )
            )
        elif kind == "Plane":
            n = np.asarray(s["normal"], dtype=float)
            p = np.asarray(s["point"], dtype=float)
            if abs(n[a]) > 0.99:
                ax.axvline(p[a], color="0.3", lw=2)
            elif abs(n[b]) > 0.99:
                ax.axhline(p[b], color="0.3", lw=2)
        elif kind == "Cylinder":
            from matplotlib.patches import Circle

            base = s["base"]
            ax.add_patch(Circle((base[a], base[b]), s["radius"], color="0.55"))
        elif kind == "Sphere":
            from matplotlib.patches import Circle

            centre = s["centre"]
            ax.add_patch(Circle((centre[a], centre[b]), s["radius"], color="0.55"))
        elif kind == "Mesh":
            v = np.asarray(s["vertices"], dtype=float)
            for tri in s["triangles"]:
                ax.add_patch(Polygon(v[tri][:, [a, b]], closed=True, color="0.55", alpha=0.15))
    for z in geom.porous:
        ax.add_patch(
            Rectangle(
                (z.lo[a], z.lo[b]),
                z.hi[a] - z.lo[a],
                z.hi[b] - z.lo[b],
                fill=False,
                hatch="//",
                color="tab:brown",
                label="membrane",
            )
        )
    for region, color, label in (
        (geom.feed_region, "tab:green", "feed"),
        (geom.outlet_region, "tab:red", "outlet"),
    ):
        if region is None:
            continue
        r_lo, r_hi = region
        ax.add_patch(
            Rectangle(
                (r_lo[a], r_lo[b]),
                r_hi[a] - r_lo[a],
                r_hi[b] - r_lo[b],
                fill=False,
                ls="--",
                color=color,
                label=label,
            )
        )
    ax.set_xlim(lo[a], hi[a])
    ax.set_ylim(lo[b], hi[b])
    ax.set_aspect("equal")
    ax.grid(False)
    microns = FuncFormatter(lambda v, _: f"{v * 1e6:g}")
    ax.xaxis.set_major_formatter(microns)
    ax.yaxis.set_major_formatter(microns)
    ax.set_xlabel(f"{'xyz'[a]} (µm)")
    ax.set_ylabel(f"{'xyz'[b]} (µm)")


def _particles(
    ax: Axes, positions: Any, radii: Any, colors: Any, view: str, cmap: str = "viridis"
) -> Any:
    from matplotlib.collections import EllipseCollection

    a, b = (0, 1) if view == "top" else (0, 2)
    x = np.asarray(positions, dtype=float).reshape(-1, 3)
    r = np.asarray(radii, dtype=float).reshape(-1)
    if len(x) == 0:
        return None
    d = 2 * r
    coll = EllipseCollection(
        d, d, np.zeros_like(d), units="xy", offsets=x[:, [a, b]], offset_transform=ax.transData
    )
    if colors is None:
        coll.set_facecolor("tab:blue")
    elif np.asarray(colors).dtype.kind in "fiub" and np.ndim(colors) == 1:
        coll.set_array(np.asarray(colors, dtype=float))
        coll.set_cmap(cmap)
    else:
        coll.set_facecolor(colors)
    coll.set_edgecolor("k")
    coll.set_linewidth(0.2)
    ax.add_collection(coll)
    return coll


def draw_geometry(
    geom: Geometry,
    *,
    path: str | None = None,
    positions: Any = None,
    radii: Any = None,
    colors: Any = None,
    title: str | None = None,
    cmap: str = "viridis",
    colorbar: str | None = None,
    legend: Mapping[str, str] | None = None,
) -> Figure:
    """Top and side views of ``geom`` (axes in µm) with optional particles; ``legend``
    adds entries ``{label: colour}`` (e.g. what the particle colours mean) to the walls',
    membrane's, feed's and outlet's."""
    from matplotlib.patches import Patch

    lo, hi = geom.domain.lo, geom.domain.hi
    lx, ly, lz = (hi[k] - lo[k] for k in range(3))
    height = max(4.0, min(10.0, 2 + 6 * (ly + lz) / max(lx, 1e-300)))
    fig, (top, side) = figure(2, 1, figsize=(8, height), squeeze=True)
    with style():
        for ax, view in ((top, "top"), (side, "side")):
            _wall_patches(ax, geom, view)
            if positions is not None:
                coll = _particles(ax, positions, radii, colors, view, cmap)
                if coll is not None and colorbar and coll.get_array() is not None:
                    fig.colorbar(coll, ax=ax, label=colorbar)
            ax.set_title(f"{view} view")
        handles, labels = top.get_legend_handles_labels()
        unique = dict(zip(labels, handles, strict=True))  # one entry per membrane zone
        for label, colour in (legend or {}).items():
            unique[label] = Patch(facecolor=colour, edgecolor="k", linewidth=0.2, label=label)
        if unique:
            top.legend(list(unique.values()), list(unique), loc="upper right")
        fig.suptitle(title or geom.name)
    return save(fig, path)


def snapshot(
    geom: Geometry,
    positions: Any,
    radii: Any,
    *,
    color_by: str = "attached",
    graph: Any = None,
    velocities: Any = None,
    path: str | None = None,
    title: str | None = None,
) -> Figure:
    """Particles in the geometry coloured by ``"attached"`` (attached red, free blue,
    in the legend), ``"cluster"`` (label) or ``"speed"`` (m/s, colour bar; needs
    ``velocities``). ``graph`` is a :func:`colloidem.analysis.contacts` result (computed
    if needed)."""
    if color_by not in ("attached", "cluster", "speed"):
        raise ValueError(f"color_by = {color_by!r}: valid are 'attached', 'cluster', 'speed'")
    colors: Any
    label = None
    legend = None
    if color_by == "speed":
        if velocities is None:
            raise ValueError("color_by='speed' needs velocities (N, 3) in m/s")
        colors = np.linalg.norm(np.asarray(velocities, dtype=float), axis=1)
        label = "speed (m/s)"
    else:
        if graph is None:
            from . import analysis

            graph = analysis.contacts(positions, radii, domain=geom.domain, walls=geom.walls)
        if color_by == "attached":
            colors = np.where(np.asarray(graph.attached, dtype=bool), "tab:red", "tab:blue")
            legend = {"attached": "tab:red", "free": "tab:blue"}
        else:
            lab = np.asarray(graph.clusters)
            _, colors = np.unique(lab, return_inverse=True)
            colors = (colors % 20).astype(float)
    return draw_geometry(
        geom,
        path=path,
        positions=positions,
        radii=radii,
        colors=colors,
        title=title,
        cmap="tab20" if color_by == "cluster" else "viridis",
        colorbar=label,
        legend=legend,
    )


#: How :func:`series` shows known columns: quantity, unit shown and factor from SI.
COLUMNS: dict[str, tuple[str, str, float]] = {
    "pressure_drop": ("pressure drop Δp", "Pa", 1.0),
    "superficial_velocity": ("superficial velocity", "mm/s", 1e3),
    "kinetic_energy": ("kinetic energy", "J", 1.0),
    "max_speed": ("largest particle speed", "m/s", 1.0),
    "n_particles": ("particles", DIMENSIONLESS, 1.0),
    "n_contacts": ("contacts", DIMENSIONLESS, 1.0),
    "n_attached": ("attached particles", DIMENSIONLESS, 1.0),
    "n_clusters": ("clusters (2 or more particles)", DIMENSIONLESS, 1.0),
    "mean_voidage": ("mean voidage", DIMENSIONLESS, 1.0),
}


def series(
    run: Run,
    columns: Sequence[str] = ("pressure_drop", "superficial_velocity"),
    path: str | None = None,
) -> Figure:
    """Columns of the protocol table (or of ``/series``) against time (ms), one panel
    each, labelled with the units stored with the columns."""
    group = "protocol" if run.protocol else "series"
    table = run.protocol if run.protocol else run.series
    cols = [c for c in columns if c in table]
    if not cols:
        raise ValueError(f"none of {list(columns)} in {run.path}: present are {sorted(table)}")
    fig, axes = figure(len(cols), 1, figsize=(6, 2.2 + 1.8 * len(cols)), sharex=True, squeeze=False)
    t = table["time"]
    with style():
        for ax, c in zip(axes[:, 0], cols, strict=True):
            quantity, unit, factor = COLUMNS.get(
                c, (c.replace("_", " "), run.units.get(f"{group}/{c}", "1"), 1.0)
            )
            ax.plot(t * 1e3, table[c] * factor)
            ax.set_ylabel(axis_label(quantity, unit))
        axes[-1, 0].set_xlabel("time (ms)")
    return save(fig, path)


def backwash_efficiency(
    curves: Mapping[str, Sequence[Mapping[str, float]]], path: str | None = None
) -> Figure:
    """Backwash efficiency against velocity, one line per variant: ``{label: [{"velocity":
    m/s, "efficiency": ...}, ...]}`` (:meth:`Backwash.efficiency_by_step`)."""
    fig, ax = figure(figsize=(5.5, 4))
    with style():
        for label, pts in curves.items():
            v = [p["velocity"] * 1e3 for p in pts]
            e = [p["efficiency"] for p in pts]
            ax.plot(v, e, "o-", label=label)
        ax.set_xscale("log")
        ax.set_xlabel("backwash velocity (mm/s)")
        ax.set_ylabel(axis_label("backwash efficiency, fraction removed", "1"))
        ax.set_ylim(-0.02, 1.02)
        if curves:
            ax.legend()
    return save(fig, path)


def coordination(histograms: Mapping[str, Sequence[float]], path: str | None = None) -> Figure:
    """Coordination distributions (fraction with 0, 1, 2, ... contacts) side by side."""
    fig, ax = figure(figsize=(5.5, 4))
    n = max(len(h) for h in histograms.values()) if histograms else 0
    width = 0.8 / max(len(histograms), 1)
    with style():
        for k, (label, h) in enumerate(histograms.items()):
            ax.bar(np.arange(len(h)) + k * width, h, width=width, label=label)
        ax.set_xticks(np.arange(n) + 0.4 - width / 2, [str(i) for i in range(n)])
        ax.set_xlabel(axis_label("contacts per particle", "1"))
        ax.set_ylabel(axis_label("fraction of particles", "1"))
        if histograms:
            ax.legend()
    return save(fig, path)


#: How :func:`profiles` shows the slab quantities: quantity, unit shown, factor from SI.
PROFILE_QUANTITIES: dict[str, tuple[str, str | None, float]] = {
    "solid_fraction": ("solid fraction", DIMENSIONLESS, 1.0),
    "coordination": ("mean coordination", DIMENSIONLESS, 1.0),
    "contact_distance": ("mean contact distance", "µm", 1e6),
}


def profiles(
    slabs: Mapping[str, Mapping[str, Any]],
    what: Sequence[str] = ("solid_fraction", "coordination", "contact_distance"),
    path: str | None = None,
) -> Figure:
    """Slab profiles against the slab centre (µm) (:func:`colloidem.analysis.slab_profiles`),
    one line per label."""
    fig, axes = figure(1, len(what), figsize=(4 * len(what), 3.6), squeeze=False)
    with style():
        for ax, key in zip(axes[0], what, strict=True):
            quantity, unit, factor = PROFILE_QUANTITIES.get(key, (key.replace("_", " "), None, 1.0))
            for label, prof in slabs.items():
                ax.plot(
                    np.asarray(prof["centre"]) * 1e6,
                    np.asarray(prof[key]) * factor,
                    "o-",
                    ms=3,
                    label=label,
                )
            ax.set_xlabel("slab centre (µm)")
            ax.set_ylabel(axis_label(quantity, unit))
        if slabs:
            axes[0, 0].legend()
    return save(fig, path)


def event_counts(events: Any, bins: int = 20, path: str | None = None) -> Figure:
    """Events per kind against time (a histogram of their times per kind)."""
    fig, ax = figure(figsize=(6, 4))
    with style():
        if len(events):
            t = np.asarray(events["time"], dtype=float)
            edges = np.linspace(t.min(), t.max() + 1e-300, bins + 1)
            for kind in np.unique(events["kind"]):
                sel = events["kind"] == kind
                counts, _ = np.histogram(t[sel], bins=edges)
                ax.step(edges[:-1] * 1e3, np.cumsum(counts), where="post", label=str(kind))
            ax.legend()
        ax.set_xlabel("time (ms)")
        ax.set_ylabel(axis_label("events so far", "1"))
    return save(fig, path)


def _fluid_speed_slice(fluid: Mapping[str, Any], view: str) -> tuple[Any, list[float]] | None:
    """The fluid speed |u| (m/s) on the grid's middle plane normal to the view (top:
    z, side: y) and its extent (m) on the view's axes, or None without a velocity."""
    u = fluid.get("velocity")
    if u is None:
        return None
    u = np.asarray(u, dtype=float)
    # the file stores the fields x fastest: (nz, ny, nx, 3); indexed here as (x, y, z)
    speed = np.linalg.norm(u, axis=-1).transpose(2, 1, 0)
    origin = np.asarray(fluid["origin"], dtype=float)
    spacing = np.asarray(fluid["spacing"], dtype=float)
    cells = np.asarray(fluid["cells"], dtype=int)
    a, b, c = (0, 1, 2) if view == "top" else (0, 2, 1)
    plane = np.take(speed, cells[c] // 2, axis=c)
    extent = [
        origin[a],
        origin[a] + cells[a] * spacing[a],
        origin[b],
        origin[b] + cells[b] * spacing[b],
    ]
    return plane.T, extent


def animate(
    run: Run,
    geom: Geometry,
    path: str,
    *,
    color_by: str = "attached",
    view: str = "top",
    fps: float = 6.0,
) -> str:
    """The run's frames as a video at ``path`` (``.gif``; ``.mp4`` when ffmpeg is
    installed): the particles in the geometry, coloured by ``"attached"`` (red attached,
    blue free), ``"cluster"`` or ``"speed"`` (m/s), over the fluid speed on the middle
    plane of the grid where a frame has fluid fields, with the time and the pressure drop
    (from the run's protocol table) in a corner. Returns ``path``."""
    from matplotlib import animation

    if color_by not in ("attached", "cluster", "speed"):
        raise ValueError(f"color_by = {color_by!r}: valid are 'attached', 'cluster', 'speed'")
    if view not in ("top", "side"):
        raise ValueError(f"view = {view!r}: valid are 'top', 'side'")
    if not run.frame_names:
        raise ValueError(f"{run.path} holds no frames")
    if not path.endswith((".gif", ".mp4")):
        raise ValueError(f"path = {path!r}: give a .gif or .mp4 file")
    table = run.protocol if "pressure_drop" in run.protocol else run.series
    lo, hi = geom.domain.lo, geom.domain.hi
    a, b = (0, 1) if view == "top" else (0, 2)
    aspect = (hi[b] - lo[b]) / max(hi[a] - lo[a], 1e-300)
    fig, ax = figure(figsize=(8, max(2.5, min(8.0, 8 * aspect + 1.0))))
    has_bar = [False]

    def draw(k: int) -> list[Any]:
        ax.clear()
        fr = run.frame(k)
        with style():
            _wall_patches(ax, geom, view)
            fluid = fr.get("fluid")
            if fluid is not None and (found := _fluid_speed_slice(fluid, view)) is not None:
                plane, extent = found
                image = ax.imshow(
                    plane, origin="lower", extent=extent, cmap="Blues", alpha=0.6, zorder=0
                )
                if not has_bar[0]:  # one colour bar; the axes are redrawn each frame
                    fig.colorbar(image, ax=ax, label="fluid speed (m/s)")
                    has_bar[0] = True
            if color_by == "speed":
                colors: Any = np.linalg.norm(np.asarray(fr["velocity"], dtype=float), axis=1)
            elif color_by == "cluster":
                colors = (np.unique(np.asarray(fr["cluster"]), return_inverse=True)[1] % 20).astype(
                    float
                )
            else:
                colors = np.where(np.asarray(fr["attached"], dtype=bool), "tab:red", "tab:blue")
            _particles(
                ax,
                fr["position"],
                fr["radius"],
                colors,
                view,
                "tab20" if color_by == "cluster" else "viridis",
            )
            text = f"t = {fr['time'] * 1e3:.3f} ms"
            if "pressure_drop" in table and len(table["time"]):
                dp = float(np.interp(fr["time"], table["time"], table["pressure_drop"]))
                text += f"\nΔp = {dp:.4g} Pa"
            ax.text(
                0.01,
                0.98,
                text,
                transform=ax.transAxes,
                va="top",
                ha="left",
                bbox={"facecolor": "white", "alpha": 0.8, "linewidth": 0},
            )
            if color_by == "attached":
                from matplotlib.patches import Patch

                ax.legend(
                    handles=[
                        Patch(color="tab:red", label="attached"),
                        Patch(color="tab:blue", label="free"),
                    ],
                    loc="upper right",
                )
            ax.set_title(f"{geom.name}: particles coloured by {color_by}")
        return []

    movie = animation.FuncAnimation(fig, draw, frames=len(run.frame_names), blit=False)
    if path.endswith(".mp4"):
        if not animation.writers.is_available("ffmpeg"):
            raise ValueError("an .mp4 needs ffmpeg installed; give a .gif path instead")
        writer: Any = animation.FFMpegWriter(fps=fps)
    else:
        writer = animation.PillowWriter(fps=fps)
    with style():
        movie.save(path, writer=writer)
    _plt().close(fig)
    return path
