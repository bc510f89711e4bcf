#!/bin/bash
# The thesis' controller as a measured baseline: every shipped scene x seeds 1..N
# with `mecanum sim --controller ours` and `--controller thesis` (same simulator,
# same service path, same limits, default noise), one markdown table on stdout:
# per scene and controller the mean (and worst) over the seeds of the true final
# error, RMS and max tracking error, min clearance, and duration over planned.
#
#   scripts/compare-controllers.sh [BUILD_DIR] [SEEDS]      (defaults: build 5)
# Needs jq (Debian package, docs/dependencies.md).
set -euo pipefail
build=${1:-build}
seeds=${2:-5}
. "$(dirname "$0")/sweep-lib.sh"
sweep_setup compare-controllers "$build"
rows="$work/rows.tsv"
for scene in scenes/*.yaml; do
  name=$(basename "$scene" .yaml)
  for controller in ours thesis; do
    for seed in $(seq 1 "$seeds"); do
      dir="$work/$name-$controller-$seed"
      out=$("$bin" sim --scene "$scene" --seed "$seed" --controller "$controller" --report "$dir" 2>&1) || true
      # The first trajectory's duration: what the mission was planned to take.
      planned=$(grep -o 'path of [0-9]* mm, [0-9.]* s' <<<"$out" | head -1 | awk '{print $5}')
      [ -f "$dir/metrics.json" ] || { echo "compare-controllers: $name $controller $seed: no report" >&2; continue; }
      jq -r --arg s "$name" --arg c "$controller" --arg p "${planned:-nan}" '
        .missions[0] as $m |
        [$s, $c, $m.status, $m.true_final_position_error_mm, $m.true_final_heading_error_rad,
         $m.rms_tracking_error_mm, $m.max_tracking_error_mm, .min_clearance_mm,
         ($m.duration_s - ($p | tonumber)), (if .contact then 1 else 0 end)] | @tsv' \
        "$dir/metrics.json" >>"$rows"
    done
  done
done
echo "| scene | controller | reached | final error mm (worst) | final heading rad (worst) | RMS tracking mm (worst) | max tracking mm (worst) | min clearance mm | duration over planned s (worst) | contact |"
echo "|---|---|---|---|---|---|---|---|---|---|"
awk -F'\t' '
  { k = $1 "\t" $2; n[k]++; if ($3 == "reached") r[k]++; c[k] += $10
    for (i = 4; i <= 9; i++) { s[k, i] += $i; if (n[k] == 1 || $i > w[k, i]) w[k, i] = $i; if (n[k] == 1 || $i < lo[k, i]) lo[k, i] = $i } }
  END {
    for (k in n) {
      split(k, p, "\t")
      printf "| %s | %s | %d/%d | %.2f (%.2f) | %.4f (%.4f) | %.2f (%.2f) | %.1f (%.1f) | %.1f | %.2f (%.2f) | %d |\n",
        p[1], p[2], r[k], n[k], s[k,4]/n[k], w[k,4], s[k,5]/n[k], w[k,5], s[k,6]/n[k], w[k,6],
        s[k,7]/n[k], w[k,7], lo[k,8], s[k,9]/n[k], w[k,9], c[k]
    }
  }' "$rows" | sort
