/* ----------------------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   pair sph/cellfluid: the cell fluid of Karunasena et al. (2014).
     W(r,h)  = 15/(7 pi h^2) (2/3 - 9/8 S^2 + 19/24 S^3 - 5/32 S^4), S = r/h <= 2   (Eq. 11)
     F^p_i   = -m_i sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2) (1/Z) grad_i W_ij          (Eq. 9)
     F^v_i   =  m_i sum_j m_j (mu_i + mu_j) v_ij / (rho_i rho_j) (1/Z) (1/r) dW/dr   (Eq. 10)
     P_i     =  P_T + K ((rho_i/rho0)^7 - 1)   (cellsph_eos.h)                       (Eq. 13)
     drho_i  = (1/Z) sum_j m_j v_ij . grad_i W_ij                                    (Eq. 14-15)
   With 'moment yes' every kernel gradient is divided by the mean lattice
   moment M of the particles with full support (see compute()).
   Masses are 3-D masses (atom->rmass), rho the 3-D density (custom vector
   'rho').  Pressures are computed once per atom and step, rho and rmass are
   forwarded to ghosts every step, the rate is reverse-communicated.
------------------------------------------------------------------------- */

#include "pair_sph_cellfluid.h"

#include "atom.h"
#include "cellsph_eos.h"
#include "cellsph_neigh.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "fix.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

static constexpr double KERNEL_NORM = 15.0 / (7.0 * M_PI);    // 2-D quartic, Eq. 11
// A particle whose moment M_i is below this lacks part of its support (the
// layer next to the wall, M_i = 0.6-0.78 in the relaxed cells); full-support
// particles have M_i >= 0.9, so the value only has to lie in that gap.
static constexpr double MOMENT_FULL = 0.85;
// fixed-point scale of the moment sum: an integer sum is the same on any
// number of ranks, so 1 and 2 ranks stay bit-identical
static constexpr double MOMENT_SCALE = 1099511627776.0;    // 2^40

/* ---------------------------------------------------------------------- */

PairSPHCellfluid::PairSPHCellfluid(LAMMPS *lmp) : Pair(lmp)
{
  restartinfo = 1;
  single_enable = 0;
  writedata = 1;
  comm_forward = 2;    // rho, rmass
  comm_reverse = 1;    // drho
  h = Z = hmax = hcut = hfollow = 0.0;
  hmax_set = 0;
  rho0 = bulk = pturgor = visc = nullptr;
  press = drho = nullptr;
  pk = acc = nullptr;
  mom = nullptr;
  nmax = 0;
  moment_flag = 0;
  moment_every = 1;
  moment_now = 0;
  moment_mean = 0.0;
  moment_factor = 1.0;
  nextra = 2;
  pvector = new double[nextra];
  pvector[0] = 0.0;
  pvector[1] = 1.0;
  rho_index = press_index = -1;
  dt_warned = 0.0;
  permol = 0;
  nmol = 0;
  sorted_build = -1;
  mol_clean = 0;
  hmol = zmol = nullptr;
  cellc = nullptr;
}

PairSPHCellfluid::~PairSPHCellfluid()
{
  memory->destroy(press);
  memory->destroy(drho);
  memory->destroy(pk);
  memory->destroy(acc);
  memory->destroy(mom);
  memory->destroy(hmol);
  memory->destroy(zmol);
  memory->destroy(cellc);
  delete[] pvector;
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(rho0);
    memory->destroy(bulk);
    memory->destroy(pturgor);
    memory->destroy(visc);
  }
}

/* ---------------------------------------------------------------------- */

void PairSPHCellfluid::grow_peratom()
{
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(press);
    memory->destroy(drho);
    memory->create(press, nmax, "sph/cellfluid:press");
    memory->create(drho, nmax, "sph/cellfluid:drho");
    memory->destroy(pk);
    memory->destroy(acc);
    memory->create(pk, (bigint) 8 * nmax, "sph/cellfluid:pk");
    memory->create(acc, (bigint) 4 * nmax, "sph/cellfluid:acc");
    if (moment_flag) {
      memory->destroy(mom);
      memory->create(mom, nmax, "sph/cellfluid:mom");
    }
  }
}

/* ---------------------------------------------------------------------- */

