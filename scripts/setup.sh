#!/usr/bin/env bash
# Idempotent setup, called by both README commands (scripts/run_states.sh, scripts/test.sh).
#  1. .venv/ with the pinned dependencies of constraints.txt (reinstalled only when that file changes);
#  2. the plugin cellsphplugin.so built from lammps-plugin/ against the wheel's headers
#     (incremental: a changed C++ source is rebuilt every time this runs);
#  3. the cellsph package (analysis/) installed editable, whose lammps.plugins entry point
#     points LAMMPS at the one build directory, so no stale copy can shadow a fresh build.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$top"
PY=${PYTHON:-python3}
venv="$top/.venv"
log() { printf '[setup] %s\n' "$*" >&2; }

if [ ! -x "$venv/bin/python" ]; then
  log "creating $venv"
  "$PY" -m venv "$venv"
fi
stamp="$venv/.cellsph-constraints"
if ! cmp -s constraints.txt "$stamp"; then
  log "installing pinned dependencies (constraints.txt)"
  "$venv/bin/python" -m pip install -q --upgrade pip
  # every line of constraints.txt is a package to install at exactly that version
  "$venv/bin/python" -m pip install -q -r constraints.txt
  cp constraints.txt "$stamp"
fi

log "building the plugin"
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S "$top" -B "$top/build" -DCELLSPH_PYTHON="$venv/bin/python" -DCMAKE_BUILD_TYPE=Release >"$top/build.log" 2>&1 \
  || { cat "$top/build.log" >&2; exit 1; }
cmake --build "$top/build" -j "$jobs" >>"$top/build.log" 2>&1 || { cat "$top/build.log" >&2; exit 1; }

if ! "$venv/bin/python" -c "import cellsph.plugin" >/dev/null 2>&1 \
   || [ pyproject.toml -nt "$venv/.cellsph-installed" ]; then
  log "installing the cellsph package (editable)"
  "$venv/bin/python" -m pip install -q --no-deps --no-build-isolation -e . >&2
  touch "$venv/.cellsph-installed"
fi
# 'from lammps import lammps' needs the venv's libmpi.so.12 loaded first: a .pth file makes every
# start of the venv's Python register the hook of cellsph._mpipreload that does it
site=$("$venv/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
echo "import cellsph._mpipreload" > "$site/cellsph_mpipreload.pth"
# fail here, not in a deck, when the styles are not found
"$venv/bin/python" -m cellsph.plugin --check >&2
