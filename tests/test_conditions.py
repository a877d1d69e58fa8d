"""Each study case builds the study's own conditions (SPEC §10, ``cases/conditions.toml``):
the configuration a case builds at full size (materials, interactions, lubrication,
medium, feed and run length of its first run) equals the conditions file, except the
departures the file lists, each with a reason. The configuration is captured at the
case's first ``Simulation.run``, which is stopped there (nothing runs).

Checked once against the cases as they were before they read the conditions file: each
failed, study 1 on the restitution (0.6 against 0.95), studies 2 and 3 on the modulus
(3.6e6 against 3.6e9 Pa), study 4 on the hard spheres' modulus (3.6e8 against 1e9 Pa)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

import colloidem as cd
from colloidem import studies

CASES = Path(__file__).resolve().parent.parent / "cases"
STUDIES = ("clogging_topologies", "pore_backwash", "temperature", "soft_cake")


class _Captured(Exception):
    pass


def first_run(name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[dict, dict]:
    """The configuration and protocol of the case's first run at full size."""
    seen: list[tuple[dict[str, Any], dict[str, Any]]] = []

    def capture(self: cd.Simulation, until: Any, *args: Any, **kw: Any) -> None:
        seen.append((self.config, until.describe()))
        raise _Captured

    monkeypatch.setattr(cd.Simulation, "run", capture)
    with pytest.raises(_Captured):
        cd.sweep.run_case(CASES / f"{name}.py", tmp_path / name, quick=False)
    return seen[0]


def built(config: dict[str, Any], protocol: dict[str, Any]) -> dict[str, Any]:
    """The conditions' keys as the built configuration has them."""
    sp = config["species"][0]
    mech = sp["material"]["mechanical"]
    body = sp["body"]
    radius = body["hard"]["radius"] if "hard" in body else None
    wall = config["walls"][0]["material"]
    out: dict[str, Any] = {
        "particle_young": mech["young"],
        "wall_young": wall["mechanical"]["young"],
        "poisson": mech["poisson"],
        "restitution": mech["restitution"],
        "friction": mech["friction"],
        "rolling_friction": mech["rolling_friction"],
        "salt_mM": config["medium"]["salt"],
        "feed_fraction": protocol["feed_fraction"],
        "duration": protocol["duration"],
    }
    if radius is not None:
        out["particle_diameter"] = 2 * radius
    if "fixed" in sp["material"]["zeta"]:
        out["particle_zeta"] = sp["material"]["zeta"]["fixed"]
    if "fixed" in wall["zeta"]:
        out["wall_zeta"] = wall["zeta"]["fixed"]
    inter = config["interactions"]
    if inter is not None:
        out["closest_approach"] = inter["closest_approach"]
        out["hamaker_pp"] = inter["hamaker_pp"]
        out["hamaker_pw"] = inter["hamaker_pw"]
    lub = config["lubrication"]
    out["lubrication_min_gap"] = None if lub is None else lub["min_gap"]
    if protocol.get("velocity") is not None:
        out["velocity"] = protocol["velocity"][0][1]
    if protocol.get("pressure") is not None:
        out["pressures"] = protocol["pressure"][0][1]
    return out


@pytest.mark.parametrize("name", STUDIES)
def test_each_case_builds_its_study_s_conditions(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cond = studies.conditions(CASES / "conditions.toml", name)
    departures = {d["input"]: d for d in cond["departures"]}
    for d in cond["departures"]:
        assert d.get("reason"), f"{name}: departure {d['input']} has no reason"
    config, protocol = first_run(name, tmp_path, monkeypatch)
    got = built(config, protocol)
    expected = {k: v for k, v in cond.items() if k in got}
    if name == "clogging_topologies":
        expected["lubrication_min_gap"] = None  # the base variant runs without it
    if name == "pore_backwash":
        expected["duration"] = cond["clog_states"][0]  # the filtration to the first state
    if name == "soft_cake":
        expected["pressures"] = cond["pressures"][0]  # hard spheres at 10 mbar first
    if name == "temperature":
        expected["salt_mM"] = 50.0  # APS–PDMS first (CPS–PA at 10 mM)
    checked = 0
    for key, want in expected.items():
        if key in departures:
            want = departures[key]["value"]
        have = got[key]
        if want is None or have is None:
            assert want is None and have is None, (name, key, have, want)
        else:
            assert math.isclose(have, want, rel_tol=1e-9), (name, key, have, want)
        checked += 1
    assert checked >= 9, (name, sorted(expected))


def test_the_soft_cake_microgel_is_the_study_s() -> None:
    """The gel species of study 4: shell 5 µm and core 4.15 µm at 100 kPa / 1 MPa,
    ν = 0.3 (Table 8.1)."""
    cond = studies.conditions(CASES / "conditions.toml", "soft_cake")
    case = cd.sweep.load_case(CASES / "soft_cake.py").function.__module__
    import sys

    species = sys.modules[case]._species("gel", cond["shell_young"]).to_config()
    gel = species["body"]["microgel"]
    assert math.isclose(gel["shell_diameter"], cond["shell_diameter"])
    assert math.isclose(gel["core_diameter"], cond["core_diameter"])
    assert math.isclose(gel["shell_young"], cond["shell_young"])
    assert math.isclose(gel["core_young"], cond["core_young"])
    assert math.isclose(species["material"]["mechanical"]["poisson"], cond["poisson"])


def test_the_report_prints_the_departures_of_the_conditions_file() -> None:
    """docs/validation.md holds, between its ``departures`` markers, exactly the table
    :func:`colloidem.studies.departures_table` makes of cases/conditions.toml (regenerate
    with ``python -c "from colloidem import studies; print(studies.departures_table(
    'cases/conditions.toml'))"``); each departure has a reason."""
    report = (CASES.parent / "docs" / "validation.md").read_text()
    begin, end = "<!-- departures: begin -->\n", "<!-- departures: end -->"
    assert begin in report and end in report
    printed = report.split(begin, 1)[1].split(end, 1)[0]
    table = studies.departures_table(CASES / "conditions.toml")
    assert printed == table
    rows = table.splitlines()[2:]
    assert rows and all(r.rstrip(" |").split(" | ")[-1].strip() for r in rows)
