#!/usr/bin/env bash
# Installs the browser test's npm packages (playwright-core only, pinned in
# package-lock.json; never a browser: the test drives Debian's chromium).
# Idempotent: `npm ci` runs only when node_modules is missing or the lock file
# changed since the last install (its hash is kept in node_modules).
set -euo pipefail
cd "$(dirname "$0")"
command -v npm >/dev/null || { echo "npm-ci.sh: npm is missing (scripts/deps.sh installs it)" >&2; exit 1; }
want=$(sha256sum package-lock.json | cut -d' ' -f1)
if [ -f node_modules/.lock-sha256 ] && [ "$(cat node_modules/.lock-sha256)" = "$want" ]; then
  exit 0
fi
echo "npm-ci.sh: installing the browser test's packages (npm ci)"
PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error
echo "$want" > node_modules/.lock-sha256
