#!/usr/bin/env bash
# Installs the Debian packages mecanum needs to build, test and benchmark.
# Idempotent: packages already installed are left alone, and `apt-get update`
# runs only when something is missing. Why each package is needed: docs/dependencies.md.
set -euo pipefail

packages=(
  jq                # scripts/compare-controllers.sh reads metrics.json
  build-essential   # g++ 12, make
  cmake             # >= 3.25, presets
  ninja-build       # fast parallel builds
  pkg-config        # locates cairo
  libgtest-dev      # unit and property tests
  libgmock-dev      # GoogleTest's matchers
  libbenchmark-dev  # make bench
  nlohmann-json3-dev  # JSON output of the CLI
  libyaml-cpp-dev   # scene files
  libcli11-dev      # command-line parsing
  libfmt-dev        # formatting of output lines
  libcairo2-dev     # SVG/PNG plots
  libcpp-httplib-dev  # HTTP: the simulated tracker's API, the tracker client, the service's control API
  curl              # the CLI test talks to the service's HTTP API as a user would
  clang-format      # style check (make format-check)
  clang libclang-rt-14-dev  # libFuzzer target of the firmware protocol
  gcc-avr avr-libc  # vehicle firmware (ATmega328P)
  avrdude           # make flash
  simavr libsimavr-dev libelf-dev  # firmware tests: the real ELF in a simulated ATmega328P
  libompl-dev       # benchmark peer only (bench/compare_planners.cpp), never linked by the product
  libboost-serialization-dev libboost-filesystem-dev libboost-system-dev  # OMPL's CMake config links these
  chromium          # the operator console's browser test: Debian's headless browser (no browser download)
  nodejs            # runs the browser test (tests/browser/console.test.mjs)
  libmosquitto-dev  # MQTT client of the VDA 5050 front end (docs/dependencies.md: why libmosquitto)
  mosquitto         # MQTT broker the VDA 5050 tests start on a private loopback port (and demos)
  mosquitto-clients # mosquitto_sub / mosquitto_pub for the example session in docs/vda5050.md
)
# npm installs the browser test's one package (playwright-core, pinned). Some
# nodejs builds bring their own npm, and Debian's npm package conflicts with them.
command -v npm >/dev/null 2>&1 || packages+=(npm)

# The browser test's npm package, once the packages above are there; idempotent
# (npm ci only when node_modules is missing or the lock file changed).
npm_packages() {
  bash "$(dirname "$0")/../tests/browser/npm-ci.sh"
}

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  npm_packages
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "deps.sh: missing Debian packages: ${missing[*]}" >&2
  echo "deps.sh: run as root (or: sudo apt-get install ${missing[*]})" >&2
  exit 1
fi

echo "deps.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
npm_packages
