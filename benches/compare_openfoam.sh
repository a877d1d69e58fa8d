#!/bin/bash
# Side by side with OpenFOAM (issue 4): icoFoam and colloidem-fluid on the same icoFoam
# duct meshes (131 072 and 1 048 576 cells, shared/peers/openfoam/throughput/box), 1 and 2
# threads/ranks, the same tolerances (p 1e-6, U 1e-7 relative), run one after the other
# in one invocation so both see the same machine load; then the plane-Poiseuille error
# at 4/8/16/32 cells across (simpleFoam inletOutlet/periodic vs our solver).
#
# Usage: bash benches/compare_openfoam.sh            (both sizes, ~15 min on 2 cores)
#        SIZES=32 bash benches/compare_openfoam.sh   (131k cells only)
# Needs OpenFOAM v1912 (`apt-get install -y openfoam`, installed here if missing) and
# cargo. The peer case files are copied to a scratch directory; nothing under
# /work/shared is written. Output: a markdown table on stdout and in $OUT
# (default /tmp/openfoam_comparison.md), to paste into benches/RESULTS.md.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
REPO=$(dirname "$HERE")
PEER=${PEER:-/work/shared/peers/openfoam}
SIZES=${SIZES:-"32 64"}
OUT=${OUT:-/tmp/openfoam_comparison.md}
SCRATCH=$(mktemp -d /tmp/compare_openfoam.XXXXXX)
trap 'rm -rf "$SCRATCH"' EXIT

if ! command -v icoFoam > /dev/null; then
  echo "installing OpenFOAM (apt-get install -y openfoam)" >&2
  apt-get install -y openfoam > "$SCRATCH/apt.log" 2>&1
fi
cp -r "$PEER"/{env.sh,throughput,poiseuille} "$SCRATCH/"
mkdir -p "$SCRATCH/results" "$SCRATCH/runs"

load() { cut -d' ' -f1 /proc/loadavg; }

echo "## OpenFOAM comparison ($(date -u +%FT%TZ), $(nproc) cores, load at start $(load))" | tee "$OUT"

# 1. icoFoam throughput, then ours, on each mesh
(cd "$SCRATCH/throughput" && SIZES="$SIZES" REPS=1 bash run_throughput.sh GAMG > "$SCRATCH/ico.out" 2>&1)
(cd "$REPO" && cargo test --release -q -p colloidem-fluid --test throughput -- --ignored --nocapture \
  > "$SCRATCH/ours.out" 2>&1)

python3 - "$SCRATCH/results/throughput.csv" "$SCRATCH/ours.out" "$SIZES" <<'EOF' | tee -a "$OUT"
import csv, sys
ico_csv, ours_out, sizes = sys.argv[1], sys.argv[2], sys.argv[3].split()
ico = {}
for r in csv.DictReader(open(ico_csv)):
    ico[(int(r["cells"]), int(r["ranks"]))] = (float(r["cell_updates_per_s_excl1"]), r["load1"])
ours = {}
for line in open(ours_out):
    f = [x.strip() for x in line.strip().strip("|").split("|")]
    if len(f) >= 6 and f[0].split()[0].isdigit() and "coupled" not in f[0]:
        ours[(int(f[0]), int(f[1]))] = (float(f[5]), f[2])
print()
print("| cells | threads | icoFoam cell-updates/s (load) | colloidem cell-updates/s (load) | ratio |")
print("|---|---|---|---|---|")
for n in sizes:
    cells = 4 * int(n) ** 3
    for t in (1, 2):
        if (cells, t) in ico and (cells, t) in ours:
            (a, la), (b, lb) = ico[(cells, t)], ours[(cells, t)]
            print(f"| {cells} | {t} | {a:.3g} ({la}) | {b:.3g} ({lb}) | {b / a:.2f} |")
EOF

# 2. Poiseuille error at 4/8/16/32 cells across
(cd "$SCRATCH/poiseuille" && bash run_poiseuille.sh > "$SCRATCH/pois_of.out" 2>&1)
(cd "$REPO" && cargo test --release -q -p colloidem-fluid --test poiseuille -- --nocapture \
  > "$SCRATCH/pois_ours.out" 2>&1)
{
  echo
  echo "Plane Poiseuille, OpenFOAM (results/poiseuille.csv):"
  echo
  echo '```'
  cat "$SCRATCH/results/poiseuille.csv"
  echo '```'
  echo
  echo "colloidem-fluid (tests/poiseuille.rs output):"
  echo
  echo '```'
  grep -E "N *=|err|error" "$SCRATCH/pois_ours.out" || true
  echo '```'
} | tee -a "$OUT"
