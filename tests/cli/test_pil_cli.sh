#!/usr/bin/env bash
# The --firmware option of the front ends (processor in the loop): a file that
# cannot be the AVR firmware is exit 2 with its reason, before anything starts;
# the real ELF drives the scene's goal, with its sonars on the pin-level bus, through
# `mecanum sim` (the service on the binary in simavr, as fast as the CPU allows). Real time
# through sim-world's interfaces is scripts/pil-realtime.sh, not a test: on this shared 2-core
# machine it faulted early in the run (link_silent, tracker loss) in 3 of 23 runs during a busy
# stretch, with the host-compiled core as well (docs/simulation.md, "Open").
# Usage: test_pil_cli.sh path/to/mecanum path/to/mecanum-fw.elf SOURCE_DIR
set -u
bin=$1 elf=$2 src=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
pass=0
scene="$src/scenes/thesis-lab.yaml"
refused() {  # refused NAME REASON CMD...: exit 2, the reason on stderr
  local name=$1 reason=$2
  shift 2
  timeout 20 "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  if [ "$got" -ne 2 ] || ! grep -q -- "$reason" "$tmp/err"; then
    echo "FAIL $name: exit $got (want 2), stderr:"; sed 's/^/  /' "$tmp/err"; fail=$((fail + 1))
  else
    pass=$((pass + 1))
  fi
}
echo "a text file of more than twenty bytes, not an ELF" >"$tmp/text.elf"
head -c 5000000 /dev/zero >"$tmp/huge.elf"
refused sim-world-text "not an ELF file" "$bin" sim-world --scene "$scene" --port 0 --firmware "$tmp/text.elf"
refused sim-world-missing "no such file" "$bin" sim-world --scene "$scene" --port 0 --firmware "$tmp/none.elf"
refused serve-host-elf "not a 32-bit" "$bin" serve --sim --scene "$scene" --listen 127.0.0.1:0 --firmware "$bin"
refused sim-directory "not a regular file" "$bin" sim --scene "$scene" --firmware "$tmp"
refused demo-huge "more than an AVR firmware" "$bin" demo --scene "$scene" --firmware "$tmp/huge.elf"
refused serve-lab "needs --sim" "$bin" serve --scene "$scene" --tracker http://127.0.0.1:1 --body 53 --serial /dev/null --firmware "$elf"

# The real binary: the goal reached, the true final error within 5 mm.
timeout 120 "$bin" sim --scene "$scene" --firmware "$elf" --report "$tmp/report" >"$tmp/out" 2>"$tmp/err"
got=$?
if [ "$got" -ne 0 ] || ! grep -q "AVR firmware" "$tmp/out" || ! grep -q "(true)" "$tmp/out"; then
  echo "FAIL sim-on-the-binary: exit $got"; sed 's/^/  /' "$tmp/out" "$tmp/err"; fail=$((fail + 1))
else
  err=$(sed -n 's/.*final error *\([0-9.]*\) mm.*/\1/p' "$tmp/out" | head -n 1)
  if awk -v e="$err" 'BEGIN { exit !(e != "" && e <= 5.0) }'; then pass=$((pass + 1)); else
    echo "FAIL sim-on-the-binary: final error '$err' mm"; fail=$((fail + 1)); fi
fi
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
