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
check kinematics 0 "$bin" kinematics --twist 100,0,0 --vendor
check kinematics-bad 2 "$bin" kinematics --twist 1,2

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
