#!/usr/bin/env bash
# Side-by-side throughput comparison of colloidem's DEM engine with LIGGGHTS on the same
# dense settled bed (the peer runs of shared/peers/liggghts/bench/: d = 5 µm spheres,
# Hertz + tangential history + rolling friction cdt, E = 3.6e6 Pa, ν = 0.45, e = 0.95,
# μ = 0.5, μ_r = 0.1, dt = 1e-8 s, gravity 7.2e4 m/s², x,y periodic, wall at z = 0).
#
#   bash benches/compare_liggghts.sh            (≈ 12–15 min on the 2-core machine)
#
# Needs: liggghts + mpirun (`apt-get install -y liggghts`), python3, /usr/bin/time, cargo;
# perf (`apt-get install -y linux-perf`) for the profile (skipped if absent).
# Environment (defaults): WORK=/tmp/colloidem-bench (scratch: beds, logs, summary),
# PEER=/work/shared/peers/liggghts/bench (peer inputs, used in place / copied to WORK),
# CARGO_TARGET_DIR=/tmp/target-bench, REPEATS=2, S1K=20000 S10K=5000 S50K=1000 S200K=250
# (steps per timed run; 5e7 particle-steps at 10k/50k/200k), REBUILD_BEDS=0, PROFILE=1,
# QUIET_WAIT=60 (s to wait before each 2-thread/2-rank run for other jobs to finish; 0 = never),
# QUIET_BUDGET=300 (s of such waiting in total).
#
# What it does:
#  1. builds the beds with LIGGGHTS exactly as the peer README says (in.prep_bed 20×20×25 →
#     bed10k.restart; write_data + replicate_data.py ×5 along x + in.make_bed50k → bed50k.restart;
#     in.prep_bed 10×10×10 → bed1k.restart) and exports each restart with write_data
#     (the peer's in.write_data10k with the file names substituted at run time), so both
#     programs start from the same particle positions;
#  2. per repeat, alternating: ours 1 thread, LIGGGHTS 1 core, ours 2 threads, LIGGGHTS 2 MPI
#     ranks, at 10k and 50k (same steps, same dt); at 10k also ours with xDLVO + lubrication
#     on 1 and 2 threads; the 1k bed: LIGGGHTS 1 core, ours contact-only and ours with
#     xDLVO + lubrication (LIGGGHTS has no colloid forces);
#  3. ours at 200k (the 50k bed replicated 4× along y by the loader), 1 and 2 threads;
#  4. one perf profile of ours (10k, 1 thread, contact-only and colloid + lubrication);
#  5. writes WORK/summary.md (tables, ratios, verdicts) from WORK/runs.tsv.
# The 1-minute load average and the busy processes are recorded before every run.
# LIGGGHTS time = its "Loop time" (run loop only); ours = the `sim.step(steps)` call after
# one warm-up step (neighbour build + first forces), both exclude setup.
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/.." && pwd)
PEER=${PEER:-/work/shared/peers/liggghts/bench}
WORK=${WORK:-/tmp/colloidem-bench}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-/tmp/target-bench}
REPEATS=${REPEATS:-2}
S1K=${S1K:-20000}
S10K=${S10K:-5000}
S50K=${S50K:-1000}
S200K=${S200K:-250}
REBUILD_BEDS=${REBUILD_BEDS:-0}
PROFILE=${PROFILE:-1}

for tool in liggghts mpirun python3 cargo; do
  command -v "$tool" > /dev/null || { echo "missing $tool (LIGGGHTS: apt-get install -y liggghts)" >&2; exit 1; }
done
[ -x /usr/bin/time ] || { echo "missing /usr/bin/time (apt-get install -y time)" >&2; exit 1; }
for f in in.prep_bed in.write_data10k in.make_bed50k in.bench_bed replicate_data.py; do
  [ -f "$PEER/$f" ] || { echo "missing peer input $PEER/$f" >&2; exit 1; }
done

mkdir -p "$WORK/beds" "$WORK/logs"
BEDS=$WORK/beds
LOGS=$WORK/logs
RUNS=$WORK/runs.tsv
CMDS=$LOGS/commands.txt
: > "$CMDS"
HELPER=$ROOT/benches/liggghts_data.py
started=$(date +%s)

