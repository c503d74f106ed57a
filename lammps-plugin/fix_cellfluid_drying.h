/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(cellfluid/drying,FixCellfluidDrying);
// clang-format on
#else

#ifndef CELLSPH_FIX_CELLFLUID_DRYING_H
#define CELLSPH_FIX_CELLFLUID_DRYING_H

#include "fix.h"

#include <vector>

namespace LAMMPS_NS {

// Owns the state of the cell fluid (docs/styles/fix_cellfluid_drying.md):
// integrates the density by Eq. 14, the particle masses by Eq. 17 (osmotic
// transfer), and updates the cell height Z (from the wall) and the smoothing
// length h (Eq. 12) that pair sph/cellfluid uses.
class FixCellfluidDrying : public Fix {
 public:
  enum { NVALUES = 10 };
  FixCellfluidDrying(class LAMMPS *, int, char **);
  ~FixCellfluidDrying() override;
  int setmask() override;
  void end_of_step() override;
  void post_run() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void final_integrate() override;
  double compute_vector(int) override;
  double compute_array(int, int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  void *extract(const char *, int &) override;

 private:
  enum { ZFIXED, ZWALL, ZVARIABLE };
  int transfer;          // Eq. 17 on/off
  double lp, osmotic;    // L_p (m Pa^-1 s^-1), Pi (Pa)
  char *pivarname;       // Pi from this equal-style variable, every step (nullptr: the number)
  int pivar;
  char *ptvarname;       // 'pt v_name': the pair's P_T of every fluid type set from it, every step
  int ptvar;
  int implicit;          // 1: backward-Euler Eq. 17 per particle (stable for any L_p)
  int keep_momentum;     // 1: the fluid's momentum is not changed by Eq. 17 or the ramp
  int share_mass;        // 1: Eq. 17's total shared in proportion to the masses (mass ratios kept)
  int zmode;
  double zref;           // Z0 of Z = Z0 * height_stretch (m)
  char *zvarname;
  int zvar;
  int hadapt;            // Eq. 12 on/off
  double h0, d0;         // h = h0 D / D0 (m, m)
  char *geomid;
  class Compute *geom;
  int geom_every;        // evaluate the geometry every this many steps
  // 'hguard F H N': every N steps, end the run (as fix halt ... error continue) once F times the
  // largest h reaches the pair's neighbour bound while that bound is below H
  double hguard_f, hguard_h;
  int hguard_hit;
  bigint geom_last;      // step of the last evaluation (-1: at the next step)
  double geo_area, geo_perim, geo_diam;
  double mref;           // reference mass of X/X0 (kg); <= 0: total at the first setup
  int mref_given;        // 1: mref set by the keyword (the ramp then ends on X mref)
  char *cellref_file;    // 'cellref FILE': each cell's D0 and M0 (a disordered tissue), nullptr: none
  void read_cellref();
  int restored;          // 1 after restart(): push Z and h into the pair at init
  // mass ramp (stage-2 start): total mass goes linearly from ramp_m0 to
  // ramp_frac*ramp_m0 over ramp_n steps from step ramp_start, by uniform scaling
  int ramp;
  double ramp_frac;
  bigint ramp_n, ramp_start;
  double dtv, dtf;
  double dm_local;       // mass gained on this rank in the last step (kg)

  // Per cell: one entry for a single cell; in a tissue (geometry compute and pair with
  // 'permolecule yes') one per molecule ID, entry c for molecule c + 1.
  int cells;             // 1: a tissue
  int ncell;
  std::vector<double> zc, hc;      // Z and h (m), mirrored into the pair
  std::vector<double> mrefc;       // reference mass of X/X0 (kg)
  std::vector<double> d0c;         // D0 of Eq. 12 (m): h adapt's, or the cellref file's
  std::vector<double> areac;       // A_c of the last step (m^2)
  std::vector<double> rampm0c;     // the ramp's start mass (kg)
  std::vector<double> nfc;         // fluid atoms
  std::vector<double> geo;         // area, perimeter, diameter of the last evaluation
  std::vector<double> coefc, sharec, scalec, ratioc, cbuf, cmass;    // per-step scratch
  std::vector<double> red_loc, red_all;    // a step's per-cell reductions (this rank's part, the sums)
  bigint acache_step;
  double hrestored;
  int cell_of(int i) const;    // entry of local atom i: its molecule ID - 1 in a tissue, else 0
  void size_cells(int);
  double shrink;         // wall contraction c: rest length s L0, s = 1 - c (1 - min(1, X/X0)) (0: off)
  double *prest;         // the bond style's rest-length scales (index 0, or molecule ID in a tissue)
  void update_shrink();
  void push_state();

  class Pair *pair;
  double *pz, *ph, *phmax;
  double *bond_hs;       // bond style's "height_stretch"
  double *bond_hsmol;    // and per molecule ID, "height_stretch_mol" (a tissue)
  // the wall's bond style, whose sums (the height stretch) ride in this fix's momentum reduction
  class BondCellwallNeohookean *wallsums;
  double *pzmol, *phmol; // the pair's Z and h per molecule ID (a tissue)

  bigint cache_step;
  double cache[NVALUES];

  // one cell: the momentum shift of this step, applied in the density's pass of the new Z
  bool shift_pending = false;
  double shift_x = 0.0, shift_y = 0.0;
  double *rho_vector();
  void apply_ramp(double *rho, double *rmass);
  // Eq. 17 for particle i this step (kg): explicit, or backward Euler.  Inline: called once per fluid
  // atom and step, and a call there kept that loop's sum in memory
  double particle_transfer(int i, double coef, const double *rho, const double *rmass, const double *press,
                           const double *prho0, const double *pbulk, const double *ppt, const int *type) const
  {
    const int t = type[i];
    return implicit ? rmass[i] * (implicit_ratio(coef * rho[i] / rmass[i], rho[i], prho0[t], pbulk[t], ppt[t]) - 1.0)
                    : coef * rho[i] * (press[i] + osmotic);
  }
  int one_of(int, char **, int, const char *, const char *, const char *);
  double implicit_ratio(double a, double rho, double rho0, double bulk, double pturgor) const;
  void update_geometry();
  int equal_variable(const char *name, const char *what);
  void update_osmotic();
  void update_turgor();
};

}    // namespace LAMMPS_NS

#endif
#endif
