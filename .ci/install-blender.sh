#!/usr/bin/env bash
# Installs the two Blender hosts the add-on is tested in (idempotent):
#  - Debian's `blender` 3.4.1 (legacy add-on with bl_info; runs on Debian's system Python 3.11,
#    so numpy comes from `python3-numpy`),
#  - `bpy` 5.0.1 from PyPI (extension with blender_manifest.toml) in its own venv
#    ${SHGRAIN_VENVS:-/opt/shgrain-venvs}/bpy (the wheel needs numpy<2).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
APT="$SUDO apt-get -o DPkg::Lock::Timeout=900"

need=""
command -v blender >/dev/null 2>&1 || need="$need blender"
dpkg -s python3-numpy >/dev/null 2>&1 || need="$need python3-numpy"
dpkg -s python3-venv >/dev/null 2>&1 || need="$need python3-venv"
if [ -n "$need" ]; then
  $APT update
  $APT install -y --no-install-recommends $need
fi

VENVS="${SHGRAIN_VENVS:-/opt/shgrain-venvs}"
V="$VENVS/bpy"
if ! "$V/bin/python" -c 'import bpy, sys; sys.exit(0 if bpy.app.version[:2] == (5, 0) else 1)' >/dev/null 2>&1; then
  $SUDO mkdir -p "$VENVS"
  [ -w "$VENVS" ] || $SUDO chown "$(id -u):$(id -g)" "$VENVS"
  python3 -m venv "$V"
  "$V/bin/python" -m pip install --quiet --upgrade pip
  "$V/bin/python" -m pip install --quiet 'numpy<2' 'bpy==5.0.1'
fi
blender --version | head -1
"$V/bin/python" -c 'import bpy; print("bpy", bpy.app.version_string)'
