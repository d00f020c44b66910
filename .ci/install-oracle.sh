#!/usr/bin/env bash
# The Python "oracle" environment used by tests that compare shgrain with scipy, scikit-learn,
# trimesh and MeshLab (pymeshlab). Idempotent; tests look for it at $SHGRAIN_VENVS/oracle.
set -euo pipefail
V="${SHGRAIN_VENVS:-/opt/shgrain-venvs}/oracle"
if [ ! -x "$V/bin/python" ] || ! "$V/bin/python" -c "import numpy, scipy, sklearn, pymeshlab, trimesh" 2>/dev/null; then
  python3 -m venv "$V"
  "$V/bin/pip" install -q --upgrade pip
  "$V/bin/pip" install -q "numpy<2.5" "scipy==1.17.1" "scikit-learn==1.9.1" "pymeshlab==2025.7.post1" "trimesh==5.2.4"
fi
"$V/bin/python" -c "import numpy, scipy, sklearn, pymeshlab, trimesh; print('oracle venv:', numpy.__version__, scipy.__version__, sklearn.__version__, pymeshlab.__version__ if hasattr(pymeshlab,'__version__') else 'pymeshlab')"
