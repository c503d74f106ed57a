/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(sph/cellfluid,PairSPHCellfluid);
// clang-format on
#else

#ifndef CELLSPH_PAIR_SPH_CELLFLUID_H
#define CELLSPH_PAIR_SPH_CELLFLUID_H

#include "pair.h"

#include <vector>

namespace LAMMPS_NS {

// Cell fluid of Karunasena et al. (2014), Eq. 9-11, 13, 15: quartic-kernel
// 2-D SPH with 3-D masses/densities and the 1/Z cell-height factor, Tait EOS
// per particle, continuity density rate.  The density itself is integrated
// by fix cellfluid/drying (docs/styles/pair_sph_cellfluid.md).
class PairSPHCellfluid : public Pair {
 public:
  PairSPHCellfluid(class LAMMPS *);
  ~PairSPHCellfluid() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void write_data(FILE *) override;
  void write_data_all(FILE *) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  void *extract(const char *, int &) override;
  double memory_usage() override;

  // per-atom results of the last compute(), indexed like the atoms of that call
  double *press;    // pressure P_i (Pa), Eq. 13, local and ghost atoms
  double *drho;     // density rate (1/Z) d rho*/dt (kg m^-3 s^-1), Eq. 14 first term, local atoms
  int nmax;
  double *mom;      // moment M_i of the last compute (moment yes), local atoms
  // per atom and step (local and ghost), one record of all a pair reads of its atoms, so the inner
  // loop has no division and touches one cache line per neighbour: x, y (m), vx, vy (m/s), m (kg),
  // P/rho^2 (m^5 kg^-1 s^-2), 1/rho (m^3/kg), 2-D volume m/(rho Z) (m^2); stride 8
  double *pk;
  double *acc;    // the pair sums per atom, stride 4: fx, fy (N), rho rate, moment

 protected:
  double h, Z, hmax;     // smoothing length (m), cell height (m), cut-off bound 2*hmax (m)
  int hmax_set;
  double hfollow;        // > 0: each run's neighbour bound is min(hmax, hfollow * its starting h)
  double hcut;           // this run's bound (m): the neighbour cut-off is 2*hcut
  double *rho0, *bulk, *pturgor, *visc;    // per type: rho0 (kg/m^3), K (Pa), P_T (Pa), mu (Pa s)
  int rho_index;         // index of the custom double vector 'rho'
  int press_index;       // index of an optional custom vector 'pressure' (-1: none)

  int moment_flag;        // 1: divide the kernel gradient by the mean full-support moment
  int moment_every;       // 'momentevery N': the mean is taken on steps that are multiples of N and at
                          // each run's set-up, and held in between (1: every step)
  int moment_now;         // 1: this compute takes the mean (the reverse communication carries M_i)
  double moment_mean;     // that mean of the last compute that took it (0: none or off)
  double moment_factor;   // 1/moment_mean, or 1

  double dt_warned;      // time step of the last stability warning (0: none yet)
  // 'permolecule yes': one h and Z per molecule ID (1..nmol), pairs only within a molecule
  int permol, nmol;
  double *hmol, *zmol;   // by molecule ID (m); set by fix cellfluid/drying
  double **cellc;        // per molecule and step: 1/Z, 1/h, (2h)^2, the (1/r) dW/dr prefactor
  int cell_of(tagint m) const { return (m >= 1 && m <= nmol) ? (int) m : 0; }
  void size_cells();
  // the neighbour build (Neighbor::ncalls) whose list sort_neighbours() put in order of distance, and
  // whether that list held no pair of two molecules (then the pair loop needs no molecule test:
  // 'neigh_modify exclude molecule/inter')
  bigint sorted_build;
  int mol_clean;
  std::vector<double> sortkey;    // its scratch: one atom's keys (grown to the longest list, not per step)
  void sort_neighbours();
  template <int CELLS, int EVFLAG, int MOMENT> void eval();

  void allocate();
  void grow_peratom();
  void check_timestep();
  void apply_moment(int);
  void set_hcut();
};

}    // namespace LAMMPS_NS

#endif
#endif
