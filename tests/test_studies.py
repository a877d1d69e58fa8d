"""The four study cases at their quick sizes (SPEC §9): each runs end to end through the
case machinery, writes its summary with the keys the studies issue fixes, and shows the
direction of the findings a quick size can reach. What a quick size cannot reach (a
passage blocked within 5 ms, backwash differences with two attached particles) is listed
in docs/validation.md and left to the full-size runs."""

from __future__ import annotations

import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

import colloidem as cd

CASES = Path(__file__).resolve().parent.parent / "cases"


def quick(name: str, tmp_path: Path) -> dict[str, Any]:
    return cd.sweep.run_case(CASES / f"{name}.py", tmp_path / name, quick=True)


def case_module(name: str) -> ModuleType:
    """The module of a case script, as the sweep machinery imports it."""
    return sys.modules[cd.sweep.load_case(CASES / f"{name}.py").function.__module__]


@pytest.mark.parametrize("kind", ["hard", "gel"])
def test_cake_flux_is_independent_of_the_coupling_interval(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, kind: str
) -> None:
    """The 300 mbar cakes of the quick cell (hard spheres; 100 kPa microgels), voidage
    smoothed over one diameter (SPEC §5), with a fluid step every 0.01 and 0.02 of a cell
    of mean flow (1.5 and 3 particle relaxation times τ_p) and at the studies' 0.1 (29
    τ_p). Before the held fields followed the particles with continuity and the drag was
    integrated exactly (`Held::response`, `colloidem_core::integrate`) both cakes blew up
    at τ_p/2 (the hard one at 1.9 ms, the gel one at 2.5 ms: a collective mode of the cake
    grew per exchange until the overlap check stopped it). Now the mean flux over the last
    window at 0.1 is within 5 % of the mean of the two short intervals, whose own scatter
    (the runs' trajectories differ) is 2.4 % for the gel cake (measured: gel 7.87, 8.06
    / 7.66 mm/s; hard 9.83, 9.76 / 9.74), between zero and the clean membrane's
    Δp/(η R_M)."""
    from colloidem import studies

    sc = case_module("soft_cake")
    p = {k: float(v.default) for k, v in sc.PARAMETERS.items()} | {"duration": 3e-3}
    tmp = 300 * sc.MBAR
    clean = tmp / (cd.Water(celsius=20, millimolar=100).viscosity * sc.R_M)
    flux = []
    for cfl in (0.01, 0.02, studies.INTERVAL_CFL):
        monkeypatch.setattr(studies, "INTERVAL_CFL", cfl)
        out = tmp_path / f"cfl_{cfl}"
        out.mkdir()
        r = sc.run_one(out, kind, 100e3, tmp, True, p)
        assert 0 < r["flux"] < clean
        assert r["cake_resistance"] > 0 and 0.3 < r["solid_fraction"] < 0.9
        flux.append(r["flux"])
    assert abs(flux[2] / (0.5 * (flux[0] + flux[1])) - 1) < 0.05, flux


def test_temperature_quick(tmp_path: Path) -> None:
    s = quick("temperature", tmp_path)
    aps, cps = s["APS-PDMS 50 mM"], s["CPS-PA 10 mM"]
    for system in (aps, cps):
        for r in system.values():
            assert isinstance(r["deposited"], int) and isinstance(r["clogged"], bool)
    # SPEC §9.3: the APS–PDMS barrier grows at 80 °C; the CPS–PA barrier vanishes
    assert aps["80"]["barrier_kT_pw"] > aps["20"]["barrier_kT_pw"] > 0
    assert cps["20"]["barrier_kT_pw"] > 100 and cps["80"]["barrier_kT_pw"] == 0
    # and deposition follows: CPS–PA deposits more at 80 °C, APS–PDMS less (measured at
    # the quick size 65 vs 12 and 12 vs 36 attached; asserted with a factor 1.5)
    assert cps["80"]["deposited"] > 1.5 * cps["20"]["deposited"]
    assert aps["20"]["deposited"] > 1.5 * aps["80"]["deposited"]
    assert (tmp_path / "temperature" / "profiles.png").exists()


