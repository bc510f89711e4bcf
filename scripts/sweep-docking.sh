#!/bin/bash
# Issue 16's docking sweep: every shipped scene and open halls with random ends
# (a 6.4 x 4.4 m hall without obstacles; a turn on the spot, 120-200 mm,
# 0.9-1.5 m or 2.5-4.5 m moves in a random direction, random headings; the
# shipped scenes' limits) x seeds 1..N with `mecanum sim`, default noise. One
# row per run on stdout (tab-separated): scene, seed, status, true final error
# mm and rad, end after the planned end s, RMS tracking mm, contact (0/1),
# docking's duration s, protective stops, docking's end (samples, corrections); a summary on stderr.
#
#   scripts/sweep-docking.sh [BUILD_DIR] [SEEDS] [HALLS] [HALL_SEED]   (defaults: build 10 8 1)
# HALL_SEED draws the halls' ends (other values: halls no tuning has seen).
# Needs jq (docs/dependencies.md).
set -euo pipefail
build=${1:-build}
seeds=${2:-10}
halls=${3:-8}
hall_seed=${4:-1}
. "$(dirname "$0")/sweep-lib.sh"
sweep_setup sweep-docking "$build"
awk -v work="$work" -v halls="$halls" -v seed="$hall_seed" 'BEGIN {
  srand(seed); pi = atan2(0, -1)
  for (i = 0; i < halls; i++) {
    kind = i % 4
    d = kind == 0 ? 0 : kind == 1 ? 120 + 80 * rand() : kind == 2 ? 900 + 600 * rand() : 2500 + 2000 * rand()
    for (guard = 0; guard < 1000; guard++) {
      sx = 5000 * rand() - 2500; sy = 3000 * rand() - 1500; a = 2 * pi * rand() - pi
      gx = sx + d * cos(a); gy = sy + d * sin(a)
      if (gx > -2600 && gx < 2600 && gy > -1600 && gy < 1600) break
    }
    f = sprintf("%s/open-hall-%d-%d.yaml", work, seed, i)
    printf "name: open-hall-%d-%d\n", seed, i > f
    print "workspace: {xmin: -3200, xmax: 3200, ymin: -2200, ymax: 2200}" > f
    print "vehicle_radius: 275\nsafety_margin: 40\nobstacles: []" > f
    printf "start: {x: %.1f, y: %.1f, phi: %.4f}\n", sx, sy, 2 * pi * rand() - pi > f
    printf "goal: {x: %.1f, y: %.1f, phi: %.4f}\n", gx, gy, 2 * pi * rand() - pi > f
    print "limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}" > f
    close(f)
  }
}'
rows="$work/rows.tsv"
for scene in scenes/*.yaml "$work"/open-hall-*.yaml; do
  name=$(basename "$scene" .yaml)
  for seed in $(seq 1 "$seeds"); do
    dir="$work/$name-$seed"
    out=$("$bin" sim --scene "$scene" --seed "$seed" --report "$dir" 2>&1) || true
    # Over planned: the mission's end after its last trajectory's planned end
    # (a protective stop and its resume plan again: that time is the safety's,
    # counted in the column "stops"); docking: from its start to the end.
    read -r over docking stops docked < <(awk '
      { line = $0; gsub(/[][]/, "") }
      /: path of [0-9]* mm, [0-9.]* s/ { for (i = 1; i < NF; i++) if ($(i + 1) == "s" && $(i - 1) == "mm,") T = $i; end = $1 + T }
      /: docking \(/ { t0 = $1 }
      /: protective stop/ { stops++ }
      / reached$/ { t1 = $1 }
      /docked: / { match(line, /\([0-9]* samples, [0-9]* corrections\)/); d = substr(line, RSTART, RLENGTH); gsub(/ /, "_", d) }
      END { printf "%s %s %d %s\n", (t1 != "" ? t1 - end : "nan"), (t0 != "" && t1 != "" ? t1 - t0 : "nan"), stops, (d != "" ? d : "none") }' <<<"$out")
    [ -f "$dir/metrics.json" ] || { echo "sweep-docking: $name $seed: no report" >&2; continue; }
    jq -r --arg s "$name" --arg n "$seed" --arg o "$over" --arg d "$docked" --arg k "$docking" --arg q "$stops" '
      .missions[0] as $m |
      [$s, $n, $m.status, $m.true_final_position_error_mm, $m.true_final_heading_error_rad,
       ($o | tonumber), $m.rms_tracking_error_mm,
       (if .contact then 1 else 0 end), ($k | tonumber), ($q | tonumber), $d] | @tsv' "$dir/metrics.json" | tee -a "$rows"
  done
done
awk -F'\t' '
  { n++; if ($3 != "reached") bad++; c += $8
    if ($4 > wp) wp = $4; if ($5 > wh) wh = $5; if ($6 > wt) wt = $6; st += $6; if ($7 > wr) wr = $7; sd += $9; stops += ($10 > 0)
    if ($4 > 1.0 || $5 > 0.002 || $6 > 1.5 || $8 > 0) f++ }
  END { printf "runs %d, not reached %d, contact %d, failing %d; worst %.3f mm, %.5f rad, %.2f s after the planned end (mean %.2f s, docking %.2f s); worst RMS tracking %.2f mm; runs with a protective stop %d\n",
        n, bad, c, f, wp, wh, wt, st / n, sd / n, wr, stops > "/dev/stderr" }' "$rows"