void PairSPHCellfluid::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  // with 'permolecule yes' h is the largest of the cells' smoothing lengths (set by the fix)
  if (h > hcut) {
    if (hcut < hmax)
      error->all(FLERR,
                 "Pair sph/cellfluid: smoothing length h = {} exceeds this run's neighbour bound {} "
                 "(hfollow {} x the h at the run's start); the support 2h must stay within the "
                 "neighbour cut-off: raise hfollow or run shorter runs", h, hcut, hfollow);
    error->all(FLERR,
               "Pair sph/cellfluid: smoothing length h = {} exceeds hmax = {}; the support 2h "
               "must stay within the neighbour cut-off 2*hmax: raise hmax in pair_style",
               h, hmax);
  }

  if (moment_flag && !mom) nmax = 0;    // 'moment yes' set after the arrays were sized
  grow_peratom();
  if (neighbor->ncalls != sorted_build) sort_neighbours();
  // 'momentevery N': the mean moment on multiples of N and at every run's set-up (so a run resumed
  // from a restart file, which starts a run, takes it where the whole run did); held in between,
  // when the loop scales its forces and rate by the held factor instead.  The schedule is the
  // step's, the same on any number of ranks
  moment_now = moment_flag && (update->setupflag || moment_mean == 0.0 || update->ntimestep % moment_every == 0);
  // the pair loop specialised on what varies by run or step, not by pair
  if (permol && mol_clean) {    // CELLS = 2: every listed pair within one molecule
    if (evflag) moment_now ? eval<2, 1, 1>() : eval<2, 1, 0>();
    else moment_now ? eval<2, 0, 1>() : eval<2, 0, 0>();
  } else if (permol) {
    if (evflag) moment_now ? eval<1, 1, 1>() : eval<1, 1, 0>();
    else moment_now ? eval<1, 0, 1>() : eval<1, 0, 0>();
  } else {
    if (evflag) moment_now ? eval<0, 1, 1>() : eval<0, 1, 0>();
    else moment_now ? eval<0, 0, 1>() : eval<0, 0, 0>();
  }

  // optional per-atom output: 'fix ... property/atom d_pressure'
  if (press_index >= 0) {
    double *pout = atom->dvector[press_index];
    for (int ii = 0; ii < list->inum; ii++) pout[list->ilist[ii]] = press[list->ilist[ii]];
  }

  if (vflag_fdotr) virial_fdotr_compute();
}

/* ----------------------------------------------------------------------
   once per neighbour build: each atom's neighbours in order of distance
   (pairs of two molecules last, as they never interact), so that the pair
   loop's support test is true for a run of neighbours and false after it.
   In list order its outcome is a random pattern that the branch predictor
   learns only in a small system that repeats it every step (one cell of a
   few hundred atoms); in a tissue it missed about one pair in three.
   A permutation of each atom's list, harmless to any other reader of it.
   'permolecule yes': the same pass notes whether the list holds any pair of
   two molecules (mol_clean; the decks exclude the fluid's pairs of two cells
   from the list, so the pair loop can skip its per-pair molecule test:
   about 6 % of a 37-cell tissue's step)
------------------------------------------------------------------------- */

void PairSPHCellfluid::sort_neighbours()
{
  double **x = atom->x;
  const tagint *molecule = permol ? atom->molecule : nullptr;
  int clean = 1;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    if (jnum > (int) sortkey.size()) sortkey.resize(jnum);
    double *key = sortkey.data();
    for (int jj = 0; jj < jnum; jj++) {
      const int jfull = jlist[jj];
      const int j = jfull & NEIGHMASK;
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1];
      const bool other = molecule && molecule[j] != molecule[i];
      clean = clean && !other;
      Cellsph::insert_by_key(jlist, key, jj, jfull, other ? HUGE_VAL : dx * dx + dy * dy);
    }
  }
  sorted_build = neighbor->ncalls;
  mol_clean = clean;
}

/* ----------------------------------------------------------------------
   the pair sums.  CELLS = 0: one cell, h and Z of the pair.  CELLS = 1
   ('permolecule yes'): each molecule its own h and Z (hmol, zmol), and
   only pairs within one molecule interact (the fluids of two cells are
   parted by their walls, yet closer than the kernel's support); CELLS = 2:
   the same, with a list that holds no pair of two molecules.  MOMENT = 1:
   this step takes the mean moment; 0: no moment, or ('momentevery') the
   held factor, folded into the pair prefactor (1 without 'moment')
------------------------------------------------------------------------- */

