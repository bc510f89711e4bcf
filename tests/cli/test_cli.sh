#!/usr/bin/env bash
# End-to-end checks of the mecanum program: output formats and exit codes.
# Usage: test_cli.sh path/to/mecanum
set -u
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
pass=0
check() {  # check NAME EXPECTED_EXIT CMD...
  local name=$1 want=$2
  shift 2
  "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  if [ "$got" -ne "$want" ]; then
    echo "FAIL $name: exit $got, want $want"; sed 's/^/  /' "$tmp/err"; fail=$((fail + 1))
  else
    pass=$((pass + 1))
  fi
}
expect_line() {  # expect_line NAME FILE LINE_NO TEXT
  if [ "$(sed -n "$3p" "$2")" != "$4" ]; then
    echo "FAIL $1: line $3 of output is '$(sed -n "$3p" "$2")', want '$4'"; fail=$((fail + 1))
  else
    pass=$((pass + 1))
  fi
}

check traj-csv 0 "$bin" traj --from 0,0,0 --to 1000,0,1.0 --dt 0.1
expect_line traj-header "$tmp/out" 1 "t,x,y,phi,vx,vy,omega"
expect_line traj-first "$tmp/out" 2 "0.000000,0.000000,0.000000,0.000000000,0.000000,0.000000,0.000000000"
# 1000 mm at 200 mm/s, 150 mm/s^2: T = 5 + 4/3 s; last sample is t = T at the goal, at rest.
last=$(tail -n 1 "$tmp/out")
[ "$last" = "6.333333,1000.000000,0.000000,1.000000000,0.000000,0.000000,0.000000000" ] \
  && pass=$((pass + 1)) || { echo "FAIL traj-last: '$last'"; fail=$((fail + 1)); }
lines=$(wc -l <"$tmp/out")
[ "$lines" -eq 66 ] && pass=$((pass + 1)) || { echo "FAIL traj-count: $lines lines, want 66"; fail=$((fail + 1)); }

check traj-json 0 "$bin" traj --from 0,0,0 --to 0,0,3 --format json --dt 0.5
grep -q '^{"duration":' "$tmp/out" && pass=$((pass + 1)) || { echo "FAIL traj-json shape"; fail=$((fail + 1)); }

check traj-via-jerk 0 "$bin" traj --from 0,0,0 --to 1000,1000,0 --via 1000,0 --jmax 600 --blend 200
check traj-plot 0 "$bin" traj --from 0,0,0 --to 500,0,0 --plot "$tmp/p.svg"
[ -s "$tmp/p.svg" ] && pass=$((pass + 1)) || { echo "FAIL traj-plot: no SVG"; fail=$((fail + 1)); }

# Online: starting while moving, the first sample carries the given velocity.
check traj-moving 0 "$bin" traj --from 0,0,0 --to 1000,500,1 --from-velocity 150,-50,0.5 --dt 0.1
expect_line traj-moving-first "$tmp/out" 2 "0.000000,0.000000,0.000000,0.000000000,150.000000,-50.000000,0.500000000"
last=$(tail -n 1 "$tmp/out")
case "$last" in *,1000.000000,500.000000,1.000000000,0.000000,0.000000,0.000000000) pass=$((pass + 1)) ;;
  *) echo "FAIL traj-moving-last: '$last'"; fail=$((fail + 1)) ;; esac
check traj-moving-jerk-json 0 "$bin" traj --from 0,0,0 --to -500,300,0 --from-velocity 200,0,0 \
  --from-acceleration -50,20,0 --jmax 600 --format json
