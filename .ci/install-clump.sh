#!/usr/bin/env bash
# Installs what the clump/DEM tests need on Debian 12 (idempotent):
#  - DEM codes LIGGGHTS 3.8.0, YADE 2023.02a, LAMMPS 2022 (Debian packages), run headless by
#    tests/clump (real DEM runs of the exported assemblies);
#  - the clump-python / multisphere peers in ${SHGRAIN_VENVS:-/opt/shgrain-venvs}/clump (bench/clump_compare.sh).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
need=()
command -v liggghts >/dev/null 2>&1 || need+=(liggghts)
command -v yade >/dev/null 2>&1 || need+=(yade)
{ command -v lmp >/dev/null 2>&1 || command -v lmp_serial >/dev/null 2>&1; } || need+=(lammps)
if [ ${#need[@]} -gt 0 ]; then
  $SUDO apt-get -o DPkg::Lock::Timeout=900 update
  $SUDO apt-get -o DPkg::Lock::Timeout=900 install -y --no-install-recommends "${need[@]}"
fi
V="${SHGRAIN_VENVS:-/opt/shgrain-venvs}/clump"
if [ ! -x "$V/bin/python" ] || ! "$V/bin/python" -c "import CLUMP, multisphere" >/dev/null 2>&1; then
  command -v python3 >/dev/null || $SUDO apt-get -o DPkg::Lock::Timeout=900 install -y python3 python3-venv
  $SUDO mkdir -p "$(dirname "$V")"
  $SUDO chown "$(id -u)" "$(dirname "$V")" 2>/dev/null || true
  python3 -m venv "$V"
  # benchmark-only (bench/clump_*): a failure here must not fail CI
  "$V/bin/pip" install -q -r "$(dirname "$0")/../../shared/peers/requirements-clump.txt" 2>/dev/null \
    || "$V/bin/pip" install -q clump-python==0.3.3 multisphere==1.1.1 numpy==2.4.6 scipy==1.17.1 \
         trimesh==5.2.4 scikit-image==0.26.0 numpy-stl==4.1.4 rtree==1.4.1 \
    || echo "install-clump: the clump peer venv could not be installed (used by benchmarks only)"
fi
