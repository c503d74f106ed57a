/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifdef BOND_CLASS
// clang-format off
BondStyle(cellwall/neohookean,BondCellwallNeohookean);
// clang-format on
#else

#ifndef CELLSPH_BOND_CELLWALL_NEOHOOKEAN_H
#define CELLSPH_BOND_CELLWALL_NEOHOOKEAN_H

#include "bond.h"

#include <vector>

namespace LAMMPS_NS {

// Neo-Hookean wall element of Karunasena et al. (2014), Eq. 2-4: tension
// F_e = G Z0 T0 (lam - 1/(alpha^2 lam^5)), alpha from Eq. 3, plus a dashpot
// (Eq. 4): -gamma (v_rel . e) e along the element ('damp axial', the default) or
// -gamma v_rel on the whole relative velocity ('damp full').  Every compute() also sums
// alpha*lam, lam, F_e (and finds min/max lam) over its bonds, for the means over all ranks:
// the cell height Z = Z0 <alpha lam> that the fluid needs (architecture.md).
class BondCellwallNeohookean : public Bond {
 public:
  // global statistics of the last compute(), in this order (extract / compute cellwall/tension)
  enum { S_HEIGHT_STRETCH = 0, S_MEAN_STRETCH, S_MEAN_TENSION, S_HEIGHT, S_MIN_STRETCH,
         S_MAX_STRETCH, S_NBONDS, NSTATS };

  BondCellwallNeohookean(class LAMMPS *);
  ~BondCellwallNeohookean() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double equilibrium_distance(int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void write_data(FILE *) override;
  double single(int, double, int, int, double &) override;
  void *extract(const char *, int &) override;

  const double *stats() const { return stat; }
  // the extreme stretches of the last force evaluation into stats(): one reduction, made only when a
  // consumer asks (compute cellwall/tension), not every step; collective
  void reduce_extremes();
  // the sums behind stats() (and the per-molecule height stretches) of the last force evaluation.
  // By default compute() reduces them itself.  A consumer that reduces every step anyway (fix
  // cellfluid/drying) can ask for them to wait (defer_sums, reset by init_style) and carry them in
  // its own reduction: sums_pending/sums_count/pack_sums, one MPI_SUM, then unpack_sums.  Anyone
  // else reads them after reduce_sums (collective; nothing to do once reduced).
  void defer_sums(int flag) { defer = flag; }
  bool sums_pending() const { return sums_serial != sums_done; }
  int sums_count() const { return 5 + (permol ? (int) molsum.size() : 0); }
  void pack_sums(double *buf) const;
  void unpack_sums(const double *all);
  void reduce_sums();

  // the dashpot of Eq. 4: along the element (axial) or on the whole relative velocity (full)
  enum { DAMP_AXIAL = 0, DAMP_FULL = 1 };

  // tension (N) and stored energy (J) of one element of type t at stretch lam
  double tension(int t, double lam, double *alpha = nullptr) const;
  double energy_of(int t, double lam) const;

 protected:
  double *G, *Z0, *T0, *L0, *beta, *gamma;
  double stat[NSTATS];
  double ext_local[2] = {0.0, 0.0};    // this rank's max lam and -min lam of the last evaluation
  long ext_serial = 0, ext_done = 0;   // evaluations made, and the one reduced last
  double sum_local[5] = {0.0, 0.0, 0.0, 0.0, 0.0};    // this rank's sums of the last evaluation
  long sums_serial = 0, sums_done = 0;  // evaluations made, and the one whose sums were reduced last
  int defer = 0;                        // 1: compute() leaves the sums to a consumer's reduction
  std::vector<double> sumbuf, sumall;   // reduce_sums' buffers
  int damp;            // DAMP_AXIAL or DAMP_FULL
  double legacy_G1;    // G[1] of a restart file without settings (read_restart_settings), else 0
  int permol = 0;      // 1: also the height stretch of every molecule ('permolecule yes')
  int nmol = 0;
  std::vector<double> hsmol, molsum;
  int shrink_on = 0;   // 1: the rest length of each element is rest_scale L0 (set by fix cellfluid/drying)
  std::vector<double> rest_scale;
  double rest_scale_of(int i) const;
  void allocate();
};

}    // namespace LAMMPS_NS

#endif
#endif
