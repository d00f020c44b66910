#!/bin/sh
# Test dependency of the `desc` area: `shgrain convergence --plot` draws its labels with DejaVu
# Sans. (The convex hull no longer needs libclang: it is our own exact Quickhull.) Idempotent.
set -e
export DEBIAN_FRONTEND=noninteractive
if [ ! -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get -o DPkg::Lock::Timeout=900 update
  $SUDO apt-get -o DPkg::Lock::Timeout=900 install -y --no-install-recommends fonts-dejavu-core
fi
