"""Every figure function rendered with the Agg backend: its axis labels carry units, its
legend names what it shows, and the points it marks lie inside the axes' limits.

Each check fails on a broken figure. With the fixed ±50 kT range ``temperature_profiles``
used to set, the APS–PDMS secondary minima (−55 kT on the wall, −58 kT between
particles) lie outside the axes and :func:`test_profile_energy_marks_barrier_and_minima_in_view`
fails on them; with the families drawn in the total's colour,
:func:`test_profile_components_have_distinct_colours` fails; without constrained layout
the y-label of a profile shown 1e5 kT deep leaves a plain ``savefig``
(:func:`test_profile_y_label_survives_a_plain_savefig` fails)."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.text import Annotation  # noqa: E402

import colloidem as cd  # noqa: E402
from colloidem import plots  # noqa: E402

A = 2.1e-6


@pytest.fixture(autouse=True)
def _close_figures() -> Any:
    yield
    plt.close("all")


def legend_texts(ax: Axes) -> list[str]:
    legend = ax.get_legend()
    assert legend is not None, "no legend"
    return [t.get_text() for t in legend.get_texts()]


def has_unit(label: str) -> bool:
    """An axis label ends with its unit in parentheses (or "(–)")."""
    return label.rstrip().endswith(")") and "(" in label


def marks_in_view(ax: Axes) -> list[Annotation]:
    """The axes' annotations, each checked to lie inside the axes' limits."""
    marks = [t for t in ax.texts if isinstance(t, Annotation)]
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    for m in marks:
        x, y = m.xy
        assert x0 <= x <= x1 and y0 <= y <= y1, (m.get_text(), m.xy, (x0, x1), (y0, y1))
    return marks


def label_inside(fig: Figure, ax: Axes) -> None:
    """After a plain ``savefig``, the axes' labels lie inside the figure."""
    fig.savefig(io.BytesIO(), format="png")
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    box = fig.bbox
    for text in (ax.xaxis.label, ax.yaxis.label):
        extent = text.get_window_extent(renderer)
        assert extent.x0 >= box.x0 - 1 and extent.x1 <= box.x1 + 1, text.get_text()
        assert extent.y0 >= box.y0 - 1 and extent.y1 <= box.y1 + 1, text.get_text()


def aps_pdms(geometry: str = "sphere-plate") -> cd.Profile:
    """APS against PDMS (or APS) at 50 mM, 20 °C: a barrier, a secondary minimum near
    −55 kT and a primary minimum near −1e5 kT."""
    other = "aps" if geometry == "sphere-sphere" else "pdms"
    water = cd.Water(celsius=20, millimolar=50)
    return cd.profile("aps", other, water, radius=A, geometry=geometry, points=800)


def cps_pa_hot() -> cd.Profile:
    """CPS on polyamide at 10 mM, 80 °C: no barrier, only the primary minimum."""
    return cd.profile("cps", "pa", cd.Water(celsius=80, millimolar=10), radius=A, points=800)


@pytest.mark.parametrize("geometry", ["sphere-plate", "sphere-sphere"])
def test_profile_energy_marks_barrier_and_minima_in_view(geometry: str) -> None:
    p = aps_pdms(geometry)
    assert p.barrier_kT is not None and p.secondary_minimum_kT is not None
    ax = p.plot()
    assert ax.get_xlabel() == "separation D (nm)"
    assert ax.get_ylabel() == "interaction energy W (kT)"
    texts = [m.get_text() for m in marks_in_view(ax)]
    assert any(t.startswith("barrier") for t in texts), texts
    assert any(t.startswith("secondary minimum") for t in texts), texts
    # the deep primary minimum is marked at the lower edge, with its value
    assert any(t.startswith("primary minimum") and "(below)" in t for t in texts), texts
    lo, hi = ax.get_ylim()
    assert lo < p.secondary_minimum_kT and p.barrier_kT < hi
    assert hi < 5 * p.barrier_kT  # the barrier is not squashed by the primary minimum


def test_profile_without_barrier_shows_its_primary_minimum() -> None:
    p = cps_pa_hot()
    assert p.barrier is None and p.barrier_kT is None and p.barrier_distance is None
    ax = p.plot()
    texts = [m.get_text() for m in marks_in_view(ax)]
    assert texts == [t for t, _, _ in p.marked()] and texts[0].startswith("primary"), texts
    assert ax.get_ylim()[0] < p.primary_minimum_kT  # type: ignore[operator]


def test_profile_components_have_distinct_colours() -> None:
    p = aps_pdms()
    ax = p.plot()
    names = legend_texts(ax)
    assert names == ["total", "van der Waals", "double layer", "acid–base"], names
    colours = [matplotlib.colors.to_hex(line.get_color()) for line in ax.get_legend().get_lines()]
    assert len(set(colours)) == len(colours), colours


