/* ----------------------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   bond_style cellwall/neohookean: the cell wall element of Karunasena et al.
   (2014), Eq. 2-4.  See docs/styles/bond_cellwall_neohookean.md.
------------------------------------------------------------------------- */

#include "bond_cellwall_neohookean.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "utils.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

namespace {
// first double of the style's restart block when it holds the settings (see write_restart_settings)
const double RESTART_SETTINGS_TAG = -1.0;

// 8-point Gauss-Legendre rule on [-1, 1]
const double GL_X[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                        0.9602898564975363};
const double GL_W[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                        0.1012285362903763};

// 1/(alpha^2 lam^5) of Eq. 2 with alpha^2 = (beta + sqrt(beta^2 + 4 (1-beta)/lam^6))/2 (Eq. 3);
// beta + s > 0 for 0 <= beta <= 1, so no cancellation
inline double lateral_term(double lam, double b, double *alpha2)
{
  const double l3 = lam * lam * lam;
  const double s = std::sqrt(b * b + 4.0 * (1.0 - b) / (l3 * l3));
  const double a2 = 0.5 * (b + s);
  if (alpha2) *alpha2 = a2;
  return 1.0 / (a2 * l3 * lam * lam);
}
}    // namespace

/* ---------------------------------------------------------------------- */

BondCellwallNeohookean::BondCellwallNeohookean(LAMMPS *_lmp) :
    Bond(_lmp), G(nullptr), Z0(nullptr), T0(nullptr), L0(nullptr), beta(nullptr), gamma(nullptr),
    damp(DAMP_AXIAL), legacy_G1(0.0)
{
  writedata = 1;
  for (double &s : stat) s = 0.0;
}

BondCellwallNeohookean::~BondCellwallNeohookean()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(G);
    memory->destroy(Z0);
    memory->destroy(T0);
    memory->destroy(L0);
    memory->destroy(beta);
    memory->destroy(gamma);
  }
}

/* ---------------------------------------------------------------------- */

double BondCellwallNeohookean::tension(int t, double lam, double *alpha) const
{
  double a2;
  const double lat = lateral_term(lam, beta[t], &a2);
  if (alpha) *alpha = std::sqrt(a2);
  return G[t] * Z0[t] * T0[t] * (lam - lat);
}

/* ----------------------------------------------------------------------
   E(lam) = L0 * integral_1^lam F_e(l) dl: no elementary closed form for
   general beta, so composite 8-point Gauss-Legendre on panels no wider than
   1/8 of their smallest stretch.  The integrand's singularities (l = 0 and
   the complex roots of beta^2 l^6 + 4(1-beta) = 0) then lie far outside each
   panel's Bernstein ellipse: relative error ~1e-15 (checked by the tests).
------------------------------------------------------------------------- */

double BondCellwallNeohookean::energy_of(int t, double lam) const
{
  if (lam == 1.0) return 0.0;
  const double lo = (lam < 1.0) ? lam : 1.0;
  const double span = lam - 1.0;
  const int npanel = 1 + (int) (std::fabs(span) / (0.125 * lo));
  const double h = span / npanel;
  const double b = beta[t];
  double sum = 0.0;
  for (int p = 0; p < npanel; p++) {
    const double c = 1.0 + (p + 0.5) * h;
    double ps = 0.0;
    for (int k = 0; k < 4; k++) {
      const double d = 0.5 * h * GL_X[k];
      const double lp = c + d, lm = c - d;
      ps += GL_W[k] * ((lp - lateral_term(lp, b, nullptr)) + (lm - lateral_term(lm, b, nullptr)));
    }
    sum += 0.5 * h * ps;
  }
  return G[t] * Z0[t] * T0[t] * L0[t] * sum;
}

/* ---------------------------------------------------------------------- */

