#!/usr/bin/env bash
# Installs what the MeshLab plugin tests need (tests/meshlab): build tools, Debian's desktop
# MeshLab 2020.09, pymeshlab 2025.7.post1, and the MeshLab headers of both versions, taken from
# Debian's source packages (fetched under a private apt configuration, sha256-pinned, unpacked
# in a cache outside the repository: MeshLab sources are never committed). Idempotent.
set -euo pipefail
CACHE="${SHGRAIN_CACHE:-/opt/shgrain-cache}/meshlab"
VENVS="${SHGRAIN_VENVS:-/opt/shgrain-venvs}"
APT=(apt-get -o DPkg::Lock::Timeout=900 -y)
export DEBIAN_FRONTEND=noninteractive

# 1. Build tools, Qt 5.15 headers, the desktop MeshLab 2020.09 and an X server without a screen.
PKGS=(qtbase5-dev libqt5opengl5-dev libglew-dev libglu1-mesa-dev libeigen3-dev cmake g++ make
      xvfb xauth meshlab imagemagick x11-apps xdotool python3-venv dpkg-dev xz-utils)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  "${APT[@]}" update || true
  "${APT[@]}" install --no-install-recommends "${missing[@]}"
fi

# 2. pymeshlab 2025.7.post1 (the oracle venv has it; else a venv of our own).
PY=""
for v in "$VENVS/oracle" "$VENVS/meshlab"; do
  if [ -x "$v/bin/python" ] && "$v/bin/python" -c 'import pymeshlab' 2>/dev/null; then PY="$v/bin/python"; break; fi
done
if [ -z "$PY" ]; then
  python3 -m venv "$VENVS/meshlab"
  "$VENVS/meshlab/bin/pip" install --quiet 'pymeshlab==2025.7.post1'
  PY="$VENVS/meshlab/bin/python"
fi

# 3. MeshLab sources of both versions (headers only are used), from Debian source packages.
#    name|suite|orig tarball|sha256 (the Debian revision may move; the upstream tarball is pinned)
SOURCES=(
  "2025.07|sid|meshlab_2025.07~dfsg.orig.tar.xz|d22c98d362f2a284e481af8dbfc272b2222f5b9c67b3cf8bec57d1c3161886f4"
  "2020.09|bookworm|meshlab_2020.09+dfsg1.orig.tar.xz|d6715352ff65caffdec0292858d4263eb0c3cbbf3b1e5c2e2bab218e3f234630"
)
#    The deb-src lines name the Debian archive(s) this machine's own apt configuration uses (any
#    mirror or proxy; .ci/debian-sources.sh derives them), written only when something must be
#    downloaded.
mkdir -p "$CACHE/apt/lists/partial" "$CACHE/apt/archives/partial" "$CACHE/dl"
private_sources() {
  "$(dirname "$0")/debian-sources.sh" sid bookworm > "$CACHE/apt/sources.list"
  echo "install-meshlab: MeshLab sources from:"; cat "$CACHE/apt/sources.list"
}
PRIV=(-o Dir::Etc::SourceList="$CACHE/apt/sources.list" -o Dir::Etc::SourceParts=/dev/null
      -o Dir::State::Lists="$CACHE/apt/lists" -o Dir::Cache="$CACHE/apt"
      -o Dir::Cache::archives="$CACHE/apt/archives" -o APT::Get::List-Cleanup=0)
updated=0
for entry in "${SOURCES[@]}"; do
  IFS='|' read -r name suite tarball sha <<<"$entry"
  dest="$CACHE/src-$name"
  if [ -f "$dest/.ok" ]; then continue; fi
  if [ ! -f "$CACHE/dl/$tarball" ] || ! echo "$sha  $CACHE/dl/$tarball" | sha256sum -c --quiet 2>/dev/null; then
    if [ "$updated" = 0 ]; then private_sources; apt-get "${PRIV[@]}" update; updated=1; fi
    # (the Debian part may 404 while a mirror syncs; only the upstream tarball matters)
    ( cd "$CACHE/dl" && apt-get "${PRIV[@]}" source --download-only "meshlab/$suite" ) || true
    [ -f "$CACHE/dl/$tarball" ] || {
      echo "install-meshlab: meshlab source of $suite is no longer in the Debian archive" >&2
      echo "the meshlab $name source ($tarball) vanished from the archive" > "$CACHE/src-$name.missing"; continue; }
  fi
  if ! echo "$sha  $CACHE/dl/$tarball" | sha256sum -c --quiet; then
    echo "install-meshlab: $tarball does not match its pinned sha256 $sha" >&2
    echo "sha256 mismatch for $tarball" > "$CACHE/src-$name.missing"; continue
  fi
  rm -rf "$dest" && mkdir -p "$dest"
  tar -xf "$CACHE/dl/$tarball" -C "$dest" --strip-components=1
  rm -f "$CACHE/src-$name.missing"
  touch "$dest/.ok"
done
echo "install-meshlab: python $PY; sources under $CACHE"
