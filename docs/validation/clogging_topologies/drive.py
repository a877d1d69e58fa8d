"""Full-size study 1, base variant, one topology per process (so each finishes on its own)."""
import json, sys, time
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[4] / "cases"))
import clogging_topologies as ct

topology = sys.argv[1]
out = Path(sys.argv[2] if len(sys.argv) > 2 else "out/clogging_full/base")
out.mkdir(parents=True, exist_ok=True)
p = {k: float(v.default) for k, v in ct.PARAMETERS.items()}
t0 = time.time(); c0 = time.process_time()
r = ct.run_one(out, topology, ct.VARIANTS["base"], False, p)
r["wall_s"] = time.time() - t0
r["cpu_s"] = time.process_time() - c0
(out / f"{topology}.json").write_text(json.dumps(r, indent=1))
print(json.dumps(r)[:2000])
