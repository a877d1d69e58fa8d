#!/usr/bin/env bash
# Paired alternating runs of two `bench_bed` binaries on the same bed: the comparison that
# survives a noisy shared machine. Each round runs both (the order alternated between
# rounds), and the summary is the median of the per-round time ratios B/A with its
# interquartile range, and the ratio of the two minima.
#
#   bash benches/paired_runs.sh ROUNDS STEPS "ARGS" A B
#
# e.g. (the engine before and after a change, built into two copies of bench_bed):
#   BED=/tmp/colloidem-bench/beds/bed10k.data \
#     bash benches/paired_runs.sh 16 120 "--colloid --lubrication" /tmp/before /tmp/after
#
# Environment: BED (default /tmp/colloidem-bench/beds/bed10k.data, written by
# compare_liggghts.sh), THREADS (default 1). Needs python3.
set -euo pipefail

if [ $# -ne 5 ]; then
  sed -n '2,14p' "$0" >&2
  exit 2
fi
rounds=$1 steps=$2 args=$3 a=$4 b=$5
bed=${BED:-/tmp/colloidem-bench/beds/bed10k.data}
threads=${THREADS:-1}
[ -f "$bed" ] || { echo "no bed at $bed (set BED)" >&2; exit 1; }

loop_seconds() {
  # shellcheck disable=SC2086
  "$1" --data "$bed" --steps "$steps" --threads "$threads" $args |
    grep -oE '^  loop [0-9.]+ s' | awk '{print $2}'
}

for k in $(seq "$rounds"); do
  if [ $((k % 2)) -eq 0 ]; then order="a b"; else order="b a"; fi
  for which in $order; do
    if [ "$which" = a ]; then echo "a $(loop_seconds "$a")"; else echo "b $(loop_seconds "$b")"; fi
  done
done | python3 -c '
import statistics, sys
rows = [line.split() for line in sys.stdin]
ta = [float(t) for w, t in rows if w == "a"]
tb = [float(t) for w, t in rows if w == "b"]
r = sorted(y / x for x, y in zip(ta, tb))
q = len(r) // 4
print(f"B/A median {statistics.median(r):.3f} (IQR {r[q]:.3f}-{r[-q - 1]:.3f}); "
      f"minima A {min(ta):.3f} s, B {min(tb):.3f} s, ratio {min(tb) / min(ta):.3f}; {len(r)} rounds")
'