template <int CELLS, int EVFLAG, int MOMENT> void PairSPHCellfluid::eval()
{
  constexpr int PW = 8, AW = 4;    // per-atom record and accumulator widths (see the header)
  double *rho = atom->dvector[rho_index];
  double *rmass = atom->rmass;
  double **x = atom->x;
  double **v = atom->v;
  const int *type = atom->type;
  const tagint *molecule = CELLS ? atom->molecule : nullptr;
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton_pair = force->newton_pair;

  // forward this step's density and mass (both change every step) to ghosts
  comm->forward_comm(this);

  const double zinv = 1.0 / Z;
  // a held moment factor (exactly 1 without 'moment', which keeps those bits)
  const double cm = (!MOMENT && moment_flag) ? moment_factor : 1.0;
  if (CELLS)
    for (int m = 0; m <= nmol; m++) {    // 0: atoms without a cell (not fluid)
      // the same arithmetic as the single cell's constants below, so a one-cell tissue has its bits
      const double hm = hmol[m], hinvm = 1.0 / hm;
      cellc[m][0] = 1.0 / zmol[m];
      cellc[m][1] = hinvm;
      cellc[m][2] = 4.0 * hm * hm;
      cellc[m][3] = KERNEL_NORM * hinvm * hinvm * hinvm * hinvm;
    }
  // Eq. 13 once per atom (local and ghost), packed with what a pair reads of its j atom; zero the sums
  for (int i = 0; i < nall; i++) {
    const int t = type[i];
    press[i] = (rho0[t] > 0.0) ? Cellsph::tait_pressure(rho[i], rho0[t], bulk[t], pturgor[t]) : 0.0;
    const double rinv = (rho[i] > 0.0) ? 1.0 / rho[i] : 0.0;    // checked below for local atoms
    double *p = pk + (bigint) PW * i;
    p[0] = x[i][0];
    p[1] = x[i][1];
    p[2] = v[i][0];
    p[3] = v[i][1];
    p[4] = rmass[i];
    p[5] = press[i] * rinv * rinv;
    p[6] = rinv;
    p[7] = rmass[i] * rinv * (CELLS ? cellc[cell_of(molecule[i])][0] : zinv);
    double *a = acc + (bigint) AW * i;
    for (int k = 0; k < AW; k++) a[k] = 0.0;
  }
  // a fluid atom without mass or density would give a silent NaN
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    if (!(rho[i] > 0.0) || !(rmass[i] > 0.0))
      error->one(FLERR, "Pair sph/cellfluid: fluid atom {} has mass {} kg and density {} kg/m^3; both must be > 0",
                 atom->tag[i], rmass[i], rho[i]);
    if (CELLS && (molecule[i] < 1 || molecule[i] > nmol))
      error->one(FLERR, "Pair sph/cellfluid permolecule yes: fluid atom {} has molecule ID {}, outside 1..{}",
                 atom->tag[i], molecule[i], nmol);
  }

  const double hinv0 = 1.0 / h;
  const double support0 = 4.0 * h * h;
  const double wnorm0 = KERNEL_NORM * hinv0 * hinv0 * hinv0 * hinv0;    // (1/r) dW/dr prefactor

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int itype = type[i];
    const double *pi = pk + (bigint) PW * i;
    const double xi = pi[0], yi = pi[1];
    const double vxi = pi[2], vyi = pi[3];
    const double mi = pi[4];
    const double pi_r2 = pi[5], rinvi = pi[6];
    const double mui = visc[itype];
    const double vi = pi[7];    // 2-D volume m/(rho Z), for the moment
    const tagint moli = CELLS ? molecule[i] : 0;
    const double *cc = CELLS ? cellc[moli] : nullptr;
    const double zinvi = CELLS ? cc[0] : zinv;
    const double zinvc = zinvi * cm;    // the pair prefactor's 1/Z, with a held moment factor
    const double hinv = CELLS ? cc[1] : hinv0;
    const double support2 = CELLS ? cc[2] : support0;
    const double wnorm = CELLS ? cc[3] : wnorm0;
    double fxi = 0.0, fyi = 0.0, drhoi = 0.0, momi = 0.0;

    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (CELLS == 1 && molecule[j] != moli) continue;
      const double *pj = pk + (bigint) PW * j;
      const double delx = xi - pj[0];
      const double dely = yi - pj[1];
      const double rsq = delx * delx + dely * dely;
      if (rsq >= support2) continue;

      const int jtype = type[j];
      // (1/r) dW/dr of Eq. 11: finite at r = 0, no division by r
      const double s = std::sqrt(rsq) * hinv;
      const double wfac = wnorm * (-2.25 + s * (2.375 - 0.625 * s));
      const double mj = pj[4];

      const double dvx = vxi - pj[2], dvy = vyi - pj[3];
      const double mmw = mi * mj * wfac * zinvc;
      const double fp = -mmw * (pi_r2 + pj[5]);
      const double fv = mmw * (mui + visc[jtype]) * (rinvi * pj[6]);
      const double fx = fp * delx + fv * dvx;
      const double fy = fp * dely + fv * dvy;
      fxi += fx;
      fyi += fy;

      const double vdotw = (dvx * delx + dvy * dely) * wfac;
      drhoi += mj * vdotw;
      // moment M_i = -(1/2) sum_j V_j x_ij . grad_i W_ij (1 in the continuum)
      const double mw = MOMENT ? -0.5 * rsq * wfac : 0.0;
      if (MOMENT) momi += mw * pj[7];
      if (newton_pair || j < nlocal) {
        double *aj = acc + (bigint) AW * j;
        aj[0] -= fx;
        aj[1] -= fy;
        aj[2] += mi * vdotw;
        if (MOMENT) aj[3] += mw * vi;
      }
      if (EVFLAG) ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, fx, fy, 0.0, delx, dely, 0.0);
    }
    double *ai = acc + (bigint) AW * i;
    ai[0] += fxi;
    ai[1] += fyi;
    ai[2] += drhoi;
    if (MOMENT) ai[3] += momi;
  }

  // the sums to their arrays: with 'moment yes' the forces wait in acc for the factor
  double **f = atom->f;
  for (int i = 0; i < nall; i++) {
    const double *a = acc + (bigint) AW * i;
    drho[i] = a[2];
    if (MOMENT) {
      mom[i] = a[3];
    } else {
      f[i][0] += a[0];
      f[i][1] += a[1];
    }
  }

  if (newton_pair) comm->reverse_comm(this);
  double gfac = zinv;
  if (MOMENT) {
    apply_moment(nall);
    gfac *= moment_factor;
  } else {
    gfac *= cm;
  }
  if (CELLS) {
    const double c = MOMENT ? moment_factor : cm;
    for (int ii = 0; ii < inum; ii++) drho[ilist[ii]] *= cellc[molecule[ilist[ii]]][0] * c;
  } else {
    for (int ii = 0; ii < inum; ii++) drho[ilist[ii]] *= gfac;
  }
}

