#!/usr/bin/env bash
# CI's regression check on the CPU speed of the user's command, at the smoke size: `coxa sweep`
# end to end (bench_sweep_e2e.sh, the small phantom, one thread) against a calibration run in
# the same job on the same machine (coxa_bench_sweep's smoke sweep, one thread), so the check
# reads a ratio, not a machine's absolute speed: the sweep's seconds per pose (solve, coverage,
# file: the command's own "timings_s.sweep") over the calibration's seconds per pose solve.
# The limit is the ratio recorded in bench/cpu_regression_baseline.json times its "factor"
# (the margin for a shared CI machine's noise and a different CPU; bench/RESULTS.md says how the
# baseline was measured). A slower per-pose path in the driver, the coverage or the writer
# raises the ratio; one that halves the speed fails.
# Usage: bench/check_cpu_regression.sh COXA COXA_BENCH_SWEEP WORK [BASELINE_JSON]
# Prints one JSON object (the ratio, the baseline, the limit and the raw numbers); exits 1 if the
# ratio is over the limit, 2 if a run fails.
set -euo pipefail
coxa=$1; bench=$2; work=$3
here=$(cd "$(dirname "$0")" && pwd)
baseline_file=${4:-$here/cpu_regression_baseline.json}
mkdir -p "$work"
num() { sed -n "s/.*\"$1\": *\([-0-9.eE+]*\).*/\1/p" <<<"$2" | head -1; }
baseline=$(num ratio "$(cat "$baseline_file")"); factor=$(num factor "$(cat "$baseline_file")")
[ -n "$baseline" ] && [ -n "$factor" ] || { echo "no ratio/factor in $baseline_file" >&2; exit 2; }

# The calibration: the median of 5 repetitions of the smoke sweep (64 poses, 1k triangles).
"$bench" --benchmark_filter='^BM_Sweep/13/0/1/8/' --benchmark_repetitions=5 \
  --benchmark_report_aggregates_only=true --benchmark_out="$work/calibration.json" \
  --benchmark_out_format=json >/dev/null || { echo "calibration benchmark failed" >&2; exit 2; }
cal=$(tr -d '\n' <"$work/calibration.json" | grep -o '"name": *"BM_Sweep/13/0/1/8/[a-z_]*median"[^}]*' || true)
cal_ms=$(num real_time "$cal"); cal_unit=$(sed -n 's/.*"time_unit": *"\([a-z]*\)".*/\1/p' <<<"$cal")
cal_poses=64
[ -n "$cal_ms" ] || { echo "no median in $work/calibration.json" >&2; exit 2; }
per_solve_s=$(awk -v t="$cal_ms" -v u="$cal_unit" -v n="$cal_poses" \
  'BEGIN { s = (u == "ns") ? 1e-9 : (u == "us") ? 1e-6 : (u == "ms") ? 1e-3 : 1; printf "%.9g", t * s / n }')

# The user's command, best of 3 (the least disturbed run on a shared machine).
best=""
for _ in 1 2 3; do
  run=$("$here/bench_sweep_e2e.sh" "$coxa" "$work/e2e" cpu 400 small --threads 1) || { echo "e2e failed" >&2; exit 2; }
  poses=$(num poses "$run"); sweep_s=$(num sweep "$(sed -n 's/.*"timings_s": *\({[^}]*}\).*/\1/p' <<<"$run")")
  per=$(awk -v s="$sweep_s" -v p="$poses" 'BEGIN { printf "%.9g", s / p }')
  best=$(awk -v a="$per" -v b="$best" 'BEGIN { print (b == "" || a < b) ? a : b }')
done
ratio=$(awk -v a="$best" -v b="$per_solve_s" 'BEGIN { printf "%.4g", a / b }')
limit=$(awk -v r="$baseline" -v f="$factor" 'BEGIN { printf "%.4g", r * f }')
ok=$(awk -v r="$ratio" -v l="$limit" 'BEGIN { print (r <= l) ? "true" : "false" }')
printf '{"ratio": %s, "baseline_ratio": %s, "factor": %s, "limit": %s, "ok": %s, "e2e_sweep_s_per_pose": %s, "calibration_s_per_solve": %s, "poses": %s}\n' \
  "$ratio" "$baseline" "$factor" "$limit" "$ok" "$best" "$per_solve_s" "$poses"
[ "$ok" = true ] || { echo "the sweep's seconds per pose are $ratio calibration solves, over the limit $limit ($baseline x $factor)" >&2; exit 1; }
