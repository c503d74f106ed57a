/* ----------------------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   angle_style cellwall/bending: wall bending stiffness, Eq. 7 of Karunasena
   et al. (2014).  See docs/styles/angle_cellwall_bending.md.
------------------------------------------------------------------------- */

#include "angle_cellwall_bending.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

AngleCellwallBending::AngleCellwallBending(LAMMPS *_lmp) :
    Angle(_lmp), kb(nullptr), theta_ref(nullptr), theta_deg(nullptr), cref(nullptr), sref(nullptr),
    peratom(nullptr), ref_index(-1)
{
  writedata = 1;
}

AngleCellwallBending::~AngleCellwallBending()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(kb);
    memory->destroy(theta_ref);
    memory->destroy(peratom);
    memory->destroy(theta_deg);
    memory->destroy(cref);
    memory->destroy(sref);
  }
}

/* ----------------------------------------------------------------------
   joint of type t whose turning angle theta has sine st and cosine ct.
   Trig-free: with s = sin(dtheta), c = cos(dtheta) (dtheta = theta - theta_ref,
   implicitly wrapped into (-pi, pi]), tan(dtheta/2) = s/(1+c) and
   E = -2 kb ln cos(dtheta/2) = kb ln(1 + tan^2(dtheta/2)) (log1p: accurate at
   small dtheta).  Beyond |dtheta| = DTHETA_CAP (cos dtheta < cos cap) the torque
   is held at its cap value and E grows linearly, so E stays the integral of the
   torque and nothing diverges as |dtheta| -> pi; E(pi) = E(-pi).
------------------------------------------------------------------------- */

void AngleCellwallBending::joint(int t, double st, double ct, double cr, double sr, int eflag, double &e,
                                 double &torque) const
{
  static const double COSCAP = std::cos(DTHETA_CAP);
  static const double TANCAP = std::tan(0.5 * DTHETA_CAP);
  const double s = st * cr - ct * sr;
  const double c = ct * cr + st * sr;
  e = 0.0;
  if (c >= COSCAP) {
    const double th = s / (1.0 + c);
    torque = kb[t] * th;
    if (eflag) e = kb[t] * std::log1p(th * th);
  } else {
    torque = (s < 0.0) ? -kb[t] * TANCAP : kb[t] * TANCAP;
    if (eflag)
      e = kb[t] * (std::log1p(TANCAP * TANCAP) + TANCAP * (std::fabs(std::atan2(s, c)) - DTHETA_CAP));
  }
}

/* ---------------------------------------------------------------------- */

void AngleCellwallBending::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  double **x = atom->x;
  double **f = atom->f;
  int **anglelist = neighbor->anglelist;
  const int nanglelist = neighbor->nanglelist;
  const int nlocal = atom->nlocal;
  const int newton_bond = force->newton_bond;

  const double *tref = ref_index >= 0 ? atom->dvector[ref_index] : nullptr;
  double f1[3], f3[3];
  for (int n = 0; n < nanglelist; n++) {
    const int i1 = anglelist[n][0];
    const int i2 = anglelist[n][1];
    const int i3 = anglelist[n][2];
    const int type = anglelist[n][3];

    // elements a = x2 - x1 and b = x3 - x2 (the neighbour lists hold closest images)
    const double ax = x[i2][0] - x[i1][0], ay = x[i2][1] - x[i1][1];
    const double bx = x[i3][0] - x[i2][0], by = x[i3][1] - x[i2][1];
    const double aa = ax * ax + ay * ay, bb = bx * bx + by * by;
    if (aa == 0.0 || bb == 0.0)
      error->one(FLERR, "Angle cellwall/bending: coincident atoms at joint {}", atom->tag[i2]);
    const double inv = 1.0 / std::sqrt(aa * bb);

    double cr = cref[type], sr = sref[type];
    if (peratom[type]) atom_reference(tref, i2, cr, sr);
    double eangle, torque;
    joint(type, (ax * by - ay * bx) * inv, (ax * bx + ay * by) * inv, cr, sr, eflag, eangle, torque);

    // F = -torque * grad(theta): |F| = torque/L, normal to each element
    f1[0] = torque * ay / aa;
    f1[1] = -torque * ax / aa;
    f1[2] = 0.0;
    f3[0] = torque * by / bb;
    f3[1] = -torque * bx / bb;
    f3[2] = 0.0;

    if (newton_bond || i1 < nlocal) {
      f[i1][0] += f1[0];
      f[i1][1] += f1[1];
    }
    if (newton_bond || i2 < nlocal) {
      f[i2][0] -= f1[0] + f3[0];
      f[i2][1] -= f1[1] + f3[1];
    }
    if (newton_bond || i3 < nlocal) {
      f[i3][0] += f3[0];
      f[i3][1] += f3[1];
    }
    if (evflag)
      ev_tally(i1, i2, i3, nlocal, newton_bond, eangle, f1, f3, -ax, -ay, 0.0, bx, by, 0.0);
  }
}