grep -q '"vx":200.0' "$tmp/out" && pass=$((pass + 1)) || { echo "FAIL traj-moving-json first vx"; fail=$((fail + 1)); }
check traj-vel-malformed 2 "$bin" traj --from 0,0,0 --to 1,1,1 --from-velocity 1,2
grep -q -- "--from-velocity" "$tmp/err" && pass=$((pass + 1)) || { echo "FAIL traj-vel-malformed message"; fail=$((fail + 1)); }
check traj-vel-nan 2 "$bin" traj --from 0,0,0 --to 1,1,1 --from-velocity nan,0,0
check traj-vel-above 2 "$bin" traj --from 0,0,0 --to 1,1,1 --from-velocity 300,0,0
grep -q -- "--from-velocity" "$tmp/err" && pass=$((pass + 1)) || { echo "FAIL traj-vel-above message"; fail=$((fail + 1)); }
check traj-omega-above 2 "$bin" traj --from 0,0,0 --to 1,1,1 --from-velocity 0,0,9
check traj-acc-inf 2 "$bin" traj --from 0,0,0 --to 1,1,1 --from-velocity 10,0,0 --from-acceleration inf,0,0
grep -q -- "--from-acceleration" "$tmp/err" && pass=$((pass + 1)) || { echo "FAIL traj-acc-inf message"; fail=$((fail + 1)); }
check traj-acc-alone 2 "$bin" traj --from 0,0,0 --to 1,1,1 --from-acceleration 1,0,0
check traj-missing-to 2 "$bin" traj --from 0,0,0
check traj-bad-pose 2 "$bin" traj --from 0,0 --to 1,1,1
check traj-nan 2 "$bin" traj --from nan,0,0 --to 1,1,1
check traj-bad-vmax 2 "$bin" traj --from 0,0,0 --to 1,1,1 --vmax 0
check traj-bad-dt 2 "$bin" traj --from 0,0,0 --to 1,1,1 --dt -0.1
check traj-tiny-dt 2 "$bin" traj --from 0,0,0 --to 5000,1,1 --dt 1e-9
check traj-bad-format 2 "$bin" traj --from 0,0,0 --to 1,1,1 --format xml
check traj-bad-plot 2 "$bin" traj --from 0,0,0 --to 1,1,1 --plot out.pdf
check unknown-cmd 2 "$bin" nonsense
check no-cmd 2 "$bin"
check help 0 "$bin" --help
check legacy-encode 0 "$bin" legacy --twist 100,0,0
expect_line legacy-line "$tmp/out" 1 "100:1.5708:0.0000"
check legacy-bad 2 "$bin" legacy --line 300:1:0
# The host reads a legacy line as the firmware does (one parser): no exponents, |RAD| <= 100.
check legacy-exponent 2 "$bin" legacy --line 200:1e-3:0
grep -q "no exponent" "$tmp/err" && pass=$((pass + 1)) || { echo "FAIL legacy-exponent message: $(cat "$tmp/err")"; fail=$((fail + 1)); }
check legacy-rad-range 2 "$bin" legacy --line 200:101:0
# vx = 200 sin(1.5708) = 200.000, vy = -200 cos(1.5708) = 0.00073 (closed form)
check legacy-decode 0 "$bin" legacy --line 200:1.5708:0
grep -q "^vx 200.000 mm/s  vy 0.001 mm/s" "$tmp/out" && pass=$((pass + 1)) || { echo "FAIL legacy-decode: $(cat "$tmp/out")"; fail=$((fail + 1)); }
check kinematics 0 "$bin" kinematics --twist 100,0,0 --vendor
check kinematics-bad 2 "$bin" kinematics --twist 1,2

# plan: JSON on success, exit 2 on bad input, 3 (and status no_path) when blocked.
src=$(cd "$(dirname "$0")/../.." && pwd)
check plan-ok 0 "$bin" plan --scene "$src/scenes/demo-hall.yaml" --planner rrt-connect --seed 3
grep -q '"status":"ok"' "$tmp/out" && grep -q '"path":\[\[' "$tmp/out" && pass=$((pass + 1)) \
  || { echo "FAIL plan-ok JSON: $(head -c 200 "$tmp/out")"; fail=$((fail + 1)); }
check plan-visibility-plot 0 "$bin" plan --scene "$src/scenes/warehouse.yaml" --planner visibility --plot "$tmp/plan.png"
[ -s "$tmp/plan.png" ] && pass=$((pass + 1)) || { echo "FAIL plan plot"; fail=$((fail + 1)); }
cat >"$tmp/blocked.yaml" <<'YAML'
workspace: {xmin: -1000, xmax: 1000, ymin: -500, ymax: 500}
vehicle_radius: 200
obstacles:
  - {type: polygon, points: [[-50, -600], [50, -600], [50, 600], [-50, 600]]}
