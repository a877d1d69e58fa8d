"""Full-size study 1, one topology of one variant per process (so that runs can go side
by side and each finishes on its own):

    python drive.py TOPOLOGY [OUT_DIR] [VARIANT] [DURATION_S]

Writes the case's run of that topology and variant (default ``base``) into OUT_DIR
(default ``out/clogging_full/VARIANT``), resuming it if its file is there, and
``TOPOLOGY.json`` with its summary keys and the wall and CPU time. DURATION_S replaces
the case's 30 ms filtration time.
"""

import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "cases"))
import clogging_topologies as ct  # noqa: E402

from colloidem.studies import RESUME  # noqa: E402

topology = sys.argv[1]
variant = sys.argv[3] if len(sys.argv) > 3 else "base"
out = Path(sys.argv[2] if len(sys.argv) > 2 else f"out/clogging_full/{variant}")
out.mkdir(parents=True, exist_ok=True)
p = {k: float(v.default) for k, v in ct.PARAMETERS.items()}
if len(sys.argv) > 4:
    p["duration"] = float(sys.argv[4])
RESUME.set(True)
t0, c0 = time.time(), time.process_time()
r = ct.run_one(out, topology, ct.VARIANTS[variant], False, p)
r["wall_s"] = time.time() - t0
r["cpu_s"] = time.process_time() - c0
(out / f"{topology}.json").write_text(json.dumps(r, indent=1))
print(json.dumps(r)[:2000])