/* ---------------------------------------------------------------------- */

void AngleCellwallBending::allocate()
{
  allocated = 1;
  const int np1 = atom->nangletypes + 1;
  memory->create(kb, np1, "angle:kb");
  memory->create(theta_ref, np1, "angle:theta_ref");
  memory->create(theta_deg, np1, "angle:theta_deg");
  memory->create(cref, np1, "angle:cref");
  memory->create(sref, np1, "angle:sref");
  memory->create(peratom, np1, "angle:peratom");
  memory->create(setflag, np1, "angle:setflag");
  for (int i = 1; i < np1; i++) setflag[i] = peratom[i] = 0;
}

/* ----------------------------------------------------------------------
   cos and sin of the reference of the joint at atom j from the per-atom
   vector thetaref (degrees): a wall of any built shape rests as built
------------------------------------------------------------------------- */

void AngleCellwallBending::atom_reference(const double *tref, int j, double &cr, double &sr) const
{
  const double th = tref[j];
  if (!(std::fabs(th) < 180.0))
    error->one(FLERR, "Angle cellwall/bending: atom {} has thetaref = {} degrees; it must lie in (-180, 180)",
               atom->tag[j], th);
  const double r = th * M_PI / 180.0;
  cr = std::cos(r);
  sr = std::sin(r);
}

/* ----------------------------------------------------------------------
   angle_coeff N k_b theta_ref(degrees)
   angle_coeff N k_b atom      (each joint's reference: its middle atom's thetaref)
------------------------------------------------------------------------- */

void AngleCellwallBending::coeff(int narg, char **arg)
{
  if (narg != 3)
    error->all(FLERR, "Incorrect args for angle coefficients: expected 'angle_coeff N kb "
               "theta_ref' for angle style cellwall/bending");
  if (!allocated) allocate();

  int ilo, ihi;
  utils::bounds(FLERR, arg[0], 1, atom->nangletypes, ilo, ihi, error);
  const double kb_one = utils::numeric(FLERR, arg[1], false, lmp);
  const int atom_one = strcmp(arg[2], "atom") == 0;
  const double th_one = atom_one ? 0.0 : utils::numeric(FLERR, arg[2], false, lmp);
  if (!(kb_one >= 0.0)) error->all(FLERR, "Angle cellwall/bending: kb = {} must be >= 0", kb_one);
  if (!(std::fabs(th_one) < 180.0))
    error->all(FLERR, "Angle cellwall/bending: theta_ref = {} degrees must lie in (-180, 180)",
               th_one);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    kb[i] = kb_one;
    peratom[i] = atom_one;
    // a per-atom type keeps NaN as its type reference: restart files tell the two kinds apart
    theta_ref[i] = atom_one ? NAN : th_one * M_PI / 180.0;
    theta_deg[i] = atom_one ? NAN : th_one;
    cref[i] = atom_one ? 1.0 : std::cos(theta_ref[i]);
    sref[i] = atom_one ? 0.0 : std::sin(theta_ref[i]);
    setflag[i] = 1;
    count++;
  }
  if (count == 0) error->all(FLERR, "Incorrect args for angle coefficients");
}

