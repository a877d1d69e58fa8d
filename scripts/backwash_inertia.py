"""Convergence of study 2's backwash in the inertia scale S (docs/validation.md): each
clog state's reference backwash at S = 1 (the particles' own inertia) and at larger S,
the efficiency at the end of every velocity step side by side, with the CPU time of
each run. The backwash's step follows S (:func:`pore_backwash.backwash_dt`: the same
fraction of the stable bound), its fluid step does not.

    python scripts/backwash_inertia.py --states DIR --out OUT --scale 1 --scale 100:DIR

``DIR`` holds the study's ``clog_state<k>.h5`` (``python cases/pore_backwash.py``). The
runs at scale S are ``OUT/S<S>/backwash_reference_state<k>.h5``, or in the folder given
after the colon (``100:DIR``: the study's own backwashes, run at its production scale,
are read back). Every run continues with ``--resume`` semantics, and with ``--carry C``
is carried in ``C`` (see :mod:`colloidem.studies`). ``--follow-inlet`` runs them with the
fluid step following the inlet's speed (in ``OUT/S<S>_follow``). ``OUT/backwash_inertia.json``
and ``.md`` hold the table.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import time
from pathlib import Path
from typing import Any

import colloidem as cd
from colloidem.studies import CARRY, RESUME


def _case() -> Any:
    path = Path(__file__).resolve().parents[1] / "cases" / "pore_backwash.py"
    spec = importlib.util.spec_from_file_location("pore_backwash", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--states", type=Path, required=True, help="folder of the clog states")
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--scale", action="append", required=True, help="S or S:DIR (repeat)")
    ap.add_argument("--state", type=int, action="append", help="clog state k (default all)")
    ap.add_argument("--carry", type=Path, help="folder carrying the unfinished runs")
    ap.add_argument(
        "--follow-inlet", action="store_true", help="the fluid step follows the inlet's speed"
    )
    a = ap.parse_args(argv)
    scales = []
    for text in a.scale:
        value, _, folder = text.partition(":")
        s = float(value)
        tag = f"S{s:g}" + ("_follow" if a.follow_inlet else "")
        scales.append((s, Path(folder) if folder else a.out / tag))
    case = _case()
    cfl = float(case.PARAMETERS["coupling_cfl"].default)
    states = a.state or [k for k in (1, 2, 3) if (a.states / f"clog_state{k}.h5").exists()]
    a.out.mkdir(parents=True, exist_ok=True)
    rows: dict[str, dict[str, Any]] = {}
    RESUME.set(True)
    if a.carry is not None:
        CARRY.set((a.out, a.carry))
    for k in states:
        clog = a.states / f"clog_state{k}.h5"
        for s, folder in scales:
            out = folder / f"backwash_reference_state{k}.h5"
            out.parent.mkdir(parents=True, exist_ok=True)
            start = time.process_time()
            r = case.backwash(clog, out, (1.0, 1.0), False, cfl, s, a.follow_inlet)
            cpu = time.process_time() - start
            r["cpu_s"] = cpu if cpu > 10.0 else None  # None: a finished run read back
            r["dt"] = cd.open(out).config["dt"]
            rows[f"state{k} S={s:g}" + (" follow" if a.follow_inlet else "")] = r
            print(f"state {k}, S = {s:g}: {r['efficiency']} ({cpu:.0f} CPU s)")
    result = {"scales": [s for s, _ in scales], "runs": rows}
    (a.out / "backwash_inertia.json").write_text(json.dumps(result, indent=2))
    (a.out / "backwash_inertia.md").write_text(markdown(rows))
    return result


def markdown(rows: dict[str, dict[str, Any]]) -> str:
    """The table: per run the step, the attached count and the efficiency per step."""
    first = next(iter(rows.values()))
    steps = sorted(set(first["velocity"]), key=first["velocity"].index)
    head = ["run", "dt (s)", "attached", *(f"{v * 1e3:g} mm/s" for v in steps), "CPU s"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, r in rows.items():
        eff = [f"{e:.3f}" for e in r["efficiency"]]
        cpu = "–" if r["cpu_s"] is None else f"{r['cpu_s']:.0f}"
        line = [name, f"{r['dt']:.3g}", str(r["attached_initial"]), *eff, cpu]
        lines.append("| " + " | ".join(line) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
