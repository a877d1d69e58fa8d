"""The convergence table of a study's observables (docs/validation.md): the case run at
its production settings with three seeds, and at two more coupling intervals and one
smaller time step with the first seed; each observable's mean and spread over the seeds,
and for every other setting its deviation from that mean against the spread.

    python scripts/convergence.py cases/temperature.py --out OUT \\
        --set duration=0.01 --metric "CPS-PA 10 mM/80/deposited" --metric ...

A metric is a path through the case's summary (keys joined by ``/``). Each run goes to
``OUT/<setting>`` and continues there with ``--resume`` semantics (a finished run is
read back, an unfinished one continues); with ``--carry DIR`` the unfinished runs'
compact checkpoints and the finished settings' summaries are kept in ``DIR``, so the
table can be built over several machines. ``OUT/convergence.json`` and
``OUT/convergence.md`` hold the table.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

import colloidem as cd

#: The other coupling intervals: the production one times these.
COUPLING = (0.5, 2.0)
DT_FRACTION = 0.25


def settings(
    seed: int, production: dict[str, float], extra: tuple[float, ...] = ()
) -> dict[str, dict[str, float]]:
    """The runs of the table: three seeds at the production settings, the first seed at
    half and twice the production coupling interval (and at the ``extra`` intervals)
    and at the smaller step."""
    out = {f"seed {seed + k}": {"seed": seed + k} for k in range(3)}
    base = production["coupling_cfl"]
    intervals = sorted({round(base * f, 12) for f in COUPLING} | set(extra))
    for cfl in (c for c in intervals if c != base):
        out[f"coupling_cfl {cfl:g}"] = {"seed": seed, "coupling_cfl": cfl}
    out[f"dt_fraction {DT_FRACTION:g}"] = {"seed": seed, "dt_fraction": DT_FRACTION}
    return out


def lookup(summary: dict[str, Any], path: str) -> float:
    node: Any = summary
    for key in path.split("/"):
        node = node[key]
    return float(node)


def table(results: dict[str, dict[str, float]], metrics: list[str]) -> dict[str, Any]:
    """Per observable: the seeds' values, mean and spread (sample standard deviation),
    and each other setting's value, its deviation from the first seed's (the seed every
    other setting runs with, so the deviation is the setting's effect alone) and whether
    that lies within the seed spread."""
    seeds = [name for name in results if name.startswith("seed ")]
    rows = {}
    for m in metrics:
        values = np.array([results[s][m] for s in seeds])
        mean, spread = float(values.mean()), float(values.std(ddof=1)) if len(values) > 1 else 0.0
        reference = float(values[0])
        others = {
            name: {
                "value": r[m],
                "deviation": r[m] - reference,
                "within_spread": abs(r[m] - reference) <= max(spread, 1e-300),
            }
            for name, r in results.items()
            if name not in seeds
        }
        rows[m] = {"seeds": values.tolist(), "mean": mean, "spread": spread, "settings": others}
    return rows


def markdown(rows: dict[str, Any]) -> str:
    lines = [
        "| observable | mean ± spread (3 seeds) | setting | value | change from the first seed "
        "| within the spread |",
        "|---|---|---|---|---|---|",
    ]
    for m, r in rows.items():
        for k, (name, o) in enumerate(r["settings"].items()):
            head = f"{m} | {r['mean']:.4g} ± {r['spread']:.2g}" if k == 0 else " | "
            yes = "yes" if o["within_spread"] else "no"
            lines.append(f"| {head} | {name} | {o['value']:.4g} | {o['deviation']:+.4g} | {yes} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("--out", required=True)
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--metric", action="append", required=True)
    ap.add_argument(
        "--carry",
        metavar="DIR",
        help="keep each unfinished run's compact checkpoint and each finished setting's "
        "summary in DIR (e.g. in the repository) so that the table goes on elsewhere",
    )
    ap.add_argument(
        "--coupling",
        action="append",
        type=float,
        default=[],
        metavar="CFL",
        help="a further coupling interval (fraction of a cell) beside half and twice the "
        "production one",
    )
    ap.add_argument(
        "--only",
        action="append",
        default=[],
        metavar="SETTING",
        help='run only this setting (e.g. "coupling_cfl 0.025"); repeatable; the table '
        "is then built from the settings already kept in --carry",
    )
    args = ap.parse_args()
    case = cd.sweep.load_case(args.case)
    given = dict(item.split("=", 1) for item in args.set)
    production = {k: float(v) for k, v in case.resolve(given).items()}
    results: dict[str, dict[str, float]] = {}
    extra = tuple(args.coupling)
    for name, change in settings(int(production["seed"]), production, extra).items():
        tag = name.replace(" ", "_")
        folder = Path(args.out) / tag
        kept = Path(args.carry) / f"{tag}.json" if args.carry else None
        if kept is not None and kept.exists():
            summary = json.loads(kept.read_text())
        elif args.only and name not in args.only:
            continue
        else:
            carry = None if args.carry is None else Path(args.carry) / tag
            summary = cd.sweep.run_case(
                case, folder, params=given | change, resume=True, carry=carry
            )
            if kept is not None:
                kept.write_text(json.dumps(summary))
        results[name] = {m: lookup(summary, m) for m in args.metric}
        print(name, results[name], flush=True)
    rows = table(results, args.metric)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "convergence.json").write_text(
        json.dumps({"case": case.name, "parameters": given, "rows": rows}, indent=2)
    )
    (out / "convergence.md").write_text(markdown(rows))
    print(markdown(rows))


if __name__ == "__main__":
    main()