/* ----------------------------------------------------------------------
   'moment yes': the discrete kernel gradient on a particle lattice has the
   moment M = -(1/2) sum_j V_j x_ij . grad_i W_ij below 1 (0.9775 on a square
   lattice at h/dx = 1.3, 0.98-1.0 on the relaxed fluid), so the fluid's
   mechanical pressure and its divergence are M times the continuum's.  The
   mean M over the full-support particles (M_i >= MOMENT_FULL; the surface
   layer's deficit is the wall's load, not an error) divides every pair
   force, the virial and the density rate of this step.  One scalar keeps the
   forces pairwise equal, opposite and central.
------------------------------------------------------------------------- */

void PairSPHCellfluid::apply_moment(int nall)
{
  const int inum = list->inum;
  const int *ilist = list->ilist;
  long long sum[2] = {0, 0}, all[2] = {0, 0};
  for (int ii = 0; ii < inum; ii++) {
    const double mi = mom[ilist[ii]];
    if (mi >= MOMENT_FULL) {
      sum[0] += std::llround(mi * MOMENT_SCALE);
      sum[1]++;
    }
  }
  MPI_Allreduce(sum, all, 2, MPI_LONG_LONG, MPI_SUM, world);
  moment_mean = (all[1] > 0) ? (static_cast<double>(all[0]) / MOMENT_SCALE) / static_cast<double>(all[1]) : 0.0;
  moment_factor = (all[1] > 0) ? 1.0 / moment_mean : 1.0;
  pvector[0] = moment_mean;
  pvector[1] = moment_factor;

  const double c = moment_factor;
  double **f = atom->f;
  constexpr int AW = 4;    // eval()'s pair sums per atom: fx, fy wait there for this factor
  for (int i = 0; i < nall; i++) {
    f[i][0] += c * acc[(bigint) AW * i];
    f[i][1] += c * acc[(bigint) AW * i + 1];
  }
  if (vflag_global)
    for (int k = 0; k < 6; k++) virial[k] *= c;
  if (vflag_atom)
    for (int i = 0; i < nall; i++)
      for (int k = 0; k < 6; k++) vatom[i][k] *= c;
}

