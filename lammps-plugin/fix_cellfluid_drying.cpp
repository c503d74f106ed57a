/* ----------------------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   fix cellfluid/drying: the state of the cell fluid.
     d rho_i/dt = (1/Z) d rho*_i/dt - (rho_i/Z) dZ/dt + (rho_i/m_i) dm_i/dt   (Eq. 14)
     dm_i/dt    = -A_c L_p rho_i (P_i + Pi) / n_f,  A_c = perimeter Z + 2 area (Eq. 17)
     Z          = Z0 * height_stretch of the wall bond style (or fixed, or a variable)
     h          = h0 D / D0                                                   (Eq. 12)
   The continuity term (rate from pair sph/cellfluid) is integrated with two
   half steps around the force evaluation (trapezoidal, as fix sph does); the
   height and mass terms are integrated exactly: rho *= Z_old/Z_new and
   rho *= m_new/m_old, so rho*Z/m changes only through the continuity term.
   The height term has the mass-conserving sign: Eq. 16 as printed has the
   opposite sign of a derivative (docs/model.md, 'Density').
------------------------------------------------------------------------- */

#include "fix_cellfluid_drying.h"

#include "atom.h"
#include "bond.h"
#include "bond_cellwall_neohookean.h"
#include "cellsph_eos.h"
#include "comm.h"
#include "compute.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "input.h"
#include "modify.h"
#include "pair.h"
#include "timer.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ----------------------------------------------------------------------
   the value after keyword arg[iarg]: 0 for 'no', 1 for 'yes' (two named
   choices), an ERROR naming the keyword and the value otherwise
------------------------------------------------------------------------- */

int FixCellfluidDrying::one_of(int narg, char **arg, int iarg, const char *what, const char *no,
                               const char *yes)
{
  if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, std::string("fix cellfluid/drying ") + what, error);
  if (strcmp(arg[iarg + 1], no) == 0) return 0;
  if (strcmp(arg[iarg + 1], yes) == 0) return 1;
  error->all(FLERR, "Fix cellfluid/drying: {} {} must be {} or {}", what, arg[iarg + 1], no, yes);
  return 0;
}

/* ---------------------------------------------------------------------- */