start: {x: -800, y: 0}
goal: {x: 800, y: 0}
YAML
check plan-no-path 3 "$bin" plan --scene "$tmp/blocked.yaml" --planner rrt --max-time 0.2
grep -q '"status":"no_path"' "$tmp/out" && pass=$((pass + 1)) || { echo "FAIL no_path JSON"; fail=$((fail + 1)); }
sed 's/x: 800, y: 0/x: 0, y: 0/' "$tmp/blocked.yaml" >"$tmp/bad-goal.yaml"
check plan-goal-in-obstacle 2 "$bin" plan --scene "$tmp/bad-goal.yaml"
grep -q "goal is inside obstacle 0" "$tmp/err" && pass=$((pass + 1)) || { echo "FAIL goal message: $(cat "$tmp/err")"; fail=$((fail + 1)); }
echo "workspace: {xmin: 1}" >"$tmp/broken.yaml"
check plan-bad-scene 2 "$bin" plan --scene "$tmp/broken.yaml"
grep -q "workspace.xmax: missing" "$tmp/err" && pass=$((pass + 1)) || { echo "FAIL scene message: $(cat "$tmp/err")"; fail=$((fail + 1)); }
check plan-missing-scene 2 "$bin" plan --scene "$tmp/nope.yaml"
check plan-bad-planner 2 "$bin" plan --scene "$src/scenes/demo-hall.yaml" --planner dijkstra
# plan on a scene nobody tuned: the default margin, reduced to 55 mm and centred in its 110 mm
# free gap; clearance per segment and the note in the JSON.
check plan-untuned-gap 0 "$bin" plan --scene "$src/scenes/untuned-gap.yaml" --planner visibility
grep -q '"margin_source":"default"' "$tmp/out" && grep -q '"margin_reduced":true' "$tmp/out" \
  && grep -Eq '"min_clearance":5[45]\.[0-9]' "$tmp/out" && grep -q '"segment_clearance":\[' "$tmp/out" \
  && grep -q '"narrow":\[{' "$tmp/out" && grep -q "planned with 55.0 mm and centred" "$tmp/err" \
  && pass=$((pass + 1)) || { echo "FAIL plan-untuned-gap JSON: $(head -c 300 "$tmp/out")"; fail=$((fail + 1)); }
# An explicit margin 0 is allowed, warned about, and the grazing path is refused (exit 3).
{ cat "$src/scenes/untuned-gap.yaml"; echo "safety_margin: 0"; } >"$tmp/margin0.yaml"
check plan-margin-zero 3 "$bin" plan --scene "$tmp/margin0.yaml" --planner visibility
grep -q '"status":"too_narrow"' "$tmp/out" && grep -q "safety_margin is 0" "$tmp/err" \
  && grep -q "not safe to drive" "$tmp/err" && pass=$((pass + 1)) \
  || { echo "FAIL plan-margin-zero: $(cat "$tmp/err")"; fail=$((fail + 1)); }
check plan-bad-allowance 2 "$bin" plan --scene "$src/scenes/untuned-gap.yaml" --allowance -1

# sim: the service against the simulated lab in-process, fast, with a report that has the true pose.
check sim 0 "$bin" sim --scene "$src/scenes/thesis-lab.yaml" --seed 2 --report "$tmp/sim-report"
grep -q '"missions_reached": 1' "$tmp/sim-report/metrics.json" && grep -q '"contact": false' "$tmp/sim-report/metrics.json" \
  && pass=$((pass + 1)) || { echo "FAIL sim not reached"; fail=$((fail + 1)); }
sed -n 2p "$tmp/sim-report/log.csv" | grep -Eq '^[0-9.]+,[a-z]+,[0-9]+,-?[0-9]' && pass=$((pass + 1)) || { echo "FAIL sim log has no true pose"; fail=$((fail + 1)); }
# A way that never opens: a controlled stop, then exit 6 with the reason once the timeout passes.
check sim-blocked 6 "$bin" sim --scene "$src/scenes/dynamic/never-opens.yaml" --blocked-timeout 5 \
  --report "$tmp/sim-blocked"
grep -q 'goal unreachable: failed: blocked' "$tmp/err" && grep -q '"protective_stops"' "$tmp/sim-blocked/metrics.json" \
  && pass=$((pass + 1)) || { echo "FAIL sim-blocked: $(cat "$tmp/err")"; fail=$((fail + 1)); }
# The mission's own account: its first plan's duration, and the time it stood blocked (the
# 5 s timeout runs from the stop, the blocked time from rest: 4.6 s).
grep -Eq '"planned_duration_s": [1-9]' "$tmp/sim-blocked/metrics.json" \
  && grep -Eq '"blocked_s": ([4-9]|[1-9][0-9])' "$tmp/sim-blocked/metrics.json" \
  && pass=$((pass + 1)) || { echo "FAIL sim-blocked mission times"; fail=$((fail + 1)); }
