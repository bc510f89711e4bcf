#!/bin/bash
# The drive loop's gains measured: every shipped scene x seeds 1..N with
# `mecanum sim --kp KP --ki KI --lead LEAD` per gain set (default noise, the same
# service path), one markdown table on stdout: per gain set the mean and worst
# over scenes x seeds of the RMS and max tracking error (true pose, while
# moving), the true final error and the duration, and whether every run
# reached its goal without contact.
#
#   scripts/sweep-gains.sh [BUILD_DIR] [SEEDS] "KP,KI,LEAD" ...
#   (defaults: build 5 and the gain sets of docs/control.md)
# Needs jq (Debian package, docs/dependencies.md).
set -euo pipefail
build=${1:-build}
seeds=${2:-5}
shift $(( $# >= 2 ? 2 : $# ))
sets=("$@")
[ ${#sets[@]} -gt 0 ] || sets=("3,3,0.08" "3,3,0.09" "4,3,0.09" "5,3,0.09" "5,5,0.09" "6,4,0.09")
. "$(dirname "$0")/sweep-lib.sh"
sweep_setup sweep-gains "$build"
echo "| kp /s | ki /s² | lead s | runs | reached, no contact | RMS tracking mm mean (worst) | max tracking mm mean (worst) | true final mm mean (worst) | duration s mean |"
echo "|---|---|---|---|---|---|---|---|---|"
for set in "${sets[@]}"; do
  IFS=, read -r kp ki lead <<<"$set"
  rows="$work/rows-$set.tsv"
  : >"$rows"
  for scene in scenes/*.yaml; do
    name=$(basename "$scene" .yaml)
    for seed in $(seq 1 "$seeds"); do
      dir="$work/$name-$seed"
      "$bin" sim --scene "$scene" --seed "$seed" --kp "$kp" --ki "$ki" --lead "$lead" \
        --report "$dir" >/dev/null 2>&1 || true
      [ -f "$dir/metrics.json" ] || { echo "sweep-gains: $name $seed $set: no report" >&2; continue; }
      jq -r '.missions[0] as $m |
        [(if $m.status == "reached" and (.contact | not) then 1 else 0 end),
         $m.rms_tracking_error_mm, $m.max_tracking_error_mm, $m.true_final_position_error_mm,
         $m.duration_s] | @tsv' "$dir/metrics.json" >>"$rows"
      rm -rf "$dir"
    done
  done
  awk -F'\t' -v kp="$kp" -v ki="$ki" -v lead="$lead" '
    { n++; ok += $1; r += $2; if ($2 > rw) rw = $2; m += $3; if ($3 > mw) mw = $3
      f += $4; if ($4 > fw) fw = $4; d += $5 }
    END { printf "| %s | %s | %s | %d | %d | %.2f (%.2f) | %.2f (%.2f) | %.2f (%.2f) | %.2f |\n",
          kp, ki, lead, n, ok, r / n, rw, m / n, mw, f / n, fw, d / n }' "$rows"
done