FixCellfluidDrying::FixCellfluidDrying(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), pivarname(nullptr), ptvarname(nullptr), zvarname(nullptr), geomid(nullptr), geom(nullptr), pair(nullptr),
    pz(nullptr), ph(nullptr), phmax(nullptr), bond_hs(nullptr), bond_hsmol(nullptr), wallsums(nullptr), pzmol(nullptr), phmol(nullptr)
{
  transfer = 0;
  implicit = 0;
  share_mass = 0;
  keep_momentum = 0;
  lp = osmotic = 0.0;
  pivar = ptvar = -1;
  zmode = ZFIXED;
  zref = 0.0;
  zvar = -1;
  hadapt = 0;
  h0 = d0 = 0.0;
  mref = 0.0;
  mref_given = 0;
  cellref_file = nullptr;
  restored = 0;
  dm_local = 0.0;
  cache_step = -1;
  geom_every = 1;
  geom_last = -1;
  ramp = 0;
  ramp_frac = 0.0;
  ramp_n = 0;
  ramp_start = -1;
  cells = 0;
  ncell = 0;
  acache_step = -1;
  shrink = 0.0;
  prest = nullptr;
  hrestored = 0.0;
  hguard_f = hguard_h = 0.0;
  hguard_hit = 0;

  int iarg = 3;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key == "transfer") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying transfer", error);
      if (strcmp(arg[iarg + 1], "no") == 0) {
        transfer = 0;
        iarg += 2;
      } else {
        if (iarg + 2 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying transfer Lp Pi", error);
        transfer = 1;
        lp = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
        if (!(lp >= 0.0)) error->all(FLERR, "Fix cellfluid/drying: permeability L_p = {} must be >= 0", lp);
        if (strncmp(arg[iarg + 2], "v_", 2) == 0) {    // a drying path lowers Pi as it runs
          delete[] pivarname;
          pivarname = utils::strdup(arg[iarg + 2] + 2);
        } else {
          osmotic = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
          if (!std::isfinite(osmotic)) error->all(FLERR, "Fix cellfluid/drying: osmotic potential Pi = {} must be finite", osmotic);
        }
        iarg += 3;
        if (iarg < narg && strcmp(arg[iarg], "implicit") == 0) {
          implicit = 1;
          iarg++;
        }
        if (iarg < narg && strcmp(arg[iarg], "share") == 0) {
          share_mass = one_of(narg, arg, iarg, "transfer share", "particle", "mass");
          iarg += 2;
        }
      }
    } else if (key == "z") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying z", error);
      const std::string mode = arg[iarg + 1];
      if (mode == "fixed") {
        zmode = ZFIXED;
        iarg += 2;
      } else if (mode == "wall") {
        if (iarg + 2 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying z wall Z0", error);
        zmode = ZWALL;
        zref = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
        if (!(zref > 0.0)) error->all(FLERR, "Fix cellfluid/drying: reference height Z0 = {} must be > 0", zref);
        iarg += 3;
      } else if (mode == "variable") {
        if (iarg + 2 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying z variable v_name", error);
        zmode = ZVARIABLE;
        if (strncmp(arg[iarg + 2], "v_", 2) != 0)
          error->all(FLERR, "Fix cellfluid/drying: z variable needs v_name, got {}", arg[iarg + 2]);
        zvarname = utils::strdup(arg[iarg + 2] + 2);
        iarg += 3;
      } else {
        error->all(FLERR, "Fix cellfluid/drying: unknown z mode {}: expected fixed, wall or variable", mode);
      }
    } else if (key == "h") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying h", error);
      const std::string mode = arg[iarg + 1];
      if (mode == "fixed") {
        hadapt = 0;
        iarg += 2;
      } else if (mode == "adapt") {
        if (iarg + 3 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying h adapt h0 D0", error);
        hadapt = 1;
        h0 = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
        d0 = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
        if (!(h0 > 0.0)) error->all(FLERR, "Fix cellfluid/drying: initial smoothing length h0 = {} must be > 0", h0);
        if (!(d0 > 0.0)) error->all(FLERR, "Fix cellfluid/drying: initial diameter D0 = {} must be > 0", d0);
        iarg += 4;
      } else {
        error->all(FLERR, "Fix cellfluid/drying: unknown h mode {}: expected fixed or adapt", mode);
      }
    } else if (key == "geometry") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying geometry", error);
      const char *id = arg[iarg + 1];
      if (strncmp(id, "c_", 2) == 0) id += 2;
      delete[] geomid;
      geomid = utils::strdup(id);
      iarg += 2;
      if (iarg + 1 < narg && strcmp(arg[iarg], "every") == 0) {
        geom_every = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
        if (geom_every < 1) error->all(FLERR, "Fix cellfluid/drying: geometry every {} must be >= 1", geom_every);
        iarg += 2;
      }
    } else if (key == "ramp") {
      if (iarg + 2 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying ramp X N", error);
      ramp = 1;
      ramp_frac = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      ramp_n = utils::bnumeric(FLERR, arg[iarg + 2], false, lmp);
      if (!(ramp_frac > 0.0)) error->all(FLERR, "Fix cellfluid/drying: ramp mass fraction X = {} must be > 0", ramp_frac);
      if (ramp_n < 1) error->all(FLERR, "Fix cellfluid/drying: ramp length N = {} steps must be >= 1", ramp_n);
      iarg += 3;
    } else if (key == "pt") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying pt v_name", error);
      if (strncmp(arg[iarg + 1], "v_", 2) != 0)
        error->all(FLERR, "Fix cellfluid/drying: pt needs v_name (the pair's P_T as an equal-style variable), got {}",
                   arg[iarg + 1]);
      delete[] ptvarname;
      ptvarname = utils::strdup(arg[iarg + 1] + 2);
      iarg += 2;
    } else if (key == "momentum") {
      keep_momentum = one_of(narg, arg, iarg, "momentum", "free", "keep");
      iarg += 2;
    } else if (key == "shrink") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying shrink", error);
      shrink = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(shrink >= 0.0 && shrink < 1.0))
        error->all(FLERR, "Fix cellfluid/drying: wall contraction shrink = {} must lie in [0, 1)", shrink);
      iarg += 2;
    } else if (key == "cellref") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying cellref", error);
      delete[] cellref_file;
      cellref_file = utils::strdup(arg[iarg + 1]);
      iarg += 2;
    } else if (key == "hguard") {
      if (iarg + 3 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying hguard F H N", error);
      hguard_f = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      hguard_h = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      nevery = utils::inumeric(FLERR, arg[iarg + 3], false, lmp);
      if (!(hguard_f >= 1.0)) error->all(FLERR, "Fix cellfluid/drying: hguard factor F = {} must be >= 1", hguard_f);
      if (!(hguard_h > 0.0)) error->all(FLERR, "Fix cellfluid/drying: hguard bound H = {} must be > 0", hguard_h);
      if (nevery < 1) error->all(FLERR, "Fix cellfluid/drying: hguard every N = {} must be >= 1", nevery);
      iarg += 4;
    } else if (key == "mref") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix cellfluid/drying mref", error);
      mref = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      mref_given = 1;
      if (!(mref > 0.0)) error->all(FLERR, "Fix cellfluid/drying: reference mass mref = {} must be > 0", mref);
      iarg += 2;
    } else {
      error->all(FLERR, "Fix cellfluid/drying: unknown keyword {}", key);
    }
  }
  if ((transfer || hadapt) && !geomid)
    error->all(FLERR, "Fix cellfluid/drying: mass transfer and h adapt need 'geometry ID' of a compute cell/geometry");

  size_cells(1);
  // a tissue's per-cell array is known here already (for f_ID[*] in later commands): the geometry
  // compute, defined before this fix, has one row per cell; init() checks it against the pair
  if (geomid) {
    Compute *gc = modify->get_compute_by_id(geomid);
    if (gc && gc->array_flag) {
      array_flag = 1;
      size_array_rows = gc->size_array_rows;
      size_array_cols = 7;
      extarray = 0;
    }
  }

  vector_flag = 1;
  size_vector = NVALUES;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
  time_integrate = 0;
  dynamic_group_allow = 0;
}

FixCellfluidDrying::~FixCellfluidDrying()
{
  delete[] pivarname;
  delete[] ptvarname;
  delete[] zvarname;
  delete[] geomid;
  delete[] cellref_file;
}

/* ----------------------------------------------------------------------
   index of equal-style variable 'name' for keyword 'what', or an ERROR
------------------------------------------------------------------------- */

int FixCellfluidDrying::equal_variable(const char *name, const char *what)
{
  const int ivar = input->variable->find(name);
  if (ivar < 0) error->all(FLERR, "Fix cellfluid/drying: {} variable {} does not exist", what, name);
  if (!input->variable->equalstyle(ivar))
    error->all(FLERR, "Fix cellfluid/drying: {} variable {} is not equal-style", what, name);
  return ivar;
}

/* ----------------------------------------------------------------------
   the time-dependent settings of a drying path, from their variables at
   this step: Pi (before Eq. 17), and the pair's P_T (Eq. 13) of every
   fluid type (after it, for the next step's pressures)
------------------------------------------------------------------------- */

void FixCellfluidDrying::update_osmotic()
{
  if (pivar < 0) return;
  osmotic = input->variable->compute_equal(pivar);
  if (!std::isfinite(osmotic))
    error->all(FLERR, "Fix cellfluid/drying: osmotic potential Pi = v_{} = {} must be finite", pivarname, osmotic);
}