/* ----------------------------------------------------------------------
   pair_style sph/cellfluid h Z [hmax H] [hfollow F] [moment yes|no] [permolecule yes|no]
------------------------------------------------------------------------- */

void PairSPHCellfluid::settings(int narg, char **arg)
{
  if (narg < 2)
    error->all(FLERR, "Illegal pair_style sph/cellfluid command: expected "
               "'pair_style sph/cellfluid h Z [hmax H] [hfollow F] [moment yes|no] [momentevery N] "
               "[permolecule yes|no]'");
  h = utils::numeric(FLERR, arg[0], false, lmp);
  Z = utils::numeric(FLERR, arg[1], false, lmp);
  if (!(h > 0.0)) error->all(FLERR, "Pair sph/cellfluid: smoothing length h = {} must be > 0", h);
  if (!(Z > 0.0)) error->all(FLERR, "Pair sph/cellfluid: cell height Z = {} must be > 0", Z);
  hmax = 1.1 * h;
  hmax_set = 0;
  hfollow = 0.0;
  moment_flag = 0;
  moment_every = 1;
  permol = 0;
  for (int iarg = 2; iarg < narg; iarg += 2) {
    if (iarg + 1 >= narg)
      error->all(FLERR, "Illegal pair_style sph/cellfluid command: keyword {} needs a value", arg[iarg]);
    if (strcmp(arg[iarg], "hmax") == 0) {
      hmax = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      hmax_set = 1;
    } else if (strcmp(arg[iarg], "hfollow") == 0) {
      hfollow = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (hfollow != 0.0 && !(hfollow >= 1.0))
        error->all(FLERR, "Pair sph/cellfluid: hfollow = {} must be >= 1 (or 0: off)", hfollow);
    } else if (strcmp(arg[iarg], "moment") == 0) {
      moment_flag = utils::logical(FLERR, arg[iarg + 1], false, lmp);
    } else if (strcmp(arg[iarg], "momentevery") == 0) {
      const double n = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(n >= 1.0 && n <= 1e9 && n == std::floor(n)))
        error->all(FLERR, "Pair sph/cellfluid: momentevery = {} must be an integer >= 1", arg[iarg + 1]);
      moment_every = static_cast<int>(n);
    } else if (strcmp(arg[iarg], "permolecule") == 0) {
      permol = utils::logical(FLERR, arg[iarg + 1], false, lmp);
    } else
      error->all(FLERR, "Illegal pair_style sph/cellfluid keyword {}: expected hmax, hfollow, moment, momentevery or permolecule",
                 arg[iarg]);
  }
  hcut = hmax;
  if (hmax_set && !(hmax >= h))
    error->all(FLERR, "Pair sph/cellfluid: hmax = {} must be >= h = {}", hmax, h);
  // reverse communication carries the moment beside the rate
  comm_reverse = moment_flag ? 2 : 1;
  pvector[0] = 0.0;
  pvector[1] = 1.0;
  moment_mean = 0.0;
  moment_factor = 1.0;
  moment_now = 0;
}

/* ----------------------------------------------------------------------
   pair_coeff I I rho0 K P_T mu   (one fluid type per line, wildcards allowed;
   pairs of two fluid types use each particle's own coefficients)
------------------------------------------------------------------------- */

void PairSPHCellfluid::coeff(int narg, char **arg)
{
  if (narg != 6)
    error->all(FLERR, "Illegal pair_coeff command for sph/cellfluid: expected 'pair_coeff I I rho0 K P_T mu'");
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  const double rho0_one = utils::numeric(FLERR, arg[2], false, lmp);
  const double bulk_one = utils::numeric(FLERR, arg[3], false, lmp);
  const double pt_one = utils::numeric(FLERR, arg[4], false, lmp);
  const double mu_one = utils::numeric(FLERR, arg[5], false, lmp);
  if (!(rho0_one > 0.0)) error->all(FLERR, "Pair sph/cellfluid: rest density rho0 = {} must be > 0", rho0_one);
  if (!(bulk_one > 0.0)) error->all(FLERR, "Pair sph/cellfluid: compression modulus K = {} must be > 0", bulk_one);
  if (!std::isfinite(pt_one)) error->all(FLERR, "Pair sph/cellfluid: turgor P_T = {} must be finite", pt_one);
  if (!(mu_one > 0.0)) error->all(FLERR, "Pair sph/cellfluid: viscosity mu = {} must be > 0", mu_one);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    if (i < jlo || i > jhi) continue;
    rho0[i] = rho0_one;
    bulk[i] = bulk_one;
    pturgor[i] = pt_one;
    visc[i] = mu_one;
    setflag[i][i] = 1;
    count++;
  }
  if (count == 0)
    error->all(FLERR, "Pair sph/cellfluid: pair_coeff {} {} sets no type: coefficients are per fluid type, give I I",
               arg[0], arg[1]);
}

