#!/usr/bin/env bash
# The README's main job: set up (idempotent), then run the dryness states on 2 MPI ranks
# and write the results table and pictures (default results/; pass --out DIR to change).
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$top/scripts/setup.sh"
cd "$top"
exec "$top/.venv/bin/cellsph-run-states" "$@"