void FixCellfluidDrying::update_turgor()
{
  if (ptvar < 0) return;
  const double pt = input->variable->compute_equal(ptvar);
  if (!std::isfinite(pt)) error->all(FLERR, "Fix cellfluid/drying: P_T = v_{} = {} must be finite", ptvarname, pt);
  int dim;
  double *ppt = (double *) pair->extract("P_T", dim);
  const double *prho0 = (const double *) pair->extract("rho0", dim);
  for (int t = 1; t <= atom->ntypes; t++)
    if (prho0[t] > 0.0) ppt[t] = pt;
}

int FixCellfluidDrying::setmask()
{
  return INITIAL_INTEGRATE | FINAL_INTEGRATE | (hguard_f > 0.0 ? END_OF_STEP : 0);
}

/* ----------------------------------------------------------------------
   'hguard': the check fix halt would make on a variable, made here so that
   no compute is scheduled by it (fix halt's variable check asks every
   compute that tallies energy or virial for one every N steps, which makes
   the pair styles tally them every N steps)
------------------------------------------------------------------------- */

void FixCellfluidDrying::end_of_step()
{
  if (!(hguard_f > 0.0)) return;
  const double bound = compute_vector(8);
  if (compute_vector(3) * hguard_f >= bound && bound < 0.999999 * hguard_h) {
    hguard_hit = 1;
    timer->force_timeout();
  }
}

void FixCellfluidDrying::post_run()
{
  // a later run of the same input goes on (as fix halt 'error continue')
  if (hguard_hit) timer->reset_timeout();
  hguard_hit = 0;
}

/* ---------------------------------------------------------------------- */

void FixCellfluidDrying::init()
{
  dtv = update->dt;
  dtf = 0.5 * update->dt;

  pair = force->pair_match("sph/cellfluid", 1, 0);
  if (!pair) error->all(FLERR, "Fix cellfluid/drying needs pair_style sph/cellfluid (alone or in hybrid/overlay)");
  int dim;
  pz = (double *) pair->extract("Z", dim);
  ph = (double *) pair->extract("h", dim);
  phmax = (double *) pair->extract("hmax", dim);
  if (!pz || !ph || !phmax) error->all(FLERR, "Fix cellfluid/drying: pair sph/cellfluid does not expose Z and h");

  if (!atom->rmass_flag) error->all(FLERR, "Fix cellfluid/drying needs per-atom masses (fix property/atom rmass)");
  int flag, cols;
  if (atom->find_custom("rho", flag, cols) < 0 || flag != 1 || cols != 0)
    error->all(FLERR, "Fix cellfluid/drying needs the per-atom density vector 'rho' (fix property/atom d_rho)");

  if (geomid) {
    geom = modify->get_compute_by_id(geomid);
    if (!geom) error->all(FLERR, "Fix cellfluid/drying: compute {} does not exist", geomid);
    if (strcmp(geom->style, "cell/geometry") != 0)
      error->all(FLERR, "Fix cellfluid/drying: compute {} is a {}, not a cell/geometry", geomid, geom->style);
  }

  // a tissue: the geometry compute has one row per cell (permolecule yes), and the pair one h
  // and Z per cell; every per-cell quantity below is then indexed by molecule ID - 1
  const int pair_cells = *(int *) pair->extract("permolecule", dim);
  const int geom_cells = geom ? geom->array_flag : 0;
  if (geom && geom_cells != pair_cells)
    error->all(FLERR, "Fix cellfluid/drying: compute {} {} one row per cell but pair sph/cellfluid has permolecule {}: "
               "both or neither (a tissue needs 'permolecule yes' in both)", geomid,
               geom_cells ? "has" : "does not have", pair_cells ? "yes" : "no");
  const int nc = pair_cells ? *(int *) pair->extract("nmol", dim) : 1;
  if (geom_cells && geom->size_array_rows != nc)
    error->all(FLERR, "Fix cellfluid/drying: compute {} has {} cells and pair sph/cellfluid {}: every molecule ID "
               "must be a cell with wall atoms", geomid, geom->size_array_rows, nc);
  if (cells != pair_cells || ncell != nc) {
    if (restored && (cells != pair_cells || ncell != nc))
      error->all(FLERR, "Fix cellfluid/drying: the restart file holds {} cell(s), the run has {}", ncell, nc);
    cells = pair_cells;
    size_cells(nc);
  }
  if (cells) {
    phmol = (double *) pair->extract("hmol", dim);
    pzmol = (double *) pair->extract("Zmol", dim);
  }
  if (cellref_file) read_cellref();
  // a tissue's per-cell values: f_ID[m][k], row = molecule ID (docs/styles/fix_cellfluid_drying.md)
  array_flag = cells;
  size_array_rows = cells ? ncell : 0;
  size_array_cols = 7;
  extarray = 0;

  bond_hs = nullptr;
  bond_hsmol = nullptr;
  wallsums = nullptr;
  if (zmode == ZWALL) {
    Bond *wallbond = force->bond_match("cellwall/neohookean");
    if (!wallbond)
      error->all(FLERR, "Fix cellfluid/drying z wall needs a bond style that provides 'height_stretch' "
                 "(bond_style cellwall/neohookean, alone or in hybrid); use 'z fixed' for a fluid alone");
    // its sums wait for this fix's reduction (one collective a step fewer); final_integrate
    // reduces them before it reads the height stretch
    wallsums = dynamic_cast<BondCellwallNeohookean *>(wallbond);
    if (wallsums) wallsums->defer_sums(1);
    if (cells) {
      bond_hsmol = (double *) wallbond->extract("height_stretch_mol", dim);
      const int *bn = (const int *) wallbond->extract("nmol", dim);
      if (!bond_hsmol || !bn || *bn != ncell)
        error->all(FLERR, "Fix cellfluid/drying z wall in a tissue needs bond_style cellwall/neohookean permolecule yes "
                   "(one height stretch per cell)");
    } else {
      bond_hs = (double *) wallbond->extract("height_stretch", dim);
      if (!bond_hs || dim != 0)
        error->all(FLERR, "Fix cellfluid/drying z wall: bond style {} does not provide 'height_stretch' "
                   "(needs cellwall/neohookean)", force->bond_style);
    }
  }
  prest = nullptr;
  if (shrink > 0.0) {
    Bond *wallbond = force->bond_match("cellwall/neohookean");
    if (!wallbond)
      error->all(FLERR, "Fix cellfluid/drying shrink needs bond_style cellwall/neohookean (alone or in hybrid): "
                 "it contracts that style's elements");
    int *on = (int *) wallbond->extract("rest_scale_on", dim);
    prest = (double *) wallbond->extract("rest_scale", dim);
    const int *bn = (const int *) wallbond->extract("nmol", dim);
    if (cells && (!bn || *bn != ncell))
      error->all(FLERR, "Fix cellfluid/drying shrink in a tissue needs bond_style cellwall/neohookean permolecule yes "
                 "(one contraction per cell)");
    if (!on || !prest) error->all(FLERR, "Fix cellfluid/drying shrink: bond style gives no rest_scale");
    *on = 1;
  }
  if (zmode == ZVARIABLE) zvar = equal_variable(zvarname, "z");
  if (pivarname) pivar = equal_variable(pivarname, "transfer Pi");
  if (ptvarname) ptvar = equal_variable(ptvarname, "pt");

  if (restored) {
    push_state();
    restored = 0;
  } else if (cells) {
    for (int c = 0; c < ncell; c++) {
      zc[c] = pzmol[c + 1];
      hc[c] = phmol[c + 1];
    }
  } else {
    zc[0] = *pz;
    hc[0] = *ph;
  }
  const double hbig = *std::max_element(hc.begin(), hc.end());
  if (hbig > *phmax)
    error->all(FLERR, "Fix cellfluid/drying: smoothing length h = {} exceeds the pair's hmax = {} (its neighbour "
               "bound: hmax, or with hfollow F, F times the h of the run's start)", hbig, *phmax);
}

