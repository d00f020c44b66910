#!/usr/bin/env bash
# Installs a one-node Slurm cluster's programs on Debian 12 (idempotent): munge, slurmctld,
# slurmd and the client commands (slurm-wlm). Nothing is configured or started here: the test
# tests/cluster (through .ci/slurm-up.sh) writes its own slurm.conf in a temporary folder,
# starts munged, slurmctld and slurmd on localhost, and stops them when it ends.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
need=()
command -v munged >/dev/null 2>&1 || need+=(munge)
command -v slurmctld >/dev/null 2>&1 || need+=(slurmctld)
command -v slurmd >/dev/null 2>&1 || need+=(slurmd)
command -v sbatch >/dev/null 2>&1 || need+=(slurm-client)
if [ ${#need[@]} -gt 0 ]; then
  $SUDO apt-get -o DPkg::Lock::Timeout=900 update -qq || true
  $SUDO apt-get -o DPkg::Lock::Timeout=900 install -y --no-install-recommends "${need[@]}"
fi
# the packages' own services are not used (the test runs its own daemons with its own config)
for s in slurmctld slurmd munge; do
  $SUDO systemctl disable --now "$s" >/dev/null 2>&1 || true
done
