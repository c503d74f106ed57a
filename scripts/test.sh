#!/usr/bin/env bash
# The README's test command: set up (idempotent) and run the pytest suite.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$top/scripts/setup.sh"
cd "$top"
exec "$top/.venv/bin/python" -m pytest -q "$@"