def test_profile_force_marks_the_bond_strength() -> None:
    p = aps_pdms()
    ax = p.plot(what="force")
    assert ax.get_ylabel().startswith("force F (nN)")
    (mark,) = marks_in_view(ax)
    assert mark.get_text().startswith("F_max")
    assert mark.xy[1] == pytest.approx(-p.max_attractive_force * 1e9)


def test_profile_y_label_survives_a_plain_savefig() -> None:
    ax = aps_pdms().plot()
    label_inside(ax.figure, ax)  # type: ignore[arg-type]


def test_profiles_on_one_axes_keep_every_mark_in_view() -> None:
    _, ax = plots.figure()
    aps_pdms().plot(ax, label="APS–PDMS")
    cps_pa_hot().plot(ax, label="CPS–PA 80 °C")
    texts = [m.get_text() for m in marks_in_view(ax)]
    assert any(t.startswith("barrier") for t in texts)
    assert sum(t.startswith("primary minimum") for t in texts) == 2


def test_cli_profile_figure_shows_the_barrier_it_reports(tmp_path: Path) -> None:
    results = [
        (20.0, 50.0, aps_pdms()),
        (20.0, 1.0, cd.profile("aps", "pdms", cd.Water(celsius=20, millimolar=1), radius=A)),
    ]
    fig = cd.cli.profile_figure(results)
    energy, force = fig.axes
    texts = [m.get_text() for m in marks_in_view(energy)]
    for _, _, p in results:
        barrier = next(t for t, _, _ in p.marked() if t.startswith("barrier"))
        assert barrier in texts, texts
    assert len(legend_texts(energy)) == 2
    assert has_unit(energy.get_xlabel()) and has_unit(energy.get_ylabel())
    marks_in_view(force)
    out = tmp_path / "profile.png"
    args = ["--particle", "aps", "--wall", "pdms", "--salt-mM", "50", "--plot", str(out)]
    assert cd.cli.main(["profile", *args]) == 0
    assert out.stat().st_size > 10_000


def pore() -> cd.geometry.Geometry:
    return cd.geometry.single_pore(
        20e-6, 60e-6, 20e-6, wall=cd.materials.get("pdms"), pitch=40e-6, upstream=30e-6
    )


def test_draw_geometry_axes_in_microns_and_regions_in_the_legend() -> None:
    fig = plots.draw_geometry(pore())
    top, side = fig.axes
    assert (top.get_xlabel(), top.get_ylabel()) == ("x (µm)", "y (µm)")
    assert (side.get_xlabel(), side.get_ylabel()) == ("x (µm)", "z (µm)")
    assert {"feed", "outlet"} <= set(legend_texts(top))


def test_snapshot_legend_says_what_the_colours_mean() -> None:
    geom = pore()
    x = np.array([[10e-6, 20e-6, A * 1.0001], [15e-6, 20e-6, 10e-6]])
    r = np.full(2, A)
    fig = plots.snapshot(geom, x, r)
    assert {"attached", "free", "feed"} <= set(legend_texts(fig.axes[0]))
    fig = plots.snapshot(geom, x, r, color_by="speed", velocities=np.ones((2, 3)) * 1e-3)
    assert any(ax.get_ylabel() == "speed (m/s)" for ax in fig.axes)  # the colour bars


def test_series_labels_carry_the_columns_units(tmp_path: Path) -> None:
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, salt_molar=0.1),
        species=[cd.Species("ps", diameter=2 * A, material=cd.materials.get("aps"))],
        domain=cd.Domain((0, 0, 0), (20e-6, 20e-6, 20e-6), periodic=(True, True, True)),
        dt=2e-10,
    )
    sim.add_particles("ps", positions=[(5e-6, 5e-6, 5e-6)], velocities=[(1e-3, 0, 0)])
    sim.run(until=2e-8, output=cd.Output(tmp_path / "run.h5", every=5e-9), progress=False)
    run = cd.open(tmp_path / "run.h5")
    fig = plots.series(run, ("kinetic_energy", "max_speed", "n_particles"))
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["kinetic energy (J)", "largest particle speed (m/s)", "particles (–)"]
    assert fig.axes[-1].get_xlabel() == "time (ms)"
    label_inside(fig, fig.axes[0])


def test_backwash_efficiency_axes_and_legend() -> None:
    curves = {
        "reference": [{"velocity": 1e-3, "efficiency": 0.1}, {"velocity": 1e-2, "efficiency": 0.6}],
        "pw x0.1": [{"velocity": 1e-3, "efficiency": 0.4}, {"velocity": 1e-2, "efficiency": 0.9}],
    }
    fig = plots.backwash_efficiency(curves)
    (ax,) = fig.axes
    assert ax.get_xlabel() == "backwash velocity (mm/s)" and has_unit(ax.get_ylabel())
    assert legend_texts(ax) == ["reference", "pw x0.1"]