void BondCellwallNeohookean::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  const int nlocal = atom->nlocal;
  const int newton_bond = force->newton_bond;

  // sums for the global statistics; every bond counts once over all ranks:
  // with newton_bond on each bond is in exactly one rank's list, with it off
  // a bond is listed by the owner of each atom, so each listing weighs 1/2 per owned atom
  double sum[5] = {0.0, 0.0, 0.0, 0.0, 0.0};    // alpha*lam, lam, F_e, Z0*alpha*lam, count
  double ext[2] = {-DBL_MAX, -DBL_MAX};         // max lam, -min lam
  // 'permolecule yes': alpha*lam and the count of every molecule (by its first atom's molecule ID)
  if (permol) molsum.assign((size_t) 2 * (nmol + 1), 0.0);

  for (int n = 0; n < nbondlist; n++) {
    const int i1 = bondlist[n][0];
    const int i2 = bondlist[n][1];
    const int type = bondlist[n][2];

    const double delx = x[i1][0] - x[i2][0];
    const double dely = x[i1][1] - x[i2][1];
    const double delz = x[i1][2] - x[i2][2];
    const double rsq = delx * delx + dely * dely + delz * delz;
    if (rsq == 0.0)
      error->one(FLERR, "Bond cellwall/neohookean: atoms {} and {} coincide", atom->tag[i1],
                 atom->tag[i2]);
    const double r = std::sqrt(rsq);
    // wall contraction (fix cellfluid/drying shrink): the rest length of this cell's elements is s L0
    const double s = shrink_on ? rest_scale_of(i1) : 1.0;
    const double lam = shrink_on ? r / (s * L0[type]) : r / L0[type];
    double alpha;
    const double fe = tension(type, lam, &alpha);

    double ebond = 0.0;
    if (eflag) ebond = shrink_on ? s * energy_of(type, lam) : energy_of(type, lam);

    double fx, fy, fz, fbond = 0.0;
    if (damp == DAMP_AXIAL) {
      // dashpot along the element: -gamma (v_rel . e) e; dissipates gamma (v_rel . e)^2 >= 0;
      // a central force, tallied by ev_tally
      double fd = 0.0;
      if (gamma[type] > 0.0) {
        const double vr = ((v[i1][0] - v[i2][0]) * delx + (v[i1][1] - v[i2][1]) * dely +
                           (v[i1][2] - v[i2][2]) * delz) / r;
        fd = gamma[type] * vr;
      }
      fbond = -(fe + fd) / r;
      fx = delx * fbond;
      fy = dely * fbond;
      fz = delz * fbond;
    } else {
      // Eq. 4 as printed: -gamma (v_i1 - v_i2) on i1, the opposite on i2; dissipates
      // gamma |v_rel|^2 >= 0.  Not along the element in general, so the virial is tallied
      // from the force vector (ev_tally_xyz)
      const double fe_r = -fe / r;
      const double g = gamma[type];
      fx = delx * fe_r - g * (v[i1][0] - v[i2][0]);
      fy = dely * fe_r - g * (v[i1][1] - v[i2][1]);
      fz = delz * fe_r - g * (v[i1][2] - v[i2][2]);
    }
    if (newton_bond || i1 < nlocal) {
      f[i1][0] += fx;
      f[i1][1] += fy;
      f[i1][2] += fz;
    }
    if (newton_bond || i2 < nlocal) {
      f[i2][0] -= fx;
      f[i2][1] -= fy;
      f[i2][2] -= fz;
    }
    if (evflag) {
      if (damp == DAMP_AXIAL)
        ev_tally(i1, i2, nlocal, newton_bond, ebond, fbond, delx, dely, delz);
      else
        ev_tally_xyz(i1, i2, nlocal, newton_bond, ebond, fx, fy, fz, delx, dely, delz);
    }

    const double w = newton_bond ? 1.0 : 0.5 * ((i1 < nlocal) + (i2 < nlocal));
    sum[0] += w * alpha * lam;
    sum[1] += w * lam;
    sum[2] += w * fe;
    sum[3] += w * Z0[type] * alpha * lam;
    sum[4] += w;
    if (permol) {
      const tagint m = atom->molecule[i1];
      if (m >= 1 && m <= nmol) {
        molsum[2 * m] += w * alpha * lam;
        molsum[2 * m + 1] += w;
      }
    }
    if (lam > ext[0]) ext[0] = lam;
    if (-lam > ext[1]) ext[1] = -lam;
  }

  for (int k = 0; k < 5; k++) sum_local[k] = sum[k];
  // the extremes are reduced when asked (reduce_extremes): the fluid fix needs the sums every step,
  // the extremes only an output does
  ext_local[0] = ext[0];
  ext_local[1] = ext[1];
  ext_serial++;
  sums_serial++;
  if (!defer) reduce_sums();
}