int FixCellfluidDrying::cell_of(int i) const
{
  return cells ? (int) atom->molecule[i] - 1 : 0;
}

/* ----------------------------------------------------------------------
   'cellref FILE': each cell's own D0 (of h = h0 D/D0) and reference mass
   M0 (of X/X0, the ramp's target and the wall contraction), for cells that
   differ (a disordered tissue); lines "molecule-ID D0(m) M0(kg)", '#'
   comments; read by rank 0 at every init, so a resumed run reads it again
------------------------------------------------------------------------- */

void FixCellfluidDrying::read_cellref()
{
  if (!cells)
    error->all(FLERR, "Fix cellfluid/drying cellref {}: per-cell references need a tissue (permolecule yes)",
               cellref_file);
  std::vector<double> buf((size_t) 2 * ncell, 0.0);
  std::string problem;
  if (comm->me == 0) {
    FILE *fp = fopen(cellref_file, "r");
    if (!fp) {
      problem = fmt::format("cannot open it: {}", utils::getsyserror());
    } else {
      std::vector<int> seen(ncell, 0);
      char line[512];
      int lineno = 0;
      while (problem.empty() && fgets(line, sizeof(line), fp)) {
        lineno++;
        auto words = utils::split_words(utils::trim_comment(line));
        if (words.empty()) continue;
        if (words.size() != 3) {
          problem = fmt::format("line {}: expected 'molecule-ID D0 M0', got '{}'", lineno, utils::trim(line));
          break;
        }
        const int m = utils::is_integer(words[0]) ? std::stoi(words[0]) : 0;
        const double dv = utils::is_double(words[1]) ? std::stod(words[1]) : -1.0;
        const double mv = utils::is_double(words[2]) ? std::stod(words[2]) : -1.0;
        if (m < 1 || m > ncell) problem = fmt::format("line {}: molecule ID {} is not a cell 1..{}", lineno, words[0], ncell);
        else if (seen[m - 1]) problem = fmt::format("line {}: cell {} given twice", lineno, m);
        else if (!(dv > 0.0) || !(mv > 0.0))
          problem = fmt::format("line {}: D0 = {} m and M0 = {} kg of cell {} must be > 0", lineno, words[1], words[2], m);
        else {
          seen[m - 1] = 1;
          buf[2 * (m - 1)] = dv;
          buf[2 * (m - 1) + 1] = mv;
        }
      }
      fclose(fp);
      for (int c = 0; problem.empty() && c < ncell; c++)
        if (!seen[c]) problem = fmt::format("cell {} has no line", c + 1);
    }
  }
  int bad = problem.empty() ? 0 : 1;
  MPI_Bcast(&bad, 1, MPI_INT, 0, world);
  if (bad) error->all(FLERR, "Fix cellfluid/drying cellref {}: {}", cellref_file, problem);
  MPI_Bcast(buf.data(), 2 * ncell, MPI_DOUBLE, 0, world);
  for (int c = 0; c < ncell; c++) {
    d0c[c] = buf[2 * c];
    mrefc[c] = buf[2 * c + 1];
  }
}

/* ----------------------------------------------------------------------
   per-cell state: one entry for a single cell, one per molecule ID in a
   tissue ('permolecule yes'); new cells take the pair's h and Z
------------------------------------------------------------------------- */

void FixCellfluidDrying::size_cells(int nc)
{
  ncell = nc;
  zc.assign(nc, 0.0);
  hc.assign(nc, 0.0);
  mrefc.assign(nc, mref_given ? mref : 0.0);
  d0c.assign(nc, d0);
  areac.assign(nc, 0.0);
  rampm0c.assign(nc, 0.0);
  nfc.assign(nc, 0.0);
  geo.assign((size_t) 3 * nc, 0.0);
  ramp_start = -1;
}