def test_coordination_axes_and_legend() -> None:
    fig = plots.coordination({"straight": [0.5, 0.3, 0.2], "staggered": [0.2, 0.5, 0.3]})
    (ax,) = fig.axes
    assert has_unit(ax.get_xlabel()) and has_unit(ax.get_ylabel())
    assert legend_texts(ax) == ["straight", "staggered"]


def test_slab_profiles_axes_and_legend() -> None:
    z = np.array([2.5e-6, 7.5e-6])
    slab = {"centre": z, "solid_fraction": [0.5, 0.4], "coordination": [4, 3]}
    slab |= {"contact_distance": [4.2e-6, 4.1e-6]}
    fig = plots.profiles({"gel": slab, "hard": slab})
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["solid fraction (–)", "mean coordination (–)", "mean contact distance (µm)"]
    assert all(ax.get_xlabel() == "slab centre (µm)" for ax in fig.axes)
    assert legend_texts(fig.axes[0]) == ["gel", "hard"]
    assert fig.axes[2].lines[0].get_ydata()[0] == pytest.approx(4.2)  # in µm


def test_event_counts_axes_and_legend() -> None:
    events = np.array(
        [(1e-4, "attach_primary"), (2e-4, "detach"), (3e-4, "attach_primary")],
        dtype=[("time", float), ("kind", "U20")],
    )
    fig = plots.event_counts(events)
    (ax,) = fig.axes
    assert ax.get_xlabel() == "time (ms)" and has_unit(ax.get_ylabel())
    assert legend_texts(ax) == ["attach_primary", "detach"]


def test_sweep_plot_axes_carry_units() -> None:
    pd = pytest.importorskip("pandas")
    table = pd.DataFrame(
        {"celsius": [20.0, 80.0, 20.0, 80.0], "salt": [10.0, 10.0, 50.0, 50.0]}
        | {"APS-PDMS.pw.barrier_kT": [44.0, 1400.0, 30.0, 900.0]}
    )
    table.attrs |= {"parameters": ["celsius", "salt"], "units": {"celsius": "degC", "salt": "mM"}}
    ax = cd.sweep.plot(table, "APS-PDMS.pw.barrier_kT", against="celsius")
    assert ax.get_xlabel() == "celsius (degC)"
    assert ax.get_ylabel() == "APS-PDMS.pw.barrier_kT (kT)"
    assert legend_texts(ax) == ["salt=10 mM", "salt=50 mM"]


def test_animate_renders_every_frame_over_the_fluid(tmp_path: Path) -> None:
    """``colloidem animate``: a GIF with one image per frame of the run; the fluid speed
    behind the particles is the grid's middle plane, oriented (y, x) for the top view,
    fastest in the pore (the throat between the two blocks). Checked to fail with the
    fluid fields read without the file's x-fastest transpose (the plane then has the
    wrong shape)."""
    from PIL import Image

    geom = pore()
    kw: dict[str, Any] = {
        "geometry": geom,
        "medium": cd.Water(celsius=20, millimolar=10),
        "species": [cd.Species("ps", diameter=2 * A, material=cd.materials.get("aps"))],
        "fluid_cell": 5e-6,
        "coupling": cd.Coupling(every=50),
    }
    sim = cd.Simulation(**kw, dt=0.5 * cd.suggest_timestep(**kw, speed=0.05)["stable"])
    sim.add_particles("ps", [[10e-6, 20e-6, 10e-6], [20e-6, 10e-6, 10e-6]])
    path = tmp_path / "run.h5"
    sim.run(
        cd.Filtration(velocity=5e-3, feed_fraction=0.02, duration=4e-5),
        output=cd.Output(path, every=1e-5, fluid_every=1e-5),
        progress=False,
    )
    run = cd.open(path)
    fluid = run.frame(-1)["fluid"]
    found = plots._fluid_speed_slice(fluid, "top")
    assert found is not None
    plane, extent = found
    nx, ny, _ = (int(c) for c in fluid["cells"])
    assert plane.shape == (ny, nx)
    j, i = np.unravel_index(np.argmax(plane), plane.shape)
    x = extent[0] + (i + 0.5) * (extent[1] - extent[0]) / nx
    y = extent[2] + (j + 0.5) * (extent[3] - extent[2]) / ny
    assert 30e-6 <= x <= 90e-6 and 10e-6 <= y <= 30e-6, (x, y)
    gif = tmp_path / "run.gif"
    assert cd.cli.main(["animate", str(path), "--out", str(gif), "--color-by", "speed"]) == 0
    assert Image.open(gif).n_frames == len(run.frame_names) == 5
    with pytest.raises(ValueError, match="give a .gif or .mp4"):
        plots.animate(run, geom, str(tmp_path / "run.avi"))
