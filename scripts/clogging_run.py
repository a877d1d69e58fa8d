"""One run of study 1 (``cases/clogging_topologies.py``) at full size, continued from its
file or from its carried checkpoint: ``python scripts/clogging_run.py VARIANT TOPOLOGY
[--out out/clogging_topologies] [--carry cases/in_progress/clogging_topologies]``.

The runs of study 1 take hours each; this runs one of them (in the same file the whole
case writes, ``OUT/VARIANT/TOPOLOGY.h5``) so that several go on side by side, each
keeping its compact checkpoint in the carry folder while under way. The whole case run
afterwards with ``--resume`` takes the finished files as they are and writes the summary.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import colloidem as cd
from colloidem import studies

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variant")
    ap.add_argument("topology", choices=cd.geometry.TOPOLOGIES)
    ap.add_argument("--out", default="out/clogging_topologies", help="the case's output folder")
    ap.add_argument(
        "--carry",
        default=str(ROOT / "cases" / "in_progress" / "clogging_topologies"),
        help="where the compact checkpoint is kept while the run is under way",
    )
    args = ap.parse_args()
    case = cd.sweep.load_case(ROOT / "cases" / "clogging_topologies.py")
    module = sys.modules[case.function.__module__]
    if args.variant not in module.VARIANTS:
        ap.error(f"variant {args.variant!r}: one of {sorted(module.VARIANTS)}")
    p = {k: float(v.default) for k, v in case.parameters.items()}
    out = Path(args.out)
    folder = out / args.variant
    folder.mkdir(parents=True, exist_ok=True)
    resume = studies.RESUME.set(True)
    carry = studies.CARRY.set((out, Path(args.carry)))
    try:
        r = module.run_one(folder, args.topology, module.VARIANTS[args.variant], False, p)
    finally:
        studies.RESUME.reset(resume)
        studies.CARRY.reset(carry)
    (folder / f"{args.topology}.json").write_text(json.dumps(r, indent=2, default=str))
    print(f"wrote {folder / args.topology}.json")


if __name__ == "__main__":
    main()