/* ----------------------------------------------------------------------
   the sums of the last compute() into a reduction buffer, and back from it:
   [alpha*lam, lam, F_e, Z0*alpha*lam, count, (per molecule: alpha*lam, count)]
------------------------------------------------------------------------- */

void BondCellwallNeohookean::pack_sums(double *buf) const
{
  for (int k = 0; k < 5; k++) buf[k] = sum_local[k];
  if (permol) std::copy(molsum.begin(), molsum.end(), buf + 5);
}

void BondCellwallNeohookean::unpack_sums(const double *all)
{
  const double nb = std::round(all[4]);
  if (nb > 0.0) {
    stat[S_HEIGHT_STRETCH] = all[0] / all[4];
    stat[S_MEAN_STRETCH] = all[1] / all[4];
    stat[S_MEAN_TENSION] = all[2] / all[4];
    stat[S_HEIGHT] = all[3] / all[4];
  }
  stat[S_NBONDS] = nb;
  if (permol) {
    const double *mol = all + 5;
    for (int m = 1; m <= nmol; m++)
      if (mol[2 * m + 1] > 0.0) hsmol[m] = mol[2 * m] / mol[2 * m + 1];
  }
  sums_done = sums_serial;
}

void BondCellwallNeohookean::reduce_sums()
{
  if (!sums_pending()) return;
  const int n = sums_count();
  sumbuf.resize(n);
  sumall.resize(n);
  pack_sums(sumbuf.data());
  MPI_Allreduce(sumbuf.data(), sumall.data(), n, MPI_DOUBLE, MPI_SUM, world);
  unpack_sums(sumall.data());
}

/* ---------------------------------------------------------------------- */

void BondCellwallNeohookean::reduce_extremes()
{
  reduce_sums();    // S_NBONDS, which the extremes are checked against
  if (ext_done == ext_serial) return;
  double allext[2];
  MPI_Allreduce(ext_local, allext, 2, MPI_DOUBLE, MPI_MAX, world);
  if (stat[S_NBONDS] > 0.0) {
    stat[S_MAX_STRETCH] = allext[0];
    stat[S_MIN_STRETCH] = -allext[1];
  }
  ext_done = ext_serial;
}

/* ---------------------------------------------------------------------- */

void BondCellwallNeohookean::allocate()
{
  allocated = 1;
  const int np1 = atom->nbondtypes + 1;
  memory->create(G, np1, "bond:G");
  memory->create(Z0, np1, "bond:Z0");
  memory->create(T0, np1, "bond:T0");
  memory->create(L0, np1, "bond:L0");
  memory->create(beta, np1, "bond:beta");
  memory->create(gamma, np1, "bond:gamma");
  memory->create(setflag, np1, "bond:setflag");
  for (int i = 1; i < np1; i++) setflag[i] = 0;
}

/* ----------------------------------------------------------------------
   bond_style cellwall/neohookean [damp axial|full] [permolecule yes|no]
------------------------------------------------------------------------- */