check sim-blocked-timeout 2 "$bin" sim --scene "$src/scenes/dynamic/never-opens.yaml" --blocked-timeout 0
# A mission past its time limit: a controlled stop, exit 5, the reason on stderr; the vehicle
# ends at rest (the last true speed in the log) and the report is written.
check sim-time-limit 5 "$bin" sim --scene "$src/scenes/thesis-lab.yaml" --time-limit 2 \
  --report "$tmp/sim-time-limit"
grep -q 'mission failed: timed out: not reached within 2 s' "$tmp/err" \
  && grep -q '"missions_reached": 0' "$tmp/sim-time-limit/metrics.json" \
  && pass=$((pass + 1)) || { echo "FAIL sim-time-limit: $(cat "$tmp/err")"; fail=$((fail + 1)); }
check sim-time-limit-negative 2 "$bin" sim --scene "$src/scenes/thesis-lab.yaml" --time-limit -1
check run-time-limit-too-long 2 "$bin" run --scene "$src/scenes/thesis-lab.yaml" --time-limit 1e9
# identify: the plant from that log (model JSON and plot written); bad logs are usage errors (exit 2).
check identify 0 "$bin" identify "$tmp/sim-report/log.csv" --out "$tmp/plant.json" --plot "$tmp/plant.svg"
grep -q '"motor_tau_s"' "$tmp/plant.json" && [ -s "$tmp/plant.svg" ] && pass=$((pass + 1)) \
  || { echo "FAIL identify: no model JSON or plot"; fail=$((fail + 1)); }
check identify-missing-file 2 "$bin" identify "$tmp/nope.csv"
printf 't,vx_cmd\n0.01,1\n' >"$tmp/bad-columns.csv"
check identify-missing-columns 2 "$bin" identify "$tmp/bad-columns.csv"
grep -q "lacks the column(s) vy_cmd" "$tmp/err" && pass=$((pass + 1)) || { echo "FAIL identify-missing-columns message: $(cat "$tmp/err")"; fail=$((fail + 1)); }
head -n 50 "$tmp/sim-report/log.csv" >"$tmp/short.csv"
check identify-too-short 2 "$bin" identify "$tmp/short.csv"
grep -q "too short" "$tmp/err" && pass=$((pass + 1)) || { echo "FAIL identify-too-short message: $(cat "$tmp/err")"; fail=$((fail + 1)); }
awk -F, 'NR==40{$13="nan"}1' OFS=, "$tmp/sim-report/log.csv" >"$tmp/nonfinite.csv"
check identify-non-finite 2 "$bin" identify "$tmp/nonfinite.csv"
grep -q "row 40, column vx_cmd: 'nan' is not finite" "$tmp/err" && pass=$((pass + 1)) || { echo "FAIL identify-non-finite message: $(cat "$tmp/err")"; fail=$((fail + 1)); }
# A scene nobody tuned (no safety_margin, a 110 mm free gap) is driven without contact.
check sim-untuned 0 "$bin" sim --scene "$src/scenes/untuned-gap.yaml" --seed 3 --report "$tmp/sim-untuned"
grep -q '"contact": false' "$tmp/sim-untuned/metrics.json" && pass=$((pass + 1)) || { echo "FAIL sim-untuned contact"; fail=$((fail + 1)); }
check sim-bad-scene 2 "$bin" sim --scene "$tmp/nope.yaml"
# The thesis' controller as a baseline through the same service (docs/control.md).
check sim-thesis 0 "$bin" sim --scene "$src/scenes/corridor.yaml" --controller thesis --report "$tmp/sim-thesis"
grep -q '"missions_reached": 1' "$tmp/sim-thesis/metrics.json" && pass=$((pass + 1)) || { echo "FAIL thesis controller not reached"; fail=$((fail + 1)); }
check sim-bad-controller 2 "$bin" sim --scene "$src/scenes/corridor.yaml" --controller pid
# run: a tracker that is not there ends in a named error, not a hang.
check run-no-tracker 5 "$bin" run --scene "$src/scenes/thesis-lab.yaml" --tracker http://127.0.0.1:1 --serial /dev/null --report "$tmp/r0"
grep -q "the tracker does not see the vehicle" "$tmp/out" "$tmp/err" && pass=$((pass + 1)) || { echo "FAIL run-no-tracker message: $(cat "$tmp/out" "$tmp/err")"; fail=$((fail + 1)); }
# Waiting for the first pose honours SIGINT: exit 130 at once, not 5 after the timeout.
"$bin" run --scene "$src/scenes/thesis-lab.yaml" --tracker http://127.0.0.1:1 --serial /dev/null --report "$tmp/r1" >"$tmp/r1.out" 2>&1 &
rp=$!
for _ in $(seq 100); do grep -q "^mecanum run:" "$tmp/r1.out" && break; sleep 0.05; done
kill -INT "$rp"; wait "$rp"; rc=$?
[ "$rc" -eq 130 ] && pass=$((pass + 1)) || { echo "FAIL run SIGINT at start-up: exit $rc: $(cat "$tmp/r1.out")"; fail=$((fail + 1)); }