/* ---------------------------------------------------------------------- */

void PairSPHCellfluid::allocate()
{
  allocated = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(rho0, n, "pair:rho0");
  memory->create(bulk, n, "pair:bulk");
  memory->create(pturgor, n, "pair:pturgor");
  memory->create(visc, n, "pair:visc");
  for (int i = 0; i < n; i++) rho0[i] = bulk[i] = pturgor[i] = visc[i] = 0.0;
}

/* ---------------------------------------------------------------------- */

void PairSPHCellfluid::init_style()
{
  // the kernel (Eq. 11) and the pair loop are those of the 2-D model
  if (domain->dimension != 2)
    error->all(FLERR, "Pair sph/cellfluid is a 2-D model: dimension = {}, expected 'dimension 2'", domain->dimension);
  if (!atom->rmass_flag)
    error->all(FLERR, "Pair sph/cellfluid needs per-atom masses: 'fix ... property/atom rmass d_rho ghost yes'");
  int flag, cols;
  rho_index = atom->find_custom("rho", flag, cols);
  if (rho_index < 0 || flag != 1 || cols != 0)
    error->all(FLERR, "Pair sph/cellfluid needs the per-atom density vector 'rho': "
               "'fix ... property/atom rmass d_rho ghost yes'");
  press_index = atom->find_custom("pressure", flag, cols);
  if (press_index >= 0 && (flag != 1 || cols != 0)) press_index = -1;
  // the viscous force and the continuity rate need the velocities of ghost atoms
  if (!comm->ghost_velocity)
    error->all(FLERR, "Pair sph/cellfluid needs ghost velocities: add 'comm_modify vel yes'");
  if (!force->newton_pair && comm->me == 0)
    error->warning(FLERR, "Pair sph/cellfluid is faster with newton_pair on");
  neighbor->add_request(this);
  sorted_build = -1;    // a new run may bring new molecule IDs with the same build count
  if (permol) size_cells();
  check_timestep();
  set_hcut();
}

/* ----------------------------------------------------------------------
   'permolecule yes': h and Z of every molecule ID 1..nmol (the largest ID
   of any atom), each h and Z of the pair until fix cellfluid/drying sets them
------------------------------------------------------------------------- */

void PairSPHCellfluid::size_cells()
{
  if (!atom->molecule_flag)
    error->all(FLERR, "Pair sph/cellfluid permolecule yes needs an atom style with molecule IDs");
  tagint mymax = 0, maxmol = 0;
  for (int i = 0; i < atom->nlocal; i++) mymax = std::max(mymax, atom->molecule[i]);
  MPI_Allreduce(&mymax, &maxmol, 1, MPI_LMP_TAGINT, MPI_MAX, world);
  if (maxmol < 1) error->all(FLERR, "Pair sph/cellfluid permolecule yes: no atom has a molecule ID >= 1");
  if (maxmol > MAXSMALLINT) error->all(FLERR, "Pair sph/cellfluid permolecule yes: molecule ID {} is too large", maxmol);
  if ((int) maxmol == nmol && hmol) return;
  nmol = (int) maxmol;
  memory->destroy(hmol);
  memory->destroy(zmol);
  memory->destroy(cellc);
  memory->create(hmol, nmol + 1, "sph/cellfluid:hmol");
  memory->create(zmol, nmol + 1, "sph/cellfluid:zmol");
  memory->create(cellc, nmol + 1, 4, "sph/cellfluid:cellc");
  for (int m = 0; m <= nmol; m++) {
    hmol[m] = h;
    zmol[m] = Z;
  }
}

/* ----------------------------------------------------------------------
   'hfollow F': the neighbour bound of a run is F times the h it starts
   with (never above hmax).  h follows D (Eq. 12), which a run changes by a few
   per cent at most, while a stage-2 state shrinks h by up to 40 %: a bound
   set once for the whole state then lists up to 3x the pairs that contribute.
   A run resumed from a restart file starts with the h fix cellfluid/drying
   restored, which the fix gives the pair only in its own init, after this one:
   it is asked for it here, so the resumed run lists the same pairs.
------------------------------------------------------------------------- */

