#!/usr/bin/env bash
# Idempotent set-up for a fresh Debian 12 machine: installs only what is missing and says what.
#   Debian packages: openfoam (interFoam, gmshToFoam), gmsh, libcjson-dev (the SPH scene reader), gcc, make
#   Python: a virtual environment in .venv with the pinned versions of requirements.lock (numpy, pyvista, meshio,
#   gmsh, matplotlib, pytest and what they need; the ranges are in pyproject.toml)
# A second run installs nothing. Usage: scripts/setup.sh [--no-foam]
set -euo pipefail
cd "$(dirname "$0")/.."
want_foam=1
[ "${1:-}" = "--no-foam" ] && want_foam=0

debs=(gcc make libcjson-dev gmsh python3-venv)
[ "$want_foam" = 1 ] && debs+=(openfoam)
missing=()
for p in "${debs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" != 0 ]; then
    echo "setup: missing Debian packages: ${missing[*]}" >&2
    echo "setup: run as root, or: sudo apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
  echo "setup: installing Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q >/dev/null
  apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
fi

# Python environment: the pinned versions of requirements.lock (the ones the tests passed with), then the
# project itself without re-resolving; re-installed only when pyproject.toml or the lock changes.
# Upgrading is `make lock` (re-resolves pyproject.toml's ranges in a scratch environment, rewrites the lock).
py=${PYTHON:-python3}
stamp=.venv/.installed
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating Python virtual environment .venv"
  "$py" -m venv .venv
fi
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ requirements.lock -nt "$stamp" ]; then
  echo "setup: installing the Python packages of requirements.lock and the project into .venv"
  .venv/bin/pip install -q --disable-pip-version-check -r requirements.lock
  .venv/bin/pip install -q --disable-pip-version-check --no-deps -e '.[test]'
  touch "$stamp"
fi
