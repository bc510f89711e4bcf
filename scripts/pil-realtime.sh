#!/usr/bin/env bash
# Processor in the loop in real time, through the lab's interfaces: `mecanum sim-world
# --firmware ELF` (the real AVR binary in simavr, tracker REST + pty) and `mecanum run`
# against it, as on the real vehicle. Prints the run's outcome and sim-world's CPU share of
# one core over the run (user + system time / wall time, from /proc), and whether the
# simulation fell behind real time. Exit status: the run's.
# Usage: scripts/pil-realtime.sh [SCENE] [ELF] [BIN]   (defaults: demo-hall, build/firmware, build/bin)
set -u
scene=${1:-scenes/demo-hall.yaml}
elf=${2:-build/firmware/mecanum-fw.elf}
bin=${3:-build/bin/mecanum}
tmp=$(mktemp -d)
"$bin" sim-world --scene "$scene" --port 0 --firmware "$elf" >"$tmp/world" 2>"$tmp/world.err" &
world=$!
trap 'kill "$world" 2>/dev/null; wait "$world" 2>/dev/null; rm -rf "$tmp"' EXIT
# Readiness: sim-world prints the tracker URL and the pty once both are open.
for _ in $(seq 1 100); do
  grep -q '^serial: ' "$tmp/world" && break
  kill -0 "$world" 2>/dev/null || { cat "$tmp/world.err"; exit 1; }
  sleep 0.1
done
url=$(sed -n 's|^tracker: \(http://[^/]*\)/.*|\1|p' "$tmp/world")
pty=$(sed -n 's|^serial: \([^ ]*\).*|\1|p' "$tmp/world")
ticks=$(getconf CLK_TCK)
cpu() { awk '{ print $14 + $15 }' "/proc/$world/stat"; }
c0=$(cpu)
t0=$(date +%s.%N)
timeout 300 "$bin" run --scene "$scene" --tracker "$url" --body 53 --serial "$pty" >"$tmp/run" 2>&1
rc=$?
c1=$(cpu)
t1=$(date +%s.%N)
kill -INT "$world"
wait "$world"
grep -E 'goal|final error|fault|reached' "$tmp/run" | head -n 5
grep -E 'behind|stopped after' "$tmp/world" "$tmp/world.err" | sed 's/^[^:]*://'
awk -v c0="$c0" -v c1="$c1" -v t0="$t0" -v t1="$t1" -v hz="$ticks" 'BEGIN {
  printf "sim-world CPU: %.1f s in %.1f s wall = %.0f %% of one core\n", (c1 - c0) / hz, t1 - t0, 100 * (c1 - c0) / hz / (t1 - t0) }'
echo "run: exit $rc"
exit "$rc"
