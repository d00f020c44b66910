#!/usr/bin/env bash
# debian-sources.sh SUITE...: prints `deb-src <archive> <suite> main` for each Debian archive this
# machine's own apt configuration uses (any mirror or proxy) and each SUITE. The archives are the
# Repo-URIs of its Debian main-archive index targets (Origin and Label "Debian", so not
# debian-security), as `apt-get indextargets` reports them; without downloaded lists it runs
# `apt-get update` once. Exit 1, with the reason, when there is none. Used by install-meshlab.sh.
set -euo pipefail
[ $# -gt 0 ] || { echo "usage: $0 SUITE..." >&2; exit 2; }
archives() {
  apt-get indextargets --format '$(REPO_URI)' 'Origin: Debian' 'Label: Debian' 'Target-Of: deb' 2>/dev/null | sort -u
}
mirrors=$(archives)
if [ -z "$mirrors" ]; then
  apt-get -o DPkg::Lock::Timeout=900 -qq update >&2 || true
  mirrors=$(archives)
fi
if [ -z "$mirrors" ]; then
  echo "debian-sources: no Debian archive in this machine's apt sources (apt-get indextargets);" >&2
  echo "  add a deb line for a Debian mirror and run apt-get update" >&2
  exit 1
fi
for m in $mirrors; do
  for s in "$@"; do echo "deb-src $m $s main"; done
done
