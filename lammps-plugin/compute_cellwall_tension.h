/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(cellwall/tension,ComputeCellwallTension);
// clang-format on
#else

#ifndef CELLSPH_COMPUTE_CELLWALL_TENSION_H
#define CELLSPH_COMPUTE_CELLWALL_TENSION_H

#include "compute.h"

namespace LAMMPS_NS {

// Global wall statistics reduced by bond_style cellwall/neohookean in its last
// compute(): mean stretch, height stretch, cell height Z, mean tension, min/max
// stretch, bond count.  Makes the wall-defined Z printable in thermo output.
class ComputeCellwallTension : public Compute {
 public:
  enum { MEAN_STRETCH = 0, HEIGHT_STRETCH, HEIGHT, MEAN_TENSION, MIN_STRETCH, MAX_STRETCH,
         NBONDS, NVALUES };

  ComputeCellwallTension(class LAMMPS *, int, char **);
  ~ComputeCellwallTension() override;
  void init() override;
  void compute_vector() override;

 private:
  const double *src[NVALUES];
  class BondCellwallNeohookean *bond = nullptr;
};

}    // namespace LAMMPS_NS

#endif
#endif
