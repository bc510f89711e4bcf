#!/usr/bin/env bash
# Processor in the loop in real time, through the lab's interfaces: `mecanum sim-world
# --firmware ELF` (the real AVR binary in simavr, tracker REST + pty, sonars on its pin-level
# bus) and `mecanum run` against it, as on the real vehicle. Prints the run's result, the
# true final error (sim-world's true pose at the end against the scene's goal), sim-world's
# CPU share of one core over the run (user + system time / wall time, from /proc) and how far
# it fell behind real time. Exit status: the run's (0 = goal reached).
# Usage: scripts/pil-realtime.sh [SCENE] [ELF] [BIN]
#   (defaults: scenes/demo-hall.yaml, build/firmware/mecanum-fw.elf, build/bin/mecanum)
set -u
scene=${1:-scenes/demo-hall.yaml}
elf=${2:-build/firmware/mecanum-fw.elf}
bin=${3:-build/bin/mecanum}
tmp=$(mktemp -d)
mkfifo "$tmp/world.fifo"
"$bin" sim-world --scene "$scene" --port 0 --firmware "$elf" >"$tmp/world.fifo" 2>"$tmp/world.err" &
world=$!
trap 'kill "$world" 2>/dev/null; wait "$world" 2>/dev/null; rm -rf "$tmp"' EXIT
exec 3<"$tmp/world.fifo"
# Readiness: sim-world prints the tracker URL, then the pty, once both are open.
url="" pty=""
while IFS= read -r -t 30 -u 3 line; do
  echo "$line" >>"$tmp/world"
  case $line in
    tracker:*) url=$(sed -n 's|^tracker: \(http://[^/]*\)/.*|\1|p' <<<"$line") ;;
    serial:*) pty=$(sed -n 's|^serial: \([^ ]*\).*|\1|p' <<<"$line"); break ;;
  esac
done
if [ -z "$url" ] || [ -z "$pty" ]; then
  echo "sim-world did not start:"; cat "$tmp/world" "$tmp/world.err"; exit 1
fi
ticks=$(getconf CLK_TCK)
cpu() { awk '{ print $14 + $15 }' "/proc/$world/stat"; }
c0=$(cpu)
t0=$(date +%s.%N)
timeout 300 "$bin" run --scene "$scene" --tracker "$url" --body 53 --serial "$pty" >"$tmp/run" 2>&1
rc=$?
c1=$(cpu)
t1=$(date +%s.%N)
kill -INT "$world"
cat <&3 >>"$tmp/world"
wait "$world"
grep -E 'mission .* (reached|failed)|result' "$tmp/run" | head -n 3
[ "$rc" -eq 0 ] || sed 's/^/  run: /' "$tmp/run" | tail -n 20
# The truth: sim-world's "vehicle at (x, y, phi)" against the scene's goal.
goal=$(sed -n 's/^goal: *{x: *\([-0-9.]*\), *y: *\([-0-9.]*\), *phi: *\([-0-9.]*\)}.*/\1 \2 \3/p' "$scene")
pose=$(sed -n 's/.*stopped after .*vehicle at (\([-0-9.]*\), \([-0-9.]*\), \([-0-9.]*\)).*/\1 \2 \3/p' "$tmp/world")
awk -v g="$goal" -v p="$pose" 'BEGIN { split(g, a, " "); split(p, b, " "); pi = atan2(0, -1)
  d = a[3] - b[3]; while (d > pi) d -= 2 * pi; while (d < -pi) d += 2 * pi
  printf "true final error: %.1f mm / %.3f rad\n", sqrt((a[1] - b[1])^2 + (a[2] - b[2])^2), d < 0 ? -d : d }'
grep -h 'behind' "$tmp/world" "$tmp/world.err" | tail -n 1
awk -v c0="$c0" -v c1="$c1" -v t0="$t0" -v t1="$t1" -v hz="$ticks" 'BEGIN {
  printf "sim-world CPU: %.1f s in %.1f s wall = %.0f %% of one core\n", (c1 - c0) / hz, t1 - t0,
         100 * (c1 - c0) / hz / (t1 - t0) }'
echo "run: exit $rc"
exit "$rc"