void AngleCellwallBending::init_style()
{
  // the signed turning angle needs the plane's normal: the xy plane of a 2-D system
  if (domain->dimension != 2) error->all(FLERR, "Angle style cellwall/bending requires dimension 2");
  ref_index = -1;
  int any = 0;
  for (int i = 1; i <= atom->nangletypes; i++) any |= peratom[i];
  if (any) {
    int flag, cols;
    ref_index = atom->find_custom("thetaref", flag, cols);
    if (ref_index < 0 || flag != 1 || cols != 0)
      error->all(FLERR, "Angle cellwall/bending: 'angle_coeff N kb atom' takes each joint's reference from the "
                 "per-atom vector thetaref (degrees): define 'fix ID all property/atom d_thetaref ghost yes' "
                 "and give its values (the data file of a built tissue has them)");
  }
}

// LAMMPS' convention: the interior angle at the middle atom, radians
double AngleCellwallBending::equilibrium_angle(int i)
{
  // a per-atom type has no one angle: the straight joint stands for it
  return peratom[i] ? M_PI : M_PI - std::fabs(theta_ref[i]);
}

/* ---------------------------------------------------------------------- */

void AngleCellwallBending::write_restart(FILE *fp)
{
  fwrite(&kb[1], sizeof(double), atom->nangletypes, fp);
  fwrite(&theta_ref[1], sizeof(double), atom->nangletypes, fp);
}

void AngleCellwallBending::read_restart(FILE *fp)
{
  allocate();
  const int n = atom->nangletypes;
  if (comm->me == 0) {
    utils::sfread(FLERR, &kb[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &theta_ref[1], sizeof(double), n, fp, nullptr, error);
  }
  MPI_Bcast(&kb[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&theta_ref[1], n, MPI_DOUBLE, 0, world);
  for (int i = 1; i <= n; i++) {
    peratom[i] = std::isnan(theta_ref[i]) ? 1 : 0;
    theta_deg[i] = theta_ref[i] * 180.0 / M_PI;
    cref[i] = peratom[i] ? 1.0 : std::cos(theta_ref[i]);
    sref[i] = peratom[i] ? 0.0 : std::sin(theta_ref[i]);
    setflag[i] = 1;
  }
}

void AngleCellwallBending::write_data(FILE *fp)
{
  // the degrees as given (not converted back from radians), %.17g: a round trip is exact
  for (int i = 1; i <= atom->nangletypes; i++) {
    if (peratom[i]) utils::print(fp, "{} {:.17g} atom\n", i, kb[i]);
    else utils::print(fp, "{} {:.17g} {:.17g}\n", i, kb[i], theta_deg[i]);
  }
}

/* ---------------------------------------------------------------------- */

double AngleCellwallBending::single(int type, int i1, int i2, int i3)
{
  double **x = atom->x;
  double a[3] = {x[i2][0] - x[i1][0], x[i2][1] - x[i1][1], x[i2][2] - x[i1][2]};
  double b[3] = {x[i3][0] - x[i2][0], x[i3][1] - x[i2][1], x[i3][2] - x[i2][2]};
  domain->minimum_image(FLERR, a);
  domain->minimum_image(FLERR, b);
  const double aa = a[0] * a[0] + a[1] * a[1], bb = b[0] * b[0] + b[1] * b[1];
  if (aa == 0.0 || bb == 0.0) return 0.0;
  const double inv = 1.0 / std::sqrt(aa * bb);
  double cr = cref[type], sr = sref[type];
  if (peratom[type]) atom_reference(atom->dvector[ref_index], i2, cr, sr);
  double e, torque;
  joint(type, (a[0] * b[1] - a[1] * b[0]) * inv, (a[0] * b[0] + a[1] * b[1]) * inv, cr, sr, 1, e, torque);
  return e;
}

void *AngleCellwallBending::extract(const char *str, int &dim)
{
  dim = 1;
  if (strcmp(str, "kb") == 0) return (void *) kb;
  if (strcmp(str, "theta_ref") == 0) return (void *) theta_ref;
  return nullptr;
}
