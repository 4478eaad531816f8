#!/usr/bin/env bash
# What the test suite needs beyond pip (issue 15): Debian's chromium, driven
# headless by playwright in the replay page's tests, and node with npm for
# the second, independent MCAP reader (@mcap/core, pinned in
# tools/mcap-node/package-lock.json). Installs only what is missing; idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
missing=()
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)
if ((${#missing[@]})); then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
fi
if [ -f tools/mcap-node/package-lock.json ]; then
  (cd tools/mcap-node && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
fi
