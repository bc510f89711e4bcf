# Sourced by the sweep scripts (compare-controllers, sweep-gains, sweep-docking):
#   sweep_setup NAME BUILD_DIR
# sets bin (BUILD_DIR's mecanum) and work (a temporary folder removed on exit),
# or exits 2 with NAME's message when the binary or jq is missing.
sweep_setup() {
  bin="$2/bin/mecanum"
  [ -x "$bin" ] || { echo "$1: $bin not built" >&2; exit 2; }
  command -v jq >/dev/null || { echo "$1: jq is missing (apt-get install jq)" >&2; exit 2; }
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
}
