/* ----------------------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   compute cellwall/tension: reports the statistics that bond_style
   cellwall/neohookean reduces over all bonds in each compute(); no extra
   pass over the bonds and no extra communication.
------------------------------------------------------------------------- */

#include "compute_cellwall_tension.h"

#include "bond.h"
#include "bond_cellwall_neohookean.h"
#include "error.h"
#include "force.h"
#include "update.h"

using namespace LAMMPS_NS;

ComputeCellwallTension::ComputeCellwallTension(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg)
{
  if (narg != 3) error->all(FLERR, "Illegal compute cellwall/tension command: expected 'compute ID group cellwall/tension'");
  vector_flag = 1;
  size_vector = NVALUES;
  extvector = 0;
  vector = new double[NVALUES];
  for (int k = 0; k < NVALUES; k++) {
    vector[k] = 0.0;
    src[k] = nullptr;
  }
}

ComputeCellwallTension::~ComputeCellwallTension()
{
  delete[] vector;
}

void ComputeCellwallTension::init()
{
  Bond *b = force->bond_match("cellwall/neohookean");
  if (!b) error->all(FLERR, "Compute cellwall/tension requires bond_style cellwall/neohookean");
  bond = dynamic_cast<BondCellwallNeohookean *>(b);
  if (!bond) error->all(FLERR, "Compute cellwall/tension: the bond style is not a cellwall/neohookean");
  const char *names[NVALUES] = {"mean_stretch", "height_stretch", "height", "mean_tension",
                                "min_stretch",  "max_stretch",    "nbonds"};
  for (int k = 0; k < NVALUES; k++) {
    int dim = -1;
    src[k] = static_cast<const double *>(b->extract(names[k], dim));
    if (!src[k] || dim != 0)
      error->all(FLERR, "Compute cellwall/tension: bond style does not provide {}", names[k]);
  }
}

void ComputeCellwallTension::compute_vector()
{
  invoked_vector = update->ntimestep;
  bond->reduce_sums();    // collective; nothing to do if the fluid fix has reduced them already
  // the bond style sums only when forces are evaluated: before the first run there is nothing
  if (*src[NBONDS] <= 0.0)
    error->all(FLERR, "Compute cellwall/tension: no bond forces evaluated yet (use it after 'run 0' "
               "or during a run)");
  bond->reduce_extremes();
  for (int k = 0; k < NVALUES; k++) vector[k] = *src[k];
}