/* ----------------------------------------------------------------------
   the state into the pair: Z and h of the one cell, or every cell's and
   the largest h (the pair's bound checks and neighbour cut-off use it)
------------------------------------------------------------------------- */

void FixCellfluidDrying::push_state()
{
  if (cells) {
    for (int c = 0; c < ncell; c++) {
      pzmol[c + 1] = zc[c];
      phmol[c + 1] = hc[c];
    }
    *pz = zc[0];
    *ph = *std::max_element(hc.begin(), hc.end());
  } else {
    *pz = zc[0];
    *ph = hc[0];
  }
}

/* ---------------------------------------------------------------------- */

void FixCellfluidDrying::setup(int)
{
  // every atom of the group must be a fluid type of the pair
  double *rho0 = nullptr;
  int dim;
  rho0 = (double *) pair->extract("rho0", dim);
  int bad = 0;
  for (int i = 0; i < atom->nlocal; i++)
    if ((atom->mask[i] & groupbit) && !(rho0[atom->type[i]] > 0.0)) bad = atom->type[i];
  int badall = 0;
  MPI_Allreduce(&bad, &badall, 1, MPI_INT, MPI_MAX, world);
  if (badall)
    error->all(FLERR, "Fix cellfluid/drying: group {} holds atoms of type {}, which is not a fluid type of pair sph/cellfluid",
               group->names[igroup], badall);

  // fluid atoms and mass of every cell
  std::vector<double> loc((size_t) 2 * ncell, 0.0), all((size_t) 2 * ncell, 0.0);
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) {
      const int c = cell_of(i);
      loc[2 * c] += 1.0;
      loc[2 * c + 1] += atom->rmass[i];
    }
  MPI_Allreduce(loc.data(), all.data(), 2 * ncell, MPI_DOUBLE, MPI_SUM, world);
  for (int c = 0; c < ncell; c++) {
    nfc[c] = all[2 * c];
    if (nfc[c] <= 0.0) {
      if (cells)
        error->all(FLERR, "Fix cellfluid/drying: cell {} (molecule ID) has no atoms of group {}", c + 1, group->names[igroup]);
      error->all(FLERR, "Fix cellfluid/drying: group {} has no atoms", group->names[igroup]);
    }
  }
  // (one cell: the group's mass as group->mass() sums it, the same bits as before the cells)
  if (!cells) all[1] = group->mass(igroup);
  for (int c = 0; c < ncell; c++)
    if (!(mrefc[c] > 0.0)) mrefc[c] = all[2 * c + 1];
  if (ramp && ramp_start < 0) {    // a restarted ramp keeps its start
    ramp_start = update->ntimestep;
    for (int c = 0; c < ncell; c++) rampm0c[c] = all[2 * c + 1];
  }
  cache_step = -1;
  geom_last = -1;    // every run evaluates the geometry at its first step
  if (prest) update_shrink();
  update_osmotic();
  update_turgor();
}

/* ---------------------------------------------------------------------- */

double *FixCellfluidDrying::rho_vector()
{
  int flag, cols;
  return atom->dvector[atom->find_custom("rho", flag, cols)];
}

void FixCellfluidDrying::update_geometry()
{
  const bigint now = update->ntimestep;
  if (geom_last < 0 || now - geom_last >= geom_every) {
    if (cells) {
      if (geom->invoked_array != now) geom->compute_array();
      for (int c = 0; c < ncell; c++)
        for (int k = 0; k < 3; k++) geo[3 * c + k] = geom->array[c][k];
    } else {
      if (geom->invoked_vector != now) geom->compute_vector();
      for (int k = 0; k < 3; k++) geo[k] = geom->vector[k];
    }
    geom_last = now;
  }
}

/* ----------------------------------------------------------------------
   first half of the continuity term, with the rate of the last force call
------------------------------------------------------------------------- */

void FixCellfluidDrying::initial_integrate(int)
{
  int dim;
  const double *drho = (const double *) pair->extract("drho", dim);
  double *rho = rho_vector();
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) rho[i] += dtf * drho[i];
}

/* ----------------------------------------------------------------------
   second half of the continuity term; then mass transfer (Eq. 17) with
   this step's P_i, the height term for the new Z, and h of Eq. 12
------------------------------------------------------------------------- */

