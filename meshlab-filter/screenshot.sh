#!/usr/bin/env bash
# Makes docs/img/meshlab.png: desktop MeshLab 2020.09 under Xvfb showing a scanned stone beside
# its SH reconstruction, the reconstruction made by our plugin inside meshlabserver.
#
# usage: meshlab-filter/screenshot.sh [stone.stl] [lmax] [out.png]
# Needs the plugin's private MeshLab prefix, which the tests build:
#   cargo test --release meshlab::meshlabserver
# and xvfb-run, xdotool, ImageMagick (.ci/install-meshlab.sh installs them).
set -euo pipefail
cd "$(dirname "$0")/.."
STONE=$(realpath "${1:-../shared/data/stones/stone-4.stl}")
LMAX=${2:-20}
OUT=${3:-docs/img/meshlab.png}
PRE=target/meshlab-plugin/2020/prefix
[ -x "$PRE/bin/meshlab" ] || { echo "no $PRE: run 'cargo test --release meshlab::meshlabserver' first" >&2; exit 1; }
for p in xvfb-run xdotool import convert; do command -v $p >/dev/null || { echo "$p is missing" >&2; exit 1; }; done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export XDG_RUNTIME_DIR=$work

# 1. The reconstruction, by our filter; meshlabserver saves the current layer (ours) as PLY (its OBJ
#    reader asserts on the OBJ its own writer makes).
#    (meshlabserver 2020.09 aborts unless a script gives every parameter.)
cat > "$work/recon.mlx" <<EOF
<!DOCTYPE FilterScript>
<FilterScript>
 <filter name="shgrain: SH Reconstruction">
  <Param type="RichString" name="coeffs_in" value=""/>
  <Param type="RichInt" name="lmax" value="$LMAX"/>
  <Param type="RichInt" name="resolution" value="40"/>
  <Param type="RichInt" name="lanczos_l0" value="0"/>
  <Param type="RichBool" name="on_the_mesh" value="true"/>
  <Param type="RichString" name="json_out" value=""/>
 </filter>
</FilterScript>
EOF
xvfb-run -a "$PRE/bin/meshlabserver" -i "$STONE" -o "$work/recon.ply" -s "$work/recon.mlx" > "$work/server.log" 2>&1 \
  || { cat "$work/server.log" >&2; exit 1; }

# 2. A project: the scan, and the reconstruction (principal frame, centred at the origin)
#    moved 1.3 scan widths to the right (the filter put it on the scan).
read -r w < <(python3 - "$STONE" <<'EOF'
import struct, sys
b = open(sys.argv[1], 'rb').read()
n = struct.unpack_from('<I', b, 80)[0]
lo, hi = [1e300] * 3, [-1e300] * 3
for t in range(n):
    v = struct.unpack_from('<9f', b, 84 + 50 * t + 12)
    for k in range(9):
        lo[k % 3] = min(lo[k % 3], v[k]); hi[k % 3] = max(hi[k % 3], v[k])
print(max(h - l for l, h in zip(lo, hi)))
EOF
)
tx=$(python3 -c "print(1.3 * $w)")
cat > "$work/scene.mlp" <<EOF
<!DOCTYPE MeshLabDocument>
<MeshLabProject>
 <MeshGroup>
  <MLMesh label="scan: $(basename "$STONE")" filename="$STONE">
   <MLMatrix44>
1 0 0 0 
0 1 0 0 
0 0 1 0 
0 0 0 1 
</MLMatrix44>
  </MLMesh>
  <MLMesh label="SH reconstruction, lmax $LMAX" filename="$work/recon.ply">
   <MLMatrix44>
1 0 0 $tx 
0 1 0 0 
0 0 1 0 
0 0 0 1 
</MLMatrix44>
  </MLMesh>
 </MeshGroup>
 <RasterGroup/>
</MeshLabProject>
EOF

# 3. The desktop application under Xvfb: hide the layer dialog, fit the view, grab the window.
cat > "$work/shot.sh" <<EOF
set -u
"$PRE/bin/meshlab" "$work/scene.mlp" > "$work/gui.log" 2>&1 &
pid=\$!
# wait until both meshes are open, then for the main window
for i in \$(seq 1 120); do [ "\$(grep -c 'Opened mesh' "$work/gui.log")" -ge 2 ] && break; sleep 0.5; done
sleep 2
w=""
for i in \$(seq 1 60); do
  for c in \$(xdotool search --onlyvisible --name "MeshLab" 2>/dev/null); do
    xdotool getwindowgeometry \$c >/dev/null 2>&1 && w=\$c
  done
  [ -n "\$w" ] && break; sleep 0.5
done
[ -n "\$w" ] || { echo "no MeshLab window"; kill \$pid; exit 1; }
xdotool windowmove \$w 0 0 windowsize \$w 1000 700; sleep 1
xdotool windowfocus \$w; sleep 0.5
xdotool mousemove 150 300 click 1; xdotool key ctrl+l; sleep 1
xdotool mousemove 300 300 click 1; xdotool key ctrl+h; sleep 3
import -window \$w "$work/shot.png"
kill \$pid
EOF
timeout 120 xvfb-run -a -s "-screen 0 1000x700x24" bash "$work/shot.sh" > "$work/shot.log" 2>&1 || { cat "$work/shot.log" "$work/gui.log" >&2; exit 1; }
mkdir -p "$(dirname "$OUT")"
convert "$work/shot.png" -resize 800x -colors 128 "PNG8:$OUT"
echo "wrote $OUT ($(stat -c %s "$OUT") bytes)"