void BondCellwallNeohookean::settings(int narg, char **arg)
{
  damp = DAMP_AXIAL;
  permol = 0;
  int iarg = 0;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "damp") == 0) {
      if (iarg + 1 >= narg)
        error->all(FLERR, "Bond cellwall/neohookean: keyword damp needs a value (axial or full)");
      if (strcmp(arg[iarg + 1], "axial") == 0)
        damp = DAMP_AXIAL;
      else if (strcmp(arg[iarg + 1], "full") == 0)
        damp = DAMP_FULL;
      else
        error->all(FLERR, "Bond cellwall/neohookean: damp {} is not axial or full", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "permolecule") == 0) {
      if (iarg + 1 >= narg)
        error->all(FLERR, "Bond cellwall/neohookean: keyword permolecule needs a value (yes or no)");
      permol = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else {
      error->all(FLERR, "Bond cellwall/neohookean: unknown keyword {} (expected 'damp axial|full' or "
                 "'permolecule yes|no')", arg[iarg]);
    }
  }
}

/* ----------------------------------------------------------------------
   bond_coeff N G Z0 T0 L0 [beta [gamma]]
------------------------------------------------------------------------- */

void BondCellwallNeohookean::coeff(int narg, char **arg)
{
  if (narg < 5 || narg > 7)
    error->all(FLERR, "Incorrect args for bond coefficients: expected 'bond_coeff N G Z0 T0 L0 "
               "[beta [gamma]]' for bond style cellwall/neohookean");
  if (!allocated) allocate();

  int ilo, ihi;
  utils::bounds(FLERR, arg[0], 1, atom->nbondtypes, ilo, ihi, error);

  const double G_one = utils::numeric(FLERR, arg[1], false, lmp);
  const double Z0_one = utils::numeric(FLERR, arg[2], false, lmp);
  const double T0_one = utils::numeric(FLERR, arg[3], false, lmp);
  const double L0_one = utils::numeric(FLERR, arg[4], false, lmp);
  const double beta_one = (narg > 5) ? utils::numeric(FLERR, arg[5], false, lmp) : 0.5;
  const double gamma_one = (narg > 6) ? utils::numeric(FLERR, arg[6], false, lmp) : 0.0;

  if (!(G_one > 0.0)) error->all(FLERR, "Bond cellwall/neohookean: G = {} must be > 0", G_one);
  if (!(Z0_one > 0.0)) error->all(FLERR, "Bond cellwall/neohookean: Z0 = {} must be > 0", Z0_one);
  if (!(T0_one > 0.0)) error->all(FLERR, "Bond cellwall/neohookean: T0 = {} must be > 0", T0_one);
  if (!(L0_one > 0.0)) error->all(FLERR, "Bond cellwall/neohookean: L0 = {} must be > 0", L0_one);
  // Eq. 3 needs beta^2 - 4(beta-1)/lam^6 >= 0 at every stretch: 0 <= beta <= 1
  if (!(beta_one >= 0.0 && beta_one <= 1.0))
    error->all(FLERR, "Bond cellwall/neohookean: beta = {} must lie in [0, 1]", beta_one);
  if (!(gamma_one >= 0.0))
    error->all(FLERR, "Bond cellwall/neohookean: gamma = {} must be >= 0", gamma_one);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    G[i] = G_one;
    Z0[i] = Z0_one;
    T0[i] = T0_one;
    L0[i] = L0_one;
    beta[i] = beta_one;
    gamma[i] = gamma_one;
    setflag[i] = 1;
    count++;
  }
  if (count == 0) error->all(FLERR, "Incorrect args for bond coefficients");
}

/* ---------------------------------------------------------------------- */