void FixCellfluidDrying::final_integrate()
{
  int dim;
  const double *drho = (const double *) pair->extract("drho", dim);
  double *rho = rho_vector();
  double *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  double **v = atom->v;
  const bool keep = keep_momentum && (transfer || ramp);
  // one cell with 'momentum keep': the fluid's momentum before the masses change is summed in the
  // same pass (the same sums in the same order: the geometry below reads neither rho, m nor v)
  if (keep && !cells) {
    cbuf.assign((size_t) 3 * ncell, 0.0);
    double px = 0.0, py = 0.0;    // in registers: a sum through memory waits on its own store
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) {
        rho[i] += dtf * drho[i];
        px -= rmass[i] * v[i][0];
        py -= rmass[i] * v[i][1];
      }
    cbuf[0] = px;
    cbuf[1] = py;
  } else {
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) rho[i] += dtf * drho[i];
  }

  // area, perimeter and diameter of every cell (geo[3c + 0, 1, 2])
  if (transfer || hadapt) update_geometry();

  // momentum keep: each cell's fluid momentum before the masses change (one cell: summed above)
  if (keep && cells) {
    cbuf.assign((size_t) 3 * ncell, 0.0);
    {
      // a tissue keeps each cell's atoms side by side: the sums stay in registers along a run of one
      // cell's atoms, taken from and put back to cbuf where the cell changes (the same operations)
      int cur = -1;
      double px = 0.0, py = 0.0;
      for (int i = 0; i < nlocal; i++)
        if (mask[i] & groupbit) {
          const int c = cell_of(i);
          if (c != cur) {
            if (cur >= 0) cbuf[3 * cur] = px, cbuf[3 * cur + 1] = py;
            cur = c;
            px = cbuf[3 * c];
            py = cbuf[3 * c + 1];
          }
          px -= rmass[i] * v[i][0];
          py -= rmass[i] * v[i][1];
        }
      if (cur >= 0) cbuf[3 * cur] = px, cbuf[3 * cur + 1] = py;
    }
  }

  dm_local = 0.0;
  update_osmotic();    // Pi of this step
  if (transfer) {
    coefc.resize(ncell);
    for (int c = 0; c < ncell; c++) {
      areac[c] = geo[3 * c + 1] * zc[c] + 2.0 * geo[3 * c];
      coefc[c] = -dtv * areac[c] * lp / nfc[c];
    }
    int dimp;
    const double *prho0 = (const double *) pair->extract("rho0", dimp);
    const double *pbulk = (const double *) pair->extract("K", dimp);
    const double *ppt = (const double *) pair->extract("P_T", dimp);
    const int *type = atom->type;
    const double *press = (const double *) pair->extract("pressure", dimp);
    // share mass: the particles' Eq. 17 rates summed per cell, then given out in proportion to the
    // masses; each particle's own rate would lock the continuity's local errors into the masses
    if (share_mass) {
      std::vector<double> &loc = red_loc, &all = red_all;
      loc.assign((size_t) 2 * ncell, 0.0);
      all.resize((size_t) 2 * ncell);
      for (int i = 0; i < nlocal; i++) {
        if (!(mask[i] & groupbit)) continue;
        const int c = cell_of(i);
        loc[2 * c] += particle_transfer(i, coefc[c], rho, rmass, press, prho0, pbulk, ppt, type);
        loc[2 * c + 1] += rmass[i];
      }
      MPI_Allreduce(loc.data(), all.data(), 2 * ncell, MPI_DOUBLE, MPI_SUM, world);
      sharec.resize(ncell);
      for (int c = 0; c < ncell; c++) sharec[c] = all[2 * c] / all[2 * c + 1];
    }
    double dmsum = dm_local;    // summed in a register, in the same order
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      const int c = cell_of(i);
      const double dm = share_mass ? sharec[c] * rmass[i]
                                   : particle_transfer(i, coefc[c], rho, rmass, press, prho0, pbulk, ppt, type);
      const double mnew = rmass[i] + dm;
      if (!(mnew > 0.0))
        error->one(FLERR, "Fix cellfluid/drying: mass transfer empties fluid atom {} (mass {} kg, "
                   "change {} kg in one step); L_p = {} is too large for this time step and this "
                   "particle's volume (keyword implicit cannot empty one)",
                   atom->tag[i], rmass[i], dm, lp);
      rho[i] *= mnew / rmass[i];
      rmass[i] = mnew;
      dmsum += dm;
    }
    dm_local = dmsum;
  }

  if (ramp) apply_ramp(rho, rmass);

  // Eq. 17 at fixed velocities changes the momentum by sum dm_i v_i: while the start-up moves
  // the fluid fast that gives the whole cell a drift (0.08 m/s at dt = 2e-9 s, which carries it
  // out of the box).  With 'momentum keep' that change is taken back by one velocity shift of
  // each cell's fluid: the mass crossing the wall carries no net momentum.
  if (keep) {
    if (!cells) {
      double px = cbuf[0], py = cbuf[1], m = cbuf[2];
      for (int i = 0; i < nlocal; i++)
        if (mask[i] & groupbit) {
          px += rmass[i] * v[i][0];
          py += rmass[i] * v[i][1];
          m += rmass[i];
        }
      cbuf[0] = px;
      cbuf[1] = py;
      cbuf[2] = m;
    } else {
      int cur = -1;    // in registers along each run of one cell's atoms, as above
      double px = 0.0, py = 0.0, m = 0.0;
      for (int i = 0; i < nlocal; i++)
        if (mask[i] & groupbit) {
          const int c = cell_of(i);
          if (c != cur) {
            if (cur >= 0) cbuf[3 * cur] = px, cbuf[3 * cur + 1] = py, cbuf[3 * cur + 2] = m;
            cur = c;
            px = cbuf[3 * c];
            py = cbuf[3 * c + 1];
            m = cbuf[3 * c + 2];
          }
          px += rmass[i] * v[i][0];
          py += rmass[i] * v[i][1];
          m += rmass[i];
        }
      if (cur >= 0) cbuf[3 * cur] = px, cbuf[3 * cur + 1] = py, cbuf[3 * cur + 2] = m;
    }
    // the wall's sums ride along: the same sums, one collective fewer
    const int nw = (wallsums && wallsums->sums_pending()) ? wallsums->sums_count() : 0;
    const int nc = 3 * ncell;
    cbuf.resize((size_t) nc + nw);
    if (nw) wallsums->pack_sums(cbuf.data() + nc);
    std::vector<double> &all = red_all;
    all.resize((size_t) nc + nw);
    MPI_Allreduce(cbuf.data(), all.data(), nc + nw, MPI_DOUBLE, MPI_SUM, world);
    if (nw) wallsums->unpack_sums(all.data() + nc);
    // each cell's shift once (the same quotients), not once per atom
    for (int c = 0; c < ncell; c++)
      if (all[3 * c + 2] > 0.0) {
        all[3 * c] /= all[3 * c + 2];
        all[3 * c + 1] /= all[3 * c + 2];
      } else
        all[3 * c] = all[3 * c + 1] = 0.0;
    if (!cells) {
      // one cell: with a changing Z the shift waits for the density's pass below (one pass, not two)
      shift_pending = (zmode != ZFIXED);
      shift_x = all[0];
      shift_y = all[1];
      if (!shift_pending)
        for (int i = 0; i < nlocal; i++)
          if (mask[i] & groupbit) {
            v[i][0] -= shift_x;
            v[i][1] -= shift_y;
          }
    } else
      for (int i = 0; i < nlocal; i++)
        if (mask[i] & groupbit) {
          const int c = cell_of(i);
          v[i][0] -= all[3 * c];
          v[i][1] -= all[3 * c + 1];
        }
  }

  if (zmode != ZFIXED) {
    if (wallsums) wallsums->reduce_sums();    // nothing to do once they rode along above
    const double zv = (zmode == ZVARIABLE) ? input->variable->compute_equal(zvar) : 0.0;
    ratioc.resize(ncell);
    for (int c = 0; c < ncell; c++) {
      const double znew = (zmode == ZWALL) ? zref * (cells ? bond_hsmol[c + 1] : *bond_hs) : zv;
      if (!(znew > 0.0)) {
        if (cells) error->all(FLERR, "Fix cellfluid/drying: new height Z = {} of cell {} must be > 0", znew, c + 1);
        error->all(FLERR, "Fix cellfluid/drying: new cell height Z = {} must be > 0", znew);
      }
      // a taller cell at fixed area and mass has a lower density
      ratioc[c] = zc[c] / znew;
      zc[c] = znew;
    }
    if (shift_pending) {
      const double r = ratioc[0];
      for (int i = 0; i < nlocal; i++)
        if (mask[i] & groupbit) {
          v[i][0] -= shift_x;
          v[i][1] -= shift_y;
          rho[i] *= r;
        }
    } else {
      for (int i = 0; i < nlocal; i++)
        if (mask[i] & groupbit) rho[i] *= ratioc[cell_of(i)];
    }
    shift_pending = false;
  }

  if (hadapt)
    for (int c = 0; c < ncell; c++) {
      hc[c] = h0 * geo[3 * c + 2] / d0c[c];
      if (hc[c] > *phmax)
        error->all(FLERR, "Fix cellfluid/drying: smoothing length h = h0 D/D0 = {} exceeds the pair's hmax = {} "
                   "(D = {}{}; its neighbour bound: hmax, or with hfollow F, F times the h of the run's start); raise "
                   "hmax or hfollow in pair_style sph/cellfluid (the cellsph decks: -var hmaxratio R for hmax = R h0, "
                   "or a larger -var hmaxmargin)", hc[c], *phmax, geo[3 * c + 2],
                   cells ? fmt::format(" of cell {}", c + 1) : std::string());
    }
  if (zmode != ZFIXED || hadapt) push_state();
  // the walls' rest length of the next step follows this step's moisture
  if (prest) update_shrink();
  // the pair's P_T of the next step's pressures
  update_turgor();
}