def test_pore_backwash_quick(tmp_path: Path) -> None:
    s = quick("pore_backwash", tmp_path)
    holds = [4.5e-3, 22.5e-3, 45e-3, 90e-3, 225e-3, 450e-3]
    assert set(s["variants"]) == {"reference", "pp_x0.5", "pp_x0.1", "pw_x0.5", "pw_x0.1"}
    for variant in s["variants"].values():
        r = variant["state1"]
        assert r["velocity"] == pytest.approx(holds)
        assert all(0.0 <= e <= 1.0 for e in r["efficiency"])
        assert 0 <= r["attached_final"] <= r["attached_initial"]
        # the efficiency never falls: what left does not come back attached in this count
        assert r["efficiency"] == sorted(r["efficiency"])
    assert (tmp_path / "pore_backwash" / "backwash_efficiency.png").exists()


def test_clogging_topologies_quick(tmp_path: Path) -> None:
    s = quick("clogging_topologies", tmp_path)
    for topology in cd.geometry.TOPOLOGIES:
        r = s[topology]
        assert r["blocked_passages"] + r["open_passages"] == (2 if topology == "straight" else 4)
        assert abs(sum(r["coordination_histogram"]) - 1.0) < 1e-12
        assert set(r["events"]) >= {"attach_primary", "attach_secondary", "cluster_break"}
        assert r["n_attached"] > 0  # the feed deposits within 5 ms
    # the deposit inside the connected array raises its resistance (window means, SPEC §8)
    assert s["connected"]["pressure_drop_final"] > s["connected"]["pressure_drop_initial"]


def test_soft_cake_quick(tmp_path: Path) -> None:
    s = quick("soft_cake", tmp_path)
    hard = s["hard"]
    for r in hard.values():
        assert r["membrane_resistance"] == 2.4e9 and 0 < r["solid_fraction"] < 0.74
    # SPEC §9.4: the hard cake's flux is linear in TMP. At the quick size the 100 mbar
    # cake holds more particles than the 10 mbar one (its resistance adds to R_M), so the
    # flux ratio is at most 10 and, with thin cakes, within 15 % of it (measured 9.21)
    ratio = hard["100 mbar"]["flux"] / hard["10 mbar"]["flux"]
    assert 8.5 < ratio <= 10.0 + 1e-9
    # on one cake, through the dense pressure steps (100 → 3.3 → 100 mbar), the flux
    # follows the TMP: the permeance u/Δp stays within 10 % (measured 3.4 %)
    steps = cd.open(s["hard dense steps"]["file"]).protocol
    permeance = np.asarray(steps["superficial_velocity"]) / np.asarray(steps["pressure_drop"])
    assert permeance.max() / permeance.min() < 1.1
    assert all(r["cake_resistance"] > 0 for r in hard.values())
    gel = s["gel 100 kPa"]["100 mbar"]
    assert gel["coordination_profile"] and gel["contact_distance_profile"]
    # SPEC §9.4: at 300 mbar the microgels pack denser and resist the flow more than the
    # hard spheres (measured at the quick size: solid fraction 0.56 against 0.44, R_C
    # 1.46e9 against 6.4e8 1/m; asserted with a 10 % margin on R_C)
    soft, hard300 = s["gel 100 kPa"]["300 mbar"], hard["300 mbar"]
    assert soft["solid_fraction"] > hard300["solid_fraction"]
    assert soft["cake_resistance"] > 1.1 * hard300["cake_resistance"]
    assert set(s["hard dense steps"]) >= {"before", "after"}
    # a steps run's filtration steps by the schedule's highest pressure: it has its own
    # file and leaves the plain filtration at its starting pressure as it was
    plain, first = hard["10 mbar"]["file"], s["hard loose steps"]["before"]["file"]
    assert plain != first and Path(plain).exists() and Path(first).exists()