# serve: the API on a free port, a mission over HTTP, SIGTERM -> the vehicle stopped, exit 143, report.
"$bin" serve --scene "$src/scenes/demo-hall.yaml" --sim --speed 20 --listen 127.0.0.1:0 --report "$tmp/serve" >"$tmp/serve.out" 2>&1 &
sp=$!
for _ in $(seq 100); do grep -q "API *http://" "$tmp/serve.out" && break; sleep 0.05; done
api=$(sed -n 's|.*API *\(http://[0-9.:]*\)/api/state.*|\1|p' "$tmp/serve.out")
if [ -n "$api" ]; then
  code=$(curl -s -o "$tmp/m.json" -w '%{http_code}' -XPOST "$api/api/missions" -d '{"goal": {"x": 1500, "y": -1100, "phi": 1.5708}}')
  [ "$code" = 201 ] && pass=$((pass + 1)) || { echo "FAIL serve mission: $code $(cat "$tmp/m.json")"; fail=$((fail + 1)); }
  code=$(curl -s -o "$tmp/bad.json" -w '%{http_code}' -XPOST "$api/api/missions" -d '{"goal": {"x": 1e3}}')
  [ "$code" = 400 ] && grep -q '"field":"goal.y"' "$tmp/bad.json" && pass=$((pass + 1)) || { echo "FAIL serve bad mission: $code $(cat "$tmp/bad.json")"; fail=$((fail + 1)); }
  for _ in $(seq 100); do curl -s "$api/api/state" | grep -q '"mode":"moving"' && break; sleep 0.05; done
  curl -s "$api/api/state" | grep -q '"mode":"moving"' && pass=$((pass + 1)) || { echo "FAIL serve not moving"; fail=$((fail + 1)); }
fi
kill -TERM "$sp"; wait "$sp"; rc=$?
[ "$rc" -eq 143 ] && grep -q "terminated (SIGTERM)" "$tmp/serve.out" && [ -s "$tmp/serve/metrics.json" ] && pass=$((pass + 1)) \
  || { echo "FAIL serve SIGTERM: exit $rc: $(cat "$tmp/serve.out")"; fail=$((fail + 1)); }
check serve-bad-listen 2 "$bin" serve --scene "$src/scenes/demo-hall.yaml" --sim --listen nonsense
check serve-no-backend 2 "$bin" serve --scene "$src/scenes/demo-hall.yaml"

# demo: sim-world as a real process, driven over HTTP and the pty to the goal, report written.
check demo 0 "$bin" demo --report "$tmp/report"
for f in metrics.json log.csv plan.svg plan.png run.svg run.png; do
  [ -s "$tmp/report/$f" ] && pass=$((pass + 1)) || { echo "FAIL demo report: no $f"; fail=$((fail + 1)); }
done
grep -q '"missions_reached": 2' "$tmp/report/metrics.json" && pass=$((pass + 1)) || { echo "FAIL demo not reached"; fail=$((fail + 1)); }
grep -q "API *http://127.0.0.1:" "$tmp/out" && pass=$((pass + 1)) || { echo "FAIL demo did not print the API address"; fail=$((fail + 1)); }
expect_line demo-log-header "$tmp/report/log.csv" 1 "t,mode,mission,x_true,y_true,phi_true,x_est,y_est,phi_est,x_ref,y_ref,phi_ref,vx_cmd,vy_cmd,omega_cmd,sonar0,sonar1,sonar2,sonar3,safety,x_tracker,y_tracker,phi_tracker,t_telemetry,vx_ramped,vy_ramped,omega_ramped,wheel_1,wheel_2,wheel_3,wheel_4,x_odometry,y_odometry,phi_odometry"