void BondCellwallNeohookean::init_style()
{
  defer = 0;    // a consumer that carries the sums says so again in its own init()
  // the dashpot needs the velocity of ghost bond partners
  bool damped = false;
  for (int i = 1; i <= atom->nbondtypes; i++)
    if (setflag[i] && gamma[i] > 0.0) damped = true;
  if (damped && !comm->ghost_velocity)
    error->all(FLERR, "Bond cellwall/neohookean with gamma > 0 requires 'comm_modify vel yes'");
  if (permol) {
    if (!atom->molecule_flag)
      error->all(FLERR, "Bond cellwall/neohookean permolecule yes needs an atom style with molecule IDs");
    tagint mymax = 0, maxmol = 0;
    for (int i = 0; i < atom->nlocal; i++) mymax = std::max(mymax, atom->molecule[i]);
    MPI_Allreduce(&mymax, &maxmol, 1, MPI_LMP_TAGINT, MPI_MAX, world);
    if (maxmol < 1 || maxmol > MAXSMALLINT)
      error->all(FLERR, "Bond cellwall/neohookean permolecule yes: largest molecule ID {} must lie in 1..{}",
                 maxmol, MAXSMALLINT);
    nmol = (int) maxmol;
    hsmol.assign(nmol + 1, 1.0);
  }
  const size_t nscale = permol ? (size_t) nmol + 1 : 1;
  if (rest_scale.size() != nscale) rest_scale.assign(nscale, 1.0);
}

/* ----------------------------------------------------------------------
   the rest-length scale of the element stored on atom i: its molecule's
   ('permolecule yes'), else the one cell's
------------------------------------------------------------------------- */

double BondCellwallNeohookean::rest_scale_of(int i) const
{
  if (!permol) return rest_scale[0];
  const tagint m = atom->molecule[i];
  return (m >= 1 && m <= nmol) ? rest_scale[m] : 1.0;
}

double BondCellwallNeohookean::equilibrium_distance(int i)
{
  return L0[i];
}

/* ---------------------------------------------------------------------- */

void BondCellwallNeohookean::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  const int n = atom->nbondtypes;
  fwrite(&G[1], sizeof(double), n, fp);
  fwrite(&Z0[1], sizeof(double), n, fp);
  fwrite(&T0[1], sizeof(double), n, fp);
  fwrite(&L0[1], sizeof(double), n, fp);
  fwrite(&beta[1], sizeof(double), n, fp);
  fwrite(&gamma[1], sizeof(double), n, fp);
}

