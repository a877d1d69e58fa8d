"""The four study cases at their quick sizes (SPEC §9), on the study's own inputs
(``cases/conditions.toml``): each runs end to end through the case machinery, writes its
summary, and compares two variants whose order a finding predicts, at a size where the
quantity compared is non-zero. Each test also checks that its comparison fails on its
summary with the two variants' results exchanged (:func:`swapped`). A quick size
supports no claim of the validation report: that needs the full-size runs
(docs/validation.md)."""

from __future__ import annotations

import copy
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

import colloidem as cd

CASES = Path(__file__).resolve().parent.parent / "cases"


def swapped(summary: dict[str, Any], a: str, b: str, within: str | None = None) -> dict[str, Any]:
    """A copy of a summary with the entries ``a`` and ``b`` (of ``summary[within]``)
    exchanged: what the case would return with the two variants swapped."""
    out = copy.deepcopy(summary)
    d = out if within is None else out[within]
    d[a], d[b] = d[b], d[a]
    return out


def quick(name: str, tmp_path: Path) -> dict[str, Any]:
    return cd.sweep.run_case(CASES / f"{name}.py", tmp_path / name, quick=True)


def case_module(name: str) -> ModuleType:
    """The module of a case script, as the sweep machinery imports it."""
    return sys.modules[cd.sweep.load_case(CASES / f"{name}.py").function.__module__]


@pytest.mark.parametrize("kind", ["hard", "gel"])
def test_cake_flux_is_independent_of_the_coupling_interval(tmp_path: Path, kind: str) -> None:
    """The 300 mbar cakes of the quick cell (1e9 Pa hard spheres; 100 kPa microgels;
    10 nm lubrication), voidage smoothed over one diameter (SPEC §5), with a fluid step
    every 0.01 and 0.02 of a cell of mean flow and at the studies' 0.1: the mean flux
    over the last window at 0.1 is within 5 % of the mean of the two short intervals,
    between zero and the clean membrane's Δp/(η R_M). Before the held fields followed the
    particles with continuity and the drag was integrated exactly (`Held::response`,
    `colloidem_core::integrate`) both cakes blew up at short intervals (a collective mode
    of the cake grew per exchange until the overlap check stopped it)."""
    from colloidem import studies

    sc = case_module("soft_cake")
    p = {k: float(v.default) for k, v in sc.PARAMETERS.items()} | {"duration": 3e-3}
    tmp = 300 * sc.MBAR
    clean = tmp / (cd.Water(celsius=20, millimolar=100).viscosity * sc.R_M)
    flux = []
    for cfl in (0.01, 0.02, studies.INTERVAL_CFL):
        out = tmp_path / f"cfl_{cfl}"
        out.mkdir()
        r = sc.run_one(out, kind, 100e3, tmp, True, p | {"coupling_cfl": cfl})
        assert 0 < r["flux"] < clean
        assert r["cake_resistance"] > 0 and 0.3 < r["solid_fraction"] < 0.9
        flux.append(r["flux"])
    assert abs(flux[2] / (0.5 * (flux[0] + flux[1])) - 1) < 0.05, flux


def test_temperature_quick(tmp_path: Path) -> None:
    """SPEC §9.3 at the quick size (60 µm pore, 12 ms, 5 % feed, E = 3.6e9 Pa): the
    APS–PDMS barrier grows at 80 °C and the CPS–PA one vanishes, and deposition follows:
    CPS–PA deposits more at 80 °C than at 20 °C, APS–PDMS less; the comparison fails with
    the two temperatures' results exchanged."""
    s = quick("temperature", tmp_path)
    check_temperature(s)
    for system in ("APS-PDMS 50 mM", "CPS-PA 10 mM"):
        with pytest.raises(AssertionError):
            check_temperature(swapped(s, "20", "80", within=system))
    assert (tmp_path / "temperature" / "profiles.png").exists()


def check_temperature(s: dict[str, Any]) -> None:
    aps, cps = s["APS-PDMS 50 mM"], s["CPS-PA 10 mM"]
    for system in (aps, cps):
        for r in system.values():
            assert isinstance(r["deposited"], int) and isinstance(r["clogged"], bool)
    assert aps["80"]["barrier_kT_pw"] > aps["20"]["barrier_kT_pw"] > 0
    assert cps["20"]["barrier_kT_pw"] > 100 and cps["80"]["barrier_kT_pw"] == 0
    # measured: CPS–PA 23 attached at 80 °C against 9 at 20 °C, APS–PDMS 16 at 20 °C
    # against 9 at 80 °C; asserted with a factor 1.5
    assert cps["80"]["deposited"] > 1.5 * cps["20"]["deposited"] > 0
    assert aps["20"]["deposited"] > 1.5 * aps["80"]["deposited"]


def test_pore_backwash_quick(tmp_path: Path) -> None:
    """SPEC §9.2 at the quick size (60 µm pore, one clog state of 30 particles after
    15 ms, E = 3.6e9 Pa, the schedule compressed 20×): the reference clog stays (a large
    share stays attached), and weakening the particle–wall adhesion tenfold clears far
    more of it than weakening the particle–particle cohesion tenfold (measured final
    efficiencies: reference 0, pp ×0.1 0.33, pw ×0.1 0.57); the comparison fails with
    the pp and pw variants' results exchanged."""
    s = quick("pore_backwash", tmp_path)
    check_backwash(s)
    with pytest.raises(AssertionError):
        check_backwash(swapped(s, "pw_x0.1", "pp_x0.1", within="variants"))
    assert (tmp_path / "pore_backwash" / "backwash_efficiency.png").exists()