void PairSPHCellfluid::set_hcut()
{
  hcut = hmax;
  if (!(hfollow > 0.0)) return;
  double href = h;
  int dim;
  for (auto &f : modify->get_fix_by_style("^cellfluid/drying")) {
    auto *hr = (double *) f->extract("hrestored", dim);
    if (hr) href = *hr;
  }
  hcut = std::min(hmax, hfollow * href);
  if (hcut < href) hcut = href;    // h > hmax: the ERROR of the first compute names both
}

/* ----------------------------------------------------------------------
   warn at setup when dt exceeds the fluid's stability limit (once per dt):
   acoustic 0.25 h/c (the SPH CFL condition) with c = sqrt(7 K/rho0) the EOS
   sound speed, viscous 0.125 h^2 rho0/mu.  The coupled cell runs steady to
   the right state at 0.24 h/c and settles into a wrong one at 0.37 h/c
   (docs/styles/pair_sph_cellfluid.md)
------------------------------------------------------------------------- */

void PairSPHCellfluid::check_timestep()
{
  double csound = 0.0, nu = 0.0;
  for (int t = 1; t <= atom->ntypes; t++)
    if (setflag[t][t]) {
      csound = std::max(csound, std::sqrt(7.0 * bulk[t] / rho0[t]));
      nu = std::max(nu, visc[t] / rho0[t]);
    }
  if (!(csound > 0.0)) return;
  const double acoustic = 0.25 * h / csound;
  const double viscous = (nu > 0.0) ? 0.125 * h * h / nu : acoustic;
  const double limit = std::min(acoustic, viscous);
  const double dt = update->dt;
  if (dt > limit && dt != dt_warned) {
    if (comm->me == 0)
      error->warning(FLERR,
                     "Pair sph/cellfluid: time step dt = {:.3g} s exceeds the stability limit {:.3g} s "
                     "(acoustic 0.25 h/c = {:.3g} s with h = {:.3g} m, c = sqrt(7 K/rho0) = {:.4g} m/s; "
                     "viscous 0.125 h^2 rho0/mu = {:.3g} s): expect the run to break",
                     dt, limit, acoustic, h, csound, viscous);
    dt_warned = dt;
  }
}

/* ---------------------------------------------------------------------- */

double PairSPHCellfluid::init_one(int i, int j)
{
  if (!setflag[i][i] || !setflag[j][j])
    error->all(FLERR, "Pair sph/cellfluid: types {} and {} are not both fluid types (pair_coeff I I ...)", i, j);
  setflag[j][i] = setflag[i][j] = 1;
  return 2.0 * hcut;
}

/* ---------------------------------------------------------------------- */

void PairSPHCellfluid::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++) {
    fwrite(&setflag[i][i], sizeof(int), 1, fp);
    if (setflag[i][i]) {
      fwrite(&rho0[i], sizeof(double), 1, fp);
      fwrite(&bulk[i], sizeof(double), 1, fp);
      fwrite(&pturgor[i], sizeof(double), 1, fp);
      fwrite(&visc[i], sizeof(double), 1, fp);
    }
  }
}

void PairSPHCellfluid::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++) {
    if (me == 0) utils::sfread(FLERR, &setflag[i][i], sizeof(int), 1, fp, nullptr, error);
    MPI_Bcast(&setflag[i][i], 1, MPI_INT, 0, world);
    if (setflag[i][i]) {
      if (me == 0) {
        utils::sfread(FLERR, &rho0[i], sizeof(double), 1, fp, nullptr, error);
        utils::sfread(FLERR, &bulk[i], sizeof(double), 1, fp, nullptr, error);
        utils::sfread(FLERR, &pturgor[i], sizeof(double), 1, fp, nullptr, error);
        utils::sfread(FLERR, &visc[i], sizeof(double), 1, fp, nullptr, error);
      }
      MPI_Bcast(&rho0[i], 1, MPI_DOUBLE, 0, world);
      MPI_Bcast(&bulk[i], 1, MPI_DOUBLE, 0, world);
      MPI_Bcast(&pturgor[i], 1, MPI_DOUBLE, 0, world);
      MPI_Bcast(&visc[i], 1, MPI_DOUBLE, 0, world);
    }
  }
}

