#!/usr/bin/env bash
# The Open MPI test command: set up the Open MPI path (idempotent, scripts/setup_openmpi.sh) and run
# its suite, tests/openmpi/, with .venv-openmpi's python (in the default suite those tests skip).
# Its comparison with the wheel/MPICH build needs .venv/ too (scripts/setup.sh, or scripts/test.sh).
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$top/scripts/setup_openmpi.sh"
cd "$top"
if [ "$(id -u)" = 0 ]; then
  # Open MPI's mpirun refuses root unless told; containers and CI run as root
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
# 2-rank tests on a machine with fewer cores than ranks
export OMPI_MCA_rmaps_base_oversubscribe=${OMPI_MCA_rmaps_base_oversubscribe:-1}
exec "$top/.venv-openmpi/bin/python" -m pytest -q tests/openmpi "$@"