log() { echo "[$(date -u +%H:%M:%S)] $*"; }
load1() { cut -d' ' -f1 /proc/loadavg; }
busy() { top -bn1 | awk 'NR>7 && $9+0>20 {printf "%s(%s%%) ", $12, $9}'; }
# Other jobs on this shared machine take a whole core while they run (sched_autogroup: the
# CPUs are shared per session, not per thread), which halves any 2-thread/2-rank run. Before
# each 2-thread/2-rank run wait up to QUIET_WAIT s for no other process above 20 % CPU, at
# most QUIET_BUDGET s in total; the busy list recorded with every run says whether it was quiet.
QUIET_WAIT=${QUIET_WAIT:-60}
QUIET_BUDGET=${QUIET_BUDGET:-300}
waited=0
wait_quiet() {
  local t0; t0=$(date +%s)
  while [ -n "$(busy)" ] && [ $(( $(date +%s) - t0 )) -lt "$QUIET_WAIT" ] && [ "$waited" -lt "$QUIET_BUDGET" ]; do
    sleep 3; waited=$(( waited + 3 ))
  done
}

# ---------------------------------------------------------------- 0. build ours
log "building bench_bed (release, CARGO_TARGET_DIR=$CARGO_TARGET_DIR)"
(cd "$ROOT" && cargo build --release -q -p colloidem-core --example bench_bed)
OURS=$CARGO_TARGET_DIR/release/examples/bench_bed