void PairSPHCellfluid::write_restart_settings(FILE *fp)
{
  fwrite(&h, sizeof(double), 1, fp);
  fwrite(&Z, sizeof(double), 1, fp);
  fwrite(&hmax, sizeof(double), 1, fp);
  fwrite(&hmax_set, sizeof(int), 1, fp);
  // the moment's slot holds its interval N (0: off), so a file of before (1) reads as every step
  const int moment_slot = moment_flag ? moment_every : 0;
  fwrite(&moment_slot, sizeof(int), 1, fp);
  fwrite(&hfollow, sizeof(double), 1, fp);
  fwrite(&permol, sizeof(int), 1, fp);
}

void PairSPHCellfluid::read_restart_settings(FILE *fp)
{
  if (comm->me == 0) {
    utils::sfread(FLERR, &h, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &Z, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &hmax, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &hmax_set, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &moment_flag, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &hfollow, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &permol, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(&h, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&Z, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&hmax, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&hmax_set, 1, MPI_INT, 0, world);
  MPI_Bcast(&moment_flag, 1, MPI_INT, 0, world);
  MPI_Bcast(&hfollow, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&permol, 1, MPI_INT, 0, world);
  moment_every = moment_flag > 1 ? moment_flag : 1;
  moment_flag = moment_flag ? 1 : 0;
  hcut = hmax;
  comm_reverse = moment_flag ? 2 : 1;
}

void PairSPHCellfluid::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    if (setflag[i][i]) utils::print(fp, "{} {:.17g} {:.17g} {:.17g} {:.17g}\n", i, rho0[i], bulk[i], pturgor[i], visc[i]);
}

void PairSPHCellfluid::write_data_all(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      if (setflag[i][i] && setflag[j][j] && i == j)
        utils::print(fp, "{} {} {:.17g} {:.17g} {:.17g} {:.17g}\n", i, j, rho0[i], bulk[i], pturgor[i], visc[i]);
}

/* ---------------------------------------------------------------------- */

int PairSPHCellfluid::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  const double *rho = atom->dvector[rho_index];
  const double *rmass = atom->rmass;
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int j = list[k];
    buf[m++] = rho[j];
    buf[m++] = rmass[j];
  }
  return m;
}

void PairSPHCellfluid::unpack_forward_comm(int n, int first, double *buf)
{
  double *rho = atom->dvector[rho_index];
  double *rmass = atom->rmass;
  int m = 0;
  for (int i = first; i < first + n; i++) {
    rho[i] = buf[m++];
    rmass[i] = buf[m++];
  }
}

int PairSPHCellfluid::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    buf[m++] = drho[i];
    if (moment_now) buf[m++] = mom[i];
  }
  return m;
}

void PairSPHCellfluid::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++) {
    drho[list[k]] += buf[m++];
    if (moment_now) mom[list[k]] += buf[m++];
  }
}

/* ----------------------------------------------------------------------
   "Z", "h" (dim 0, m): read and written by fix cellfluid/drying (with
   'permolecule yes' h is the largest of the cells', written by the fix);
   "permolecule", "nmol" (dim 0, int); "hmol", "Zmol" (dim 1, by molecule ID);
   "hmax" (dim 0, m: this run's neighbour bound, hmax or the hfollow bound);
   "pressure", "drho" (dim 1, per atom of the last compute)
------------------------------------------------------------------------- */

void *PairSPHCellfluid::extract(const char *name, int &dim)
{
  dim = 0;
  if (strcmp(name, "Z") == 0) return (void *) &Z;
  if (strcmp(name, "h") == 0) return (void *) &h;
  if (strcmp(name, "hmax") == 0) return (void *) &hcut;
  if (strcmp(name, "moment") == 0) return (void *) &moment_mean;
  if (strcmp(name, "permolecule") == 0) return (void *) &permol;
  if (strcmp(name, "nmol") == 0) return permol ? (void *) &nmol : nullptr;
  dim = 1;
  // 'permolecule yes': h and Z by molecule ID (index 1..nmol), read and written by the fix
  if (strcmp(name, "hmol") == 0) return (void *) hmol;
  if (strcmp(name, "Zmol") == 0) return (void *) zmol;
  if (strcmp(name, "pressure") == 0) return (void *) press;
  if (strcmp(name, "drho") == 0) return (void *) drho;
  if (strcmp(name, "rho0") == 0) return (void *) rho0;
  if (strcmp(name, "K") == 0) return (void *) bulk;
  if (strcmp(name, "P_T") == 0) return (void *) pturgor;
  if (strcmp(name, "mu") == 0) return (void *) visc;
  return nullptr;
}

double PairSPHCellfluid::memory_usage()
{
  return Pair::memory_usage() + (moment_flag ? 18.0 : 14.0) * nmax * sizeof(double);
}
