/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   The Tait equation of state of the cell fluid, Eq. 13 of Karunasena et al.
   (2014), written once for pair sph/cellfluid (the pressure of every atom)
   and fix cellfluid/drying (the implicit mass transfer, which needs P at a
   trial density).  Not a style: the name keeps it out of the style list.
------------------------------------------------------------------------- */

#ifndef CELLSPH_EOS_H
#define CELLSPH_EOS_H

namespace LAMMPS_NS {
namespace Cellsph {

  // P = P_T + K ((rho/rho0)^7 - 1) (Pa).  (rho/rho0)^7 by three products rather than
  // pow(): cheaper, and the same bits in both callers.  The implicit transfer's Newton
  // step also needs (rho/rho0)^7 for dP/drho; it is stored in *ratio7 if given.
  inline double tait_pressure(double rho, double rho0, double bulk, double pturgor,
                              double *ratio7 = nullptr)
  {
    const double s = rho / rho0;
    const double s2 = s * s;
    const double s7 = s2 * s2 * s2 * s;
    if (ratio7) *ratio7 = s7;
    return pturgor + bulk * (s7 - 1.0);
  }

}    // namespace Cellsph
}    // namespace LAMMPS_NS

#endif
