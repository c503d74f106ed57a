"""cellsph: SPH-DEM plant cell drying model for LAMMPS.

The package holds the locator of the LAMMPS plugin (``cellsph.plugin``), the cell
builder (``cellsph.model.builder``, command ``cellsph-build-cell``) and the runner and
analysis tools.  See the README for the layout.
"""

from pathlib import Path

__version__ = "0.1.0"

#: repository root (the package is installed editable from ``analysis/``)
REPO_ROOT = Path(__file__).resolve().parents[2]