# sim-world as a real process: addresses printed, the tracker answers, the pty exists.
# --duration bounds a stray process (killed below); long enough for the sanitizers under load.
"$bin" sim-world --scene "$src/scenes/demo-hall.yaml" --port 0 --duration 60 --link "$tmp/vehicle" >"$tmp/sw.out" 2>&1 &
sw=$!
for _ in $(seq 50); do grep -q '^serial:' "$tmp/sw.out" && break; sleep 0.1; done
port=$(sed -n 's|^tracker: http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$tmp/sw.out")
if [ -n "$port" ] && [ -L "$tmp/vehicle" ]; then
  pass=$((pass + 1))
  check tracker-body 0 "$bin" tracker body '53$5' --url "http://127.0.0.1:$port"
  # The vehicle stands at the scene's start (-1600, -1100); the tracker noise is 1 mm.
  grep -Eq "body: x -1(59[0-9]|60[0-9])\.[0-9] mm, y -1(09[0-9]|10[0-9])\." "$tmp/out" \
    && pass=$((pass + 1)) || { echo "FAIL tracker body: $(cat "$tmp/out")"; fail=$((fail + 1)); }
  check tracker-markers 0 "$bin" tracker markers --url "http://127.0.0.1:$port"
  check tracker-bad-body 2 "$bin" tracker body abc --url "http://127.0.0.1:$port"
else
  echo "FAIL sim-world did not print its addresses: $(cat "$tmp/sw.out")"; fail=$((fail + 1))
fi
# run, interrupted with Ctrl-C (SIGINT) while driving: the vehicle gets a stop, exit 130.
if [ -n "$port" ]; then
  "$bin" run --scene "$src/scenes/demo-hall.yaml" --tracker "http://127.0.0.1:$port" --serial "$tmp/vehicle" \
    --report "$tmp/r-int" >"$tmp/run.out" 2>&1 &
  rp=$!
  # Interrupt while driving: once the mission's path is planned (a readiness line), not after a guess.
  for _ in $(seq 200); do grep -q "mission 1: path of" "$tmp/run.out" && break; sleep 0.05; done
  kill -INT "$rp"
  wait "$rp"
  rc=$?
  [ "$rc" -eq 130 ] && grep -q "interrupted" "$tmp/run.out" && pass=$((pass + 1)) \
    || { echo "FAIL run SIGINT: exit $rc: $(cat "$tmp/run.out")"; fail=$((fail + 1)); }
fi
kill "$sw" 2>/dev/null; wait "$sw" 2>/dev/null
check tracker-unreachable 1 "$bin" tracker markers --url http://127.0.0.1:1 --timeout 100
check sim-world-bad-scene 2 "$bin" sim-world --scene "$tmp/nope.yaml"

# Oversized input is refused up front with a message and exit 2, well within 2 s (before the
# limits, a 1e5-vertex polygon ran past --max-time 2 and /dev/zero ended in bad_alloc after 7 s).
refused_quickly() {  # refused_quickly NAME SCENE MESSAGE
  local t0 t1
  t0=$(date +%s%N)
  timeout 10 "$bin" plan --scene "$2" --max-time 2 >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  t1=$(date +%s%N)
  local ms=$(((t1 - t0) / 1000000))
  if [ "$rc" -eq 2 ] && grep -q -- "$3" "$tmp/err" && [ "$ms" -lt 2000 ]; then
    pass=$((pass + 1))
  else
    echo "FAIL $1: exit $rc after $ms ms: $(head -c 300 "$tmp/err")"; fail=$((fail + 1))
  fi
}
polygon_scene() {  # polygon_scene N FILE: a scene whose one polygon has N vertices (a fan, valid)
  {
    printf 'workspace: {xmin: -5000, xmax: 5000, ymin: -5000, ymax: 5000}\nvehicle_radius: 100\n'
    printf 'start: {x: -4000, y: -4000}\ngoal: {x: 4000, y: 4000}\nobstacles:\n'
    printf '  - type: polygon\n    points: ['
    awk -v n="$1" 'BEGIN { for (i = 0; i < n; i++) { a = 6.283185 * i / n;
      printf "%s[%.1f,%.1f]", (i ? "," : ""), 2000 * cos(a), 2000 * sin(a) } }'
    printf ']\n'
  } >"$2"
}
polygon_scene 100000 "$tmp/huge-polygon.yaml"
refused_quickly scene-1e5-vertices "$tmp/huge-polygon.yaml" "larger than 262144 bytes"
polygon_scene 5000 "$tmp/many-vertices.yaml"
refused_quickly scene-5000-vertices "$tmp/many-vertices.yaml" "at most 1000 allowed"
refused_quickly scene-dev-zero /dev/zero "not a regular file"
refused_quickly scene-directory "$tmp" "not a regular file"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