# ---------------------------------------------------------------- 1. beds
peer_sum=$(cat "$PEER"/in.prep_bed "$PEER"/in.write_data10k "$PEER"/in.make_bed50k "$PEER"/replicate_data.py | md5sum | cut -d' ' -f1)
if [ "$REBUILD_BEDS" = 1 ] || [ "$(cat "$BEDS/peer.md5" 2>/dev/null)" != "$peer_sum" ] \
   || [ ! -f "$BEDS/bed50k.data" ] || [ ! -f "$BEDS/bed1k.data" ]; then
  log "building the beds with LIGGGHTS (peer inputs from $PEER)"
  rm -f "$BEDS"/*
  cp "$PEER"/in.prep_bed "$PEER"/in.write_data10k "$PEER"/in.make_bed50k "$PEER"/in.bench_bed "$PEER"/replicate_data.py "$BEDS"/
  (
    cd "$BEDS"
    run() { echo "[$(date -Is)] (beds) $*" >> "$CMDS"; "$@" > /dev/null; }
    # the peer's make_beds.sh, step by step
    run liggghts -in in.prep_bed -var nx 20 -var ny 20 -var nz 25 -var out bed10k.restart -log log.prep_bed10k
    run liggghts -in in.write_data10k -log log.write_data10k
    run python3 replicate_data.py bed10k.data bed50k.data 5
    run liggghts -in in.make_bed50k -log log.make_bed50k
    # export bed50k.restart (what LIGGGHTS runs, after its 200-step relax) as data
    sed 's/bed10k/bed50k/g' in.write_data10k > in.write_data50k
    run liggghts -in in.write_data50k -log log.write_data50k
    # the 1k bed, built the same way
    run liggghts -in in.prep_bed -var nx 10 -var ny 10 -var nz 10 -var out bed1k.restart -log log.prep_bed1k
    sed 's/bed10k/bed1k/g' in.write_data10k > in.write_data1k
    run liggghts -in in.write_data1k -log log.write_data1k
  )
  echo "$peer_sum" > "$BEDS/peer.md5"
else
  log "reusing the beds in $BEDS (REBUILD_BEDS=1 to rebuild)"
fi
cp "$PEER/in.bench_bed" "$BEDS/"

printf 'program\ttag\trepeat\tN\tpar\tsteps\tmodel\twall_s\tpsps\tcontacts\tpeak_rss_mb\tengine_b_per_particle\tliggghts_mem_mb\tload1\tbusy\tcpu_s\n' > "$RUNS"

# ---------------------------------------------------------------- runs
# ours TAG REPEAT N DATA STEPS THREADS MODEL [extra args]
ours() {
  local tag=$1 rep=$2 n=$3 data=$4 steps=$5 threads=$6 model=$7; shift 7
  if [ "$threads" -gt 1 ]; then wait_quiet; fi
  local l; l=$(load1); local b; b=$(busy)
  local out=$LOGS/ours_${tag}_r${rep}.log
  local cmd=("$OURS" --data "$BEDS/$data" --steps "$steps" --threads "$threads" --tag "$tag" "$@")
  echo "[$(date -Is)] load1=$l ${cmd[*]}" >> "$CMDS"
  /usr/bin/time -f "TIME maxrss_kb=%M user=%U sys=%S" "${cmd[@]}" > "$out" 2>&1 || { cat "$out" >&2; exit 1; }
  local res; res=$(grep '^RESULT' "$out")
  get() { echo "$res" | tr ' ' '\n' | awk -F= -v k="$1" '$1==k {print $2}'; }
  printf 'ours\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t-\t%s\t%s\t%s\n' "$tag" "$rep" "$(get n)" "$threads" "$steps" "$model" \
    "$(get wall_s)" "$(get psps)" "$(get contacts_pair)" "$(get peak_rss_mb)" "$(get engine_b_per_particle)" "$l" "${b:-none}" "$(get cpu_s)" >> "$RUNS"
  log "ours     $(printf '%-14s' "$tag") N=$n threads=$threads steps=$steps: $(get psps) particle-steps/s (load before $l)"
}

# lig TAG REPEAT N RESTART STEPS RANKS
lig() {
  local tag=$1 rep=$2 n=$3 rst=$4 steps=$5 np=$6
  if [ "$np" -gt 1 ]; then wait_quiet; fi
  local l; l=$(load1); local b; b=$(busy)
  local lg=$LOGS/liggghts_${tag}_r${rep}.log
  local cmd=(liggghts -in in.bench_bed -var rst "$rst" -var nsteps "$steps" -log "$lg")
  if [ "$np" -gt 1 ]; then cmd=(mpirun --allow-run-as-root -np "$np" "${cmd[@]}"); fi
  echo "[$(date -Is)] load1=$l (cd $BEDS) ${cmd[*]}" >> "$CMDS"
  (cd "$BEDS" && /usr/bin/time -f "TIME maxrss_kb=%M user=%U sys=%S" "${cmd[@]}" > "$lg.screen" 2>&1) || { tail "$lg.screen" >&2; exit 1; }
  local wall mem cn rss psps cpu
  read -r wall mem cn < <(python3 "$HELPER" log "$lg")
  rss=$(awk -F'maxrss_kb=' '/^TIME/ {split($2, a, " "); printf "%.2f", a[1] / 1000}' "$lg.screen")
  # CPU time of the run loop: process user+sys minus that of the same input run for 0 steps
  cpu=$(awk '/^TIME/ {for (i = 1; i <= NF; i++) {split($i, a, "="); v[a[1]] = a[2]}; printf "%.2f", v["user"] + v["sys"] - '"$(setup_cpu "$rst")"'}' "$lg.screen")
  if [ "$np" -gt 1 ]; then rss=-; cpu=-; fi   # /usr/bin/time sees mpirun, not the ranks
  psps=$(python3 -c "print('%.4e' % ($n * $steps / $wall))")
  printf 'liggghts\t%s\t%s\t%s\t%s\t%s\tcontact\t%s\t%s\t%s\t%s\t-\t%s\t%s\t%s\t%s\n' "$tag" "$rep" "$n" "$np" "$steps" \
    "$wall" "$psps" "$cn" "$rss" "$mem" "$l" "${b:-none}" "$cpu" >> "$RUNS"
  log "LIGGGHTS $(printf '%-14s' "$tag") N=$n ranks=$np steps=$steps: $psps particle-steps/s (load before $l)"
}

# process CPU time of LIGGGHTS' setup (read_restart, first neighbour build and forces, exit) per bed,
# from a 0-step run, subtracted from the timed runs' CPU time
declare -A SETUP_CPU
setup_cpu() {
  local rst=$1
  if [ -z "${SETUP_CPU[$rst]:-}" ]; then
    (cd "$BEDS" && /usr/bin/time -f "TIME user=%U sys=%S" -o "$LOGS/setup_$rst.time" \
      liggghts -in in.bench_bed -var rst "$rst" -var nsteps 0 -log "$LOGS/setup_$rst.log" > /dev/null 2>&1)
    SETUP_CPU[$rst]=$(awk '/^TIME/ {for (i = 1; i <= NF; i++) {split($i, a, "="); v[a[1]] = a[2]}; printf "%.2f", v["user"] + v["sys"]}' "$LOGS/setup_$rst.time")
  fi
  echo "${SETUP_CPU[$rst]}"
}
for rst in bed1k.restart bed10k.restart bed50k.restart; do setup_cpu "$rst" > /dev/null; done

CL=(--colloid --lubrication)
for rep in $(seq 1 "$REPEATS"); do
  log "repeat $rep of $REPEATS"
  # 10k: the alternating four, then colloid + lubrication right after
  ours 10k_1t        "$rep" 10000 bed10k.data  "$S10K" 1 contact
  lig  10k_1c        "$rep" 10000 bed10k.restart "$S10K" 1
  ours 10k_2t        "$rep" 10000 bed10k.data  "$S10K" 2 contact
  lig  10k_2r        "$rep" 10000 bed10k.restart "$S10K" 2
  ours 10k_1t_cl     "$rep" 10000 bed10k.data  "$S10K" 1 colloid+lub "${CL[@]}"
  ours 10k_2t_cl     "$rep" 10000 bed10k.data  "$S10K" 2 colloid+lub "${CL[@]}"
  # 50k
  ours 50k_1t        "$rep" 50000 bed50k.data  "$S50K" 1 contact
  lig  50k_1c        "$rep" 50000 bed50k.restart "$S50K" 1
  ours 50k_2t        "$rep" 50000 bed50k.data  "$S50K" 2 contact
  lig  50k_2r        "$rep" 50000 bed50k.restart "$S50K" 2
  # 1k (LIGGGHTS has no colloid forces: contact-only there)
  lig  1k_1c         "$rep" 1000  bed1k.restart  "$S1K" 1
  ours 1k_1t         "$rep" 1000  bed1k.data   "$S1K" 1 contact
  ours 1k_1t_cl      "$rep" 1000  bed1k.data   "$S1K" 1 colloid+lub "${CL[@]}"
  ours 1k_2t_cl      "$rep" 1000  bed1k.data   "$S1K" 2 colloid+lub "${CL[@]}"
done

log "scaling: 200k = the 50k bed replicated 4x along y"
ours 200k_1t 1 200000 bed50k.data "$S200K" 1 contact --replicate-y 4
ours 200k_2t 1 200000 bed50k.data "$S200K" 2 contact --replicate-y 4
# the engine's default skin (0.1 a) instead of LIGGGHTS' 0.25 d, for reference
ours 10k_1t_skin_engine 1 10000 bed10k.data "$S10K" 1 contact --skin engine

# ---------------------------------------------------------------- profile
PROF=$WORK/profile.txt
: > "$PROF"
if [ "$PROFILE" = 1 ] && command -v perf > /dev/null; then
  for model in contact colloid+lub; do
    extra=(); [ "$model" = colloid+lub ] && extra=("${CL[@]}")
    data=$WORK/perf_${model/+/_}.data
    echo "[$(date -Is)] perf record -e cpu-clock -F 1999 -g -o $data $OURS --data $BEDS/bed10k.data --steps 500 --threads 1 ${extra[*]}" >> "$CMDS"
    perf record -e cpu-clock -F 1999 -g -o "$data" "$OURS" --data "$BEDS/bed10k.data" --steps 500 --threads 1 "${extra[@]}" > /dev/null 2>&1
    {
      echo "## perf, 10k bed, 1 thread, 500 steps, $model (self time, cpu-clock samples)"
      perf report -i "$data" --no-children --percent-limit 0.8 --stdio -g none 2> /dev/null | grep -E '^ +[0-9]' | head -20
      echo
    } >> "$PROF"
  done
  log "profile written to $PROF"
else
  echo "(perf not available: apt-get install -y linux-perf)" >> "$PROF"
fi

# ---------------------------------------------------------------- summary
python3 "$HELPER" summary "$RUNS" "$PROF" > "$WORK/summary.md"
{
  echo
  echo "Machine: $(nproc) vCPU, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(free -g | awk '/^Mem/ {print $2}') GB;"
  echo "date $(date -u -Is); script wall time $(( $(date +%s) - started )) s; commands with timestamps in $CMDS."
} >> "$WORK/summary.md"
echo "Waited ${waited} s in total for other jobs to finish before 2-thread/2-rank runs." >> "$WORK/summary.md"
log "summary: $WORK/summary.md"
cat "$WORK/summary.md"