void BondCellwallNeohookean::read_restart(FILE *fp)
{
  allocate();
  const int n = atom->nbondtypes;
  read_restart_settings(fp);
  // a file written before the settings existed starts with G[1]: read_restart_settings() has it
  const int g1 = (legacy_G1 > 0.0) ? 1 : 0;
  if (g1) G[1] = legacy_G1;
  if (comm->me == 0) {
    utils::sfread(FLERR, &G[1 + g1], sizeof(double), n - g1, fp, nullptr, error);
    utils::sfread(FLERR, &Z0[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &T0[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &L0[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &beta[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &gamma[1], sizeof(double), n, fp, nullptr, error);
  }
  MPI_Bcast(&G[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&Z0[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&T0[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&L0[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&beta[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&gamma[1], n, MPI_DOUBLE, 0, world);
  for (int i = 1; i <= n; i++) setflag[i] = 1;
}

/* ----------------------------------------------------------------------
   the settings lead the style's restart block: a tag (a negative double, which no G > 0 can be)
   and the damping form.  A block without the tag is from a plugin that predates the settings:
   its first double is G[1] (kept in legacy_G1 for read_restart) and the damping is axial.
------------------------------------------------------------------------- */

void BondCellwallNeohookean::write_restart_settings(FILE *fp)
{
  fwrite(&RESTART_SETTINGS_TAG, sizeof(double), 1, fp);
  const int d = damp + 16 * permol;    // 'permolecule yes' as a flag in the same int
  fwrite(&d, sizeof(int), 1, fp);
}

void BondCellwallNeohookean::read_restart_settings(FILE *fp)
{
  double first = RESTART_SETTINGS_TAG;
  int d = DAMP_AXIAL;
  if (comm->me == 0) {
    utils::sfread(FLERR, &first, sizeof(double), 1, fp, nullptr, error);
    if (first < 0.0) {
      if (first != RESTART_SETTINGS_TAG)
        error->one(FLERR, "Bond cellwall/neohookean: restart file has unknown settings tag {}",
                   first);
      utils::sfread(FLERR, &d, sizeof(int), 1, fp, nullptr, error);
    }
  }
  MPI_Bcast(&first, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&d, 1, MPI_INT, 0, world);
  permol = (d >= 16) ? 1 : 0;
  d -= 16 * permol;
  if (d != DAMP_AXIAL && d != DAMP_FULL)
    error->all(FLERR, "Bond cellwall/neohookean: restart file has unknown damp setting {}", d);
  damp = d;
  legacy_G1 = (first < 0.0) ? 0.0 : first;
}

void BondCellwallNeohookean::write_data(FILE *fp)
{
  // %.17g: a data file round trip reproduces every coefficient bit for bit
  for (int i = 1; i <= atom->nbondtypes; i++)
    utils::print(fp, "{} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", i, G[i], Z0[i], T0[i],
                 L0[i], beta[i], gamma[i]);
}

/* ----------------------------------------------------------------------
   elastic part only (single() has no velocities to damp)
------------------------------------------------------------------------- */

double BondCellwallNeohookean::single(int type, double rsq, int i, int /*j*/, double &fforce)
{
  const double r = std::sqrt(rsq);
  if (r == 0.0) {
    fforce = 0.0;
    return 0.0;
  }
  const double sc = shrink_on ? rest_scale_of(i) : 1.0;
  const double lam = r / (sc * L0[type]);
  fforce = -tension(type, lam) / r;
  return sc * energy_of(type, lam);
}

/* ---------------------------------------------------------------------- */

void *BondCellwallNeohookean::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "height_stretch") == 0) return (void *) &stat[S_HEIGHT_STRETCH];
  if (strcmp(str, "mean_stretch") == 0) return (void *) &stat[S_MEAN_STRETCH];
  if (strcmp(str, "mean_tension") == 0) return (void *) &stat[S_MEAN_TENSION];
  if (strcmp(str, "height") == 0) return (void *) &stat[S_HEIGHT];
  if (strcmp(str, "min_stretch") == 0) return (void *) &stat[S_MIN_STRETCH];
  if (strcmp(str, "max_stretch") == 0) return (void *) &stat[S_MAX_STRETCH];
  if (strcmp(str, "nbonds") == 0) return (void *) &stat[S_NBONDS];
  // 'permolecule yes': the number of molecule IDs (int) and each one's height stretch (dim 1,
  // index = molecule ID, 1 where the molecule has no bond of this style)
  if (strcmp(str, "nmol") == 0) return permol ? (void *) &nmol : nullptr;
  // wall contraction: the fix sets 'rest_scale_on' (int) to 1 and writes 'rest_scale' (dim 1: index 0
  // for one cell, molecule ID 1..nmol with 'permolecule yes'): the elements' rest length is s L0
  if (strcmp(str, "rest_scale_on") == 0) return (void *) &shrink_on;
  if (strcmp(str, "rest_scale") == 0) {
    dim = 1;
    if (rest_scale.empty()) rest_scale.assign(permol ? (size_t) nmol + 1 : 1, 1.0);
    return (void *) rest_scale.data();
  }
  if (strcmp(str, "height_stretch_mol") == 0) {
    dim = 1;
    return permol ? (void *) hsmol.data() : nullptr;
  }
  dim = 1;
  if (strcmp(str, "G") == 0) return (void *) G;
  if (strcmp(str, "Z0") == 0) return (void *) Z0;
  if (strcmp(str, "T0") == 0) return (void *) T0;
  if (strcmp(str, "L0") == 0) return (void *) L0;
  if (strcmp(str, "beta") == 0) return (void *) beta;
  if (strcmp(str, "gamma") == 0) return (void *) gamma;
  return nullptr;
}
