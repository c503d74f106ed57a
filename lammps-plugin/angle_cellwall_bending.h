/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifdef ANGLE_CLASS
// clang-format off
AngleStyle(cellwall/bending,AngleCellwallBending);
// clang-format on
#else

#ifndef CELLSPH_ANGLE_CELLWALL_BENDING_H
#define CELLSPH_ANGLE_CELLWALL_BENDING_H

#include "angle.h"

#include <cmath>

namespace LAMMPS_NS {

// Wall bending stiffness of Karunasena et al. (2014), Eq. 7, read as the
// conservative joint energy E = -2 k_b ln cos(dtheta/2), dtheta = theta - theta_ref,
// theta the signed external (turning) angle in the xy plane at the middle atom.
// The torque k_b tan(dtheta/2) becomes forces torque/L normal to each element.
class AngleCellwallBending : public Angle {
 public:
  AngleCellwallBending(class LAMMPS *);
  ~AngleCellwallBending() override;
  void compute(int, int) override;
  void coeff(int, char **) override;
  void init_style() override;
  double equilibrium_angle(int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_data(FILE *) override;
  double single(int, int, int, int) override;
  void *extract(const char *, int &) override;

  // |dtheta| beyond which the torque is held at its value there (energy linear).
  // M_PI as in every style: the PyPI wheel's headers have no math_const.h (MathConst::MY_PI).
  static constexpr double DTHETA_CAP = 0.9 * M_PI;

 protected:
  double *kb, *theta_ref;    // N m / rad, radians (coefficient given in degrees)
  double *theta_deg;         // theta_ref as given, for write_data
  double *cref, *sref;       // cos, sin of theta_ref
  int *peratom;              // 1: 'angle_coeff N kb atom', the reference of each joint is its middle atom's
  int ref_index;             // index of the per-atom vector thetaref (degrees), -1: none needed
  void allocate();
  void atom_reference(const double *tref, int j, double &cr, double &sr) const;
  // energy (J, if eflag) and torque dE/dtheta (N m) of a joint of type t whose signed
  // turning angle has sine st and cosine ct, against a reference of cosine cr and sine sr
  void joint(int t, double st, double ct, double cr, double sr, int eflag, double &e, double &torque) const;
};

}    // namespace LAMMPS_NS

#endif
#endif
