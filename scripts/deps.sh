#!/usr/bin/env bash
# Installs the Debian 12 packages stereocell needs, only those missing.
# Runs `apt-get update` first when the package lists are empty.
# `deps.sh --list` prints the packages and installs nothing (the check in
# scripts/check_deps.py reads it).
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libopencv-dev libopencv-contrib-dev
  libopen3d-dev libeigen3-dev
  libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  libcpp-httplib-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-opencv python3-numpy
  # The Python module (build/python) and its tests.
  pybind11-dev python3-dev python3-pytest
  clang-format ccache
  # The tuner test runs under xvfb-run, which needs xauth: only a Recommends
  # of xvfb, and this script installs with --no-install-recommends.
  chromium xvfb xauth xdotool
)

if [ "${1:-}" = "--list" ]; then
  echo "${packages[@]}" nodejs npm
  exit 0
fi

missing=()
# Node.js and npm, from Debian unless the machine has them already (a
# Node.js from elsewhere bundles its own npm, which Debian's npm conflicts
# with).
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  missing+=(nodejs npm)
fi
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# The front-end packages (three.js, playwright-core), pinned by
# web/package-lock.json, installed into web/node_modules when missing or
# when the lock is not the one they were installed from (its hash is kept
# beside them; npm's own hidden lock is rewritten by npm, so its time says
# nothing).
npm_deps() {
  local web stamp want
  web="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/web"
  stamp="$web/node_modules/.stereocell-lock.sha256"
  want="$(sha256sum <"$web/package-lock.json" | cut -d' ' -f1)"
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    echo "deps: npm packages present"
    return 0
  fi
  echo "deps: installing npm packages into web/node_modules"
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
  echo "$want" >"$stamp"
}

if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#packages[@]} packages present"
  npm_deps
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

if [ -z "$(ls -A /var/lib/apt/lists/ 2>/dev/null | grep -v -e '^lock$' -e '^partial$' -e '^auxfiles$')" ] \
   || ! apt-cache show "${missing[0]}" >/dev/null 2>&1; then
  echo "deps: updating package lists"
  $SUDO apt-get update -q
fi
echo "deps: installing ${missing[*]}"
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
npm_deps
