#!/usr/bin/env bash
# The headline number: what a user's `coxa sweep` achieves end to end (wall time of the whole
# command and poses per second: model read, fragment cut, every pose solved with coverage,
# /sweep written) on a CT-derived model - the dysplastic phantom CT (LCE 10) through coxa's
# own segmentation - per backend and grid size. The kernel-only numbers come from
# coxa_bench_cuda_sweep (bench/RESULTS.md puts the two side by side).
# Usage: bench/bench_sweep_e2e.sh COXA WORK "BACKENDS" "POSES..." [SIZE] [EXTRA_ARGS...]
#   BACKENDS  e.g. "cpu cuda"; POSES e.g. "10000 100000 1000000" (each a square grid, rounded)
#   SIZE      phantom size: small | medium (default) | full
#   EXTRA     passed to `coxa sweep` (e.g. --threads 16)
# EDGE_MM=0.75 sets joint_surface.target_edge_mm for the model (default: the config's, 2 mm,
# about 2,800 springs; 0.75 mm gives about 20,000, the GPU benchmarks' size).
# GRID="--anterior -10:40:1 --lateral -10:40:1 --axial -10:10:1" replaces the square grid (POSES
# is then a label only, one run per backend): e.g. issue #19's 54,621-pose 3-D grid, with
# EXTRA "--set load.cases=[...]" for its three load cases.
# Prints one JSON array on stdout: per run backend, device, springs, poses, wall_s,
# poses_per_s, sweep_s (the command's own timing), failed_poses, timings_s (where the command's
# seconds went: its --json "timings_s") and the CUDA coverage policy (COXA_CUDA_COVERAGE_POLICY,
# "default" when unset). Exits 1 if a run fails.
set -euo pipefail
coxa=$1; work=$2; backends=$3; counts=$4; size=${5:-medium}
shift $(( $# < 5 ? $# : 5 ))
mkdir -p "$work"
edge=${EDGE_MM:-}
ct="$work/ct-lce10-$size.nii.gz"; model="$work/model-$size${edge:+-edge$edge}.h5"
[ -f "$ct" ] || "$coxa" phantom --quiet --size "$size" --format nifti --lce 10 --out "$ct"
[ -f "$model" ] && [ -f "$model.json" ] ||
  "$coxa" prepare "$ct" --quiet --json --side right ${edge:+--set joint_surface.target_edge_mm=$edge} \
    --out "$model" >"$model.json"
springs=$(sed -n 's/.*"springs": *\([0-9]*\).*/\1/p' "$model.json")
field() { sed -n "s/.*\"$1\": *\"\{0,1\}\([^,\"}]*\)\"\{0,1\}.*/\1/p" <<<"$2"; }
sep=""; echo "["
for backend in $backends; do
  for poses in $counts; do
    # A square grid over -20..30 deg on both axes with about `poses` poses.
    n=$(awk -v p="$poses" 'BEGIN { n = int(sqrt(p) + 0.5); print (n < 2 ? 2 : n) }')
    step=$(awk -v n="$n" 'BEGIN { printf "%.10g", 50.0 / (n - 1) }')
    grid=${GRID:-"--anterior -20:30:$step --lateral -20:30:$step"}
    t0=$(date +%s.%N)
    # Exit 4 (no pose within the coverage limits of [optimum]: the CT phantom's planar-rim socket
    # breaks the wall limits) still solved and wrote every pose: the timing stands.
    rc=0
    # $grid unquoted on purpose: it is a list of options.
    # shellcheck disable=SC2086
    json=$("$coxa" sweep "$model" --quiet --json --backend "$backend" $grid \
             --out "$work/sweep.h5" "$@") || rc=$?
    [ "$rc" -eq 0 ] || [ "$rc" -eq 4 ] || { echo "coxa sweep exited $rc: $json" >&2; exit 1; }
    t1=$(date +%s.%N)
    done_poses=$(field poses "$json"); [ -n "$done_poses" ] || { echo "no poses in: $json" >&2; exit 1; }
    timings=$(sed -n 's/.*"timings_s": *\({[^}]*}\).*/\1/p' <<<"$json"); [ -n "$timings" ] || timings=null
    awk -v b="$backend" -v d="$(field device "$json")" -v s="$springs" -v p="$done_poses" \
        -v t0="$t0" -v t1="$t1" -v sw="$(field seconds "$json")" -v f="$(field failed_poses "$json")" -v sep="$sep" \
        -v tm="$timings" -v cp="${COXA_CUDA_COVERAGE_POLICY:-default}" \
        'BEGIN { w = t1 - t0; printf "%s  {\"backend\": \"%s\", \"device\": \"%s\", \"springs\": %d, \"poses\": %d, \"wall_s\": %.3f, \"poses_per_s\": %.1f, \"sweep_s\": %s, \"failed_poses\": %d, \"coverage_policy\": \"%s\", \"timings_s\": %s}\n", sep, b, d, s, p, w, p / w, sw, f, cp, tm }'
    sep=","
  done
done
echo "]"
rm -f "$work/sweep.h5"