/* ----------------------------------------------------------------------
   wall contraction ('shrink c'): each cell's wall elements rest at
   s L0 with s = 1 - c (1 - min(1, X/X0)), X/X0 = the cell's fluid mass /
   its mref: free shrinkage c from fresh to bone dry, linear in between,
   none above the fresh moisture.  One MPI_Allreduce of the cells' masses.
------------------------------------------------------------------------- */

void FixCellfluidDrying::update_shrink()
{
  std::vector<double> &loc = red_loc, &mass = red_all;
  loc.assign(ncell, 0.0);
  mass.resize(ncell);
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) loc[cell_of(i)] += atom->rmass[i];
  MPI_Allreduce(loc.data(), mass.data(), ncell, MPI_DOUBLE, MPI_SUM, world);
  for (int c = 0; c < ncell; c++) {
    const double x = (mrefc[c] > 0.0) ? std::min(1.0, mass[c] / mrefc[c]) : 1.0;
    prest[cells ? c + 1 : 0] = 1.0 - shrink * (1.0 - x);
  }
}

/* ----------------------------------------------------------------------
   backward Euler of Eq. 17 for one particle at fixed volume: the mass ratio
   s = m_new/m solves s = 1 + a s (P(rho s) + Pi), a = -dt A_c L_p / n_f * rho/m,
   with the density following the mass (Eq. 14's mass term) and P the EOS of
   Eq. 13.  The explicit step is its first Newton iterate from s = 1; the
   implicit one cannot overshoot the relaxation to P = -Pi, whatever L_p.
------------------------------------------------------------------------- */

double FixCellfluidDrying::implicit_ratio(double a, double rho, double rho0, double bulk, double pturgor) const
{
  double s = 1.0;
  for (int it = 0; it < 50; it++) {
    double q7;    // (rho s / rho0)^7
    const double p = Cellsph::tait_pressure(rho * s, rho0, bulk, pturgor, &q7) + osmotic;
    const double g = s - 1.0 - a * s * p;
    const double dg = 1.0 - a * p - 7.0 * a * bulk * q7;
    double snew = s - g / dg;
    if (!(snew > 0.5 * s)) snew = 0.5 * s;    // keep the mass positive on a wild first step
    if (std::fabs(snew - s) <= 1e-15 * s) return snew;
    s = snew;
  }
  return s;
}

/* ----------------------------------------------------------------------
   mass ramp: scale every fluid mass (and, by the mass term of Eq. 14, its
   density) so that the total follows the ramp; after the ramp it holds the
   target, so mass transfer (if on) cannot drift it.  One Allreduce a step.
------------------------------------------------------------------------- */

void FixCellfluidDrying::apply_ramp(double *rho, double *rmass)
{
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double s = std::min(1.0, (double) (update->ntimestep - ramp_start) / (double) ramp_n);
  std::vector<double> &loc = red_loc, &total = red_all;
  loc.assign(ncell, 0.0);
  total.resize(ncell);
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) loc[cell_of(i)] += rmass[i];
  MPI_Allreduce(loc.data(), total.data(), ncell, MPI_DOUBLE, MPI_SUM, world);
  // to X mref when mref is given (a cell that starts from another state's mass still ends on X M0),
  // else to X times the start mass; every cell its own
  scalec.resize(ncell);
  for (int c = 0; c < ncell; c++) {
    const double target = (mref_given || cellref_file) ? rampm0c[c] + s * (ramp_frac * mrefc[c] - rampm0c[c])
                                     : rampm0c[c] * (1.0 + s * (ramp_frac - 1.0));
    scalec[c] = target / total[c];
  }
  double dm = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double scale = scalec[cell_of(i)];
    dm += rmass[i] * (scale - 1.0);
    rmass[i] *= scale;
    rho[i] *= scale;
  }
  dm_local += dm;
}