def check_backwash(s: dict[str, Any]) -> None:
    holds = [4.5e-3, 22.5e-3, 45e-3, 90e-3, 225e-3, 450e-3]
    assert set(s["variants"]) == {"reference", "pp_x0.5", "pp_x0.1", "pw_x0.5", "pw_x0.1"}
    final = {}
    for name, variant in s["variants"].items():
        r = variant["state1"]
        assert r["velocity"] == pytest.approx(holds)
        assert r["attached_initial"] >= 20  # a clog, not two particles
        assert 0 <= r["attached_final"] <= r["attached_initial"]
        final[name] = r["efficiency"][-1]
    assert final["reference"] < 0.2
    assert final["pw_x0.1"] > final["pp_x0.1"] + 0.1
    assert final["pw_x0.1"] > final["reference"] + 0.3


def test_clogging_topologies_quick(tmp_path: Path) -> None:
    """SPEC §9.1 at the quick size (2 rows × 2 passages, 60 ms at 4.5 mm/s, 5 % feed,
    Table 4.1's inputs): the pillar chips clog inside, the straight channels do not, so
    the deposit raises the pillar chips' pressure drop more, relative to their clean
    value, than the straight chip's (measured +17 % straight, +29 % connected, +36 %
    staggered; no throat is blocked yet at this size, by coverage or by flow). Each
    attachment's cause and each throat's flow are recorded. The comparison fails with
    the straight and staggered chips' results exchanged."""
    s = quick("clogging_topologies", tmp_path)
    check_clogging(s)
    with pytest.raises(AssertionError):
        check_clogging(swapped(s, "straight", "staggered"))


def check_clogging(s: dict[str, Any]) -> None:
    def rise(r: dict[str, Any]) -> float:
        return r["pressure_drop_final"] / r["pressure_drop_initial"] - 1

    for topology in cd.geometry.TOPOLOGIES:
        r = s[topology]
        assert len(r["coverage"]) == len(r["throat_flow_fraction"])
        # the clean chip's throat flow is the reference: the deposit only lowers it (the
        # resolved flow redistributes among throats by a few per cent)
        assert all(0.0 < f < 1.1 for f in r["throat_flow_fraction"])
        assert r["n_attached"] > 0 and r["attributed"]["n"] >= 0
        assert len(r["flow_blocking_over_time"]["time"]) == 7
        assert rise(r) > 0
    assert rise(s["staggered"]) > 1.5 * rise(s["straight"])
    assert rise(s["connected"]) > 1.3 * rise(s["straight"])


def test_soft_cake_quick(tmp_path: Path) -> None:
    """SPEC §9.4 at the quick size (20 µm cell, 3 ms per TMP, 100 kPa gels against
    1e9 Pa spheres): at 300 mbar the gels pack denser and resist the flow more; the gel
    cake is compressible where the hard one is not: its resistance per solid volume,
    α = R_C/(φ H), rises from 100 to 300 mbar far more (measured ×2.0 against ×1.19,
    asserted ×1.3 of the hard cake's rise), which is what makes TMP against flux
    non-linear for soft cakes (the membrane's R_M dominates the flux itself at this
    size); and a short pressure peak on the loose gel cake changes its resistance more
    than relaxing the dense gel cake does (measured +78 % against +20 %). The comparisons
    fail with the hard and gel cakes' results exchanged, and with the dense and loose
    steps' exchanged."""
    s = quick("soft_cake", tmp_path)
    check_soft_cake(s)
    for a, b in (("hard", "gel 100 kPa"), ("gel 100 kPa dense steps", "gel 100 kPa loose steps")):
        with pytest.raises(AssertionError):
            check_soft_cake(swapped(s, a, b))
    # a steps run's filtration has its own file and leaves the plain filtration as it was
    plain, first = s["hard"]["10 mbar"]["file"], s["hard loose steps"]["before"]["file"]
    assert plain != first and Path(plain).exists() and Path(first).exists()


def check_soft_cake(s: dict[str, Any]) -> None:
    hard, gel = s["hard"], s["gel 100 kPa"]
    for r in (*hard.values(), *gel.values()):
        assert 0 < r["solid_fraction"] < 0.74 and r["cake_height"] > 0
        assert r["cake_resistance"] > 0

    def alpha(r: dict[str, Any]) -> float:
        return r["cake_resistance"] / (r["solid_fraction"] * r["cake_height"])

    soft, hard300 = gel["300 mbar"], hard["300 mbar"]
    assert soft["solid_fraction"] > hard300["solid_fraction"]
    assert soft["cake_resistance"] > 1.2 * hard300["cake_resistance"]
    gel_rise = alpha(gel["300 mbar"]) / alpha(gel["100 mbar"])
    hard_rise = alpha(hard["300 mbar"]) / alpha(hard["100 mbar"])
    assert gel_rise > 1.3 * hard_rise, (gel_rise, hard_rise)
    assert gel["100 mbar"]["coordination_profile"] and gel["100 mbar"]["contact_distance_profile"]

    def change(steps: dict[str, Any]) -> float:
        return steps["after"]["cake_resistance"] / steps["before"]["cake_resistance"] - 1

    dense, loose = s["gel 100 kPa dense steps"], s["gel 100 kPa loose steps"]
    assert change(loose) > 2 * change(dense) > 0