/* ----------------------------------------------------------------------
   1 fluid mass (kg), 2 X/X0, 3 Z (m), 4 h (m), 5 dM/dt (kg/s),
   6 mean pressure (Pa), 7 A_c (m^2), 8 the ramp's start mass (kg)
------------------------------------------------------------------------- */

double FixCellfluidDrying::compute_vector(int n)
{
  if (cache_step != update->ntimestep) {
    const int *mask = atom->mask;
    const double *rmass = atom->rmass;
    int dim;
    // (no pair before the first run's init: a variable may ask for the ramp's start mass from a restart)
    const double *press = pair ? (const double *) pair->extract("pressure", dim) : nullptr;
    double loc[4] = {0.0, 0.0, dm_local, 0.0}, all[4];
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      loc[0] += rmass[i];
      if (press) loc[1] += press[i];
      loc[3] += 1.0;
    }
    MPI_Allreduce(loc, all, 4, MPI_DOUBLE, MPI_SUM, world);
    // a tissue: totals of masses and areas, the mean Z, the largest h
    double mr = 0.0, ac = 0.0, m0 = 0.0, zm = 0.0;
    for (int c = 0; c < ncell; c++) {
      mr += mrefc[c];
      ac += areac[c];
      m0 += rampm0c[c];
      zm += zc[c];
    }
    cache[0] = all[0];
    cache[1] = (mr > 0.0) ? all[0] / mr : 0.0;
    cache[2] = cells ? zm / ncell : zc[0];
    cache[3] = *std::max_element(hc.begin(), hc.end());
    cache[4] = all[2] / dtv;
    cache[5] = (all[3] > 0.0) ? all[1] / all[3] : 0.0;
    cache[6] = ac;
    cache[7] = m0;
    cache[8] = phmax ? *phmax : 0.0;
    cache[9] = ncell;
    cache_step = update->ntimestep;
  }
  return cache[n];
}

/* ----------------------------------------------------------------------
   a tissue, row = molecule ID: 1 fluid mass (kg), 2 X/X0, 3 Z (m), 4 h (m),
   5 A_c (m^2), 6 fluid atoms, 7 the reference area pi D0^2 / 4 (m^2, D0 of
   Eq. 12: h adapt's, or the cell's own from cellref)
------------------------------------------------------------------------- */

double FixCellfluidDrying::compute_array(int i, int j)
{
  if (acache_step != update->ntimestep) {
    std::vector<double> loc(ncell, 0.0);
    cmass.assign(ncell, 0.0);
    for (int k = 0; k < atom->nlocal; k++)
      if (atom->mask[k] & groupbit) loc[cell_of(k)] += atom->rmass[k];
    MPI_Allreduce(loc.data(), cmass.data(), ncell, MPI_DOUBLE, MPI_SUM, world);
    acache_step = update->ntimestep;
  }
  if (i < 0 || i >= ncell) return 0.0;
  switch (j) {
    case 0: return cmass[i];
    case 1: return (mrefc[i] > 0.0) ? cmass[i] / mrefc[i] : 0.0;
    case 2: return zc[i];
    case 3: return hc[i];
    case 4: return areac[i];
    case 5: return nfc[i];
    case 6: return 0.25 * M_PI * d0c[i] * d0c[i];
  }
  return 0.0;
}

/* ---------------------------------------------------------------------- */

void FixCellfluidDrying::write_restart(FILE *fp)
{
  // one cell: {Z, h, mref, A_c, ramp start, ramp start mass}; a tissue: {-ncell, ramp start}, then
  // {Z, h, mref, A_c, ramp start mass} of every cell
  std::vector<double> list;
  if (!cells) {
    list = {zc[0], hc[0], mrefc[0], areac[0], (double) ramp_start, rampm0c[0]};
  } else {
    list = {-(double) ncell, (double) ramp_start};
    for (int c = 0; c < ncell; c++) list.insert(list.end(), {zc[c], hc[c], mrefc[c], areac[c], rampm0c[c]});
  }
  const int size = (int) (list.size() * sizeof(double));
  if (comm->me == 0) {
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list.data(), sizeof(double), list.size(), fp);
  }
}

void FixCellfluidDrying::restart(char *buf)
{
  const double *list = (const double *) buf;
  if (list[0] >= 0.0) {
    cells = 0;
    size_cells(1);
    zc[0] = list[0];
    hc[0] = list[1];
    if (!mref_given) mrefc[0] = list[2];    // an explicit mref keyword (or cellref file, at init) wins
    areac[0] = list[3];
    ramp_start = (bigint) list[4];
    rampm0c[0] = list[5];
  } else {
    cells = 1;
    size_cells((int) -list[0]);
    ramp_start = (bigint) list[1];
    for (int c = 0; c < ncell; c++) {
      const double *e = list + 2 + 5 * c;
      zc[c] = e[0];
      hc[c] = e[1];
      if (!mref_given) mrefc[c] = e[2];
      areac[c] = e[3];
      rampm0c[c] = e[4];
    }
  }
  restored = 1;
}

/* ----------------------------------------------------------------------
   "hrestored" (dim 0, m): the h a restart file gave this fix, until the
   fix's init hands it to the pair (nullptr otherwise); pair sph/cellfluid
   'hfollow' sets a resumed run's neighbour bound from it
------------------------------------------------------------------------- */

void *FixCellfluidDrying::extract(const char *name, int &dim)
{
  dim = 0;
  if (strcmp(name, "hrestored") == 0) {
    if (!restored) return nullptr;
    hrestored = *std::max_element(hc.begin(), hc.end());
    return (void *) &hrestored;
  }
  return nullptr;
}
