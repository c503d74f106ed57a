/* ----------------------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   pair_style cellwall/lj: wall-fluid and wall-wall contacts, Eq. 5-6 of
   Karunasena et al. (2014), with optional virtual particles at the midpoints
   of wall elements, or the elements themselves pushing along their normals
   (virtual segment).  See docs/styles/pair_cellwall_lj.md.
------------------------------------------------------------------------- */

#include "pair_cellwall_lj.h"

#include "fix_cellwall_ref.h"

#include "atom.h"
#include "bond.h"
#include "cellsph_gather.h"
#include "cellsph_neigh.h"
#include "comm.h"
#include "compute.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

using namespace LAMMPS_NS;

namespace {
// phi(s) = (r0/s)^4/4 - (r0/s)^8/8: d phi/ds = [(r0/s)^8 - (r0/s)^4]/s, phi(r0) = 1/8
inline double phi_q4(double q4)    // phi from q4 = (r0/s)^4
{
  return 0.25 * q4 - 0.125 * q4 * q4;
}
inline double phi(double r0, double r)
{
  const double q2 = (r0 * r0) / (r * r);
  return phi_q4(q2 * q2);
}

// The contact law with repulsion reference a and attraction reference b >= a: repulsion
// F = f0r [(a/r)^8 - (a/r)^4] / r for r <= a, no force for a < r <= b, attraction
// F = f0a [(b/r)^8 - (b/r)^4] / r for b < r < cut if att; fr = F/r (> 0 repulsive), from rsq = r^2
// alone: one division and no square root, as F/r is what a pair force needs.
// Returns U(r) = integral_r^cut F ds (continuous; zero beyond cut).
// With energy = false only fr is computed (the energy's divisions are skipped) and 0 returned.
inline double contact_law(double f0r, double f0a, double a, double b, double cut, bool att, double rsq,
                          double &fr, bool energy = true)
{
  const double asq = a * a;
  if (rsq <= asq) {
    const double rinv2 = 1.0 / rsq;
    const double q2 = asq * rinv2;
    const double q4 = q2 * q2;
    fr = f0r * (q4 * q4 - q4) * rinv2;
    if (!energy) return 0.0;
    const double well = att ? f0a * (phi(b, cut) - 0.125) : 0.0;    // U at r = b (< 0)
    return f0r * (0.125 - phi_q4(q4)) + well;
  }
  const double bsq = b * b;
  if (att && rsq > bsq && rsq < cut * cut) {
    const double rinv2 = 1.0 / rsq;
    const double q2 = bsq * rinv2;
    const double q4 = q2 * q2;
    fr = f0a * (q4 * q4 - q4) * rinv2;
    return energy ? f0a * (phi(b, cut) - phi_q4(q4)) : 0.0;
  }
  fr = 0.0;
  return (energy && att && rsq <= bsq) ? f0a * (phi(b, cut) - 0.125) : 0.0;
}

// the vector (dx, dy, dz) from the midpoint of element (w, p) to atom o; returns its square, and in esq the
// element's squared length
inline double midpoint_delta(double *const *x, int w, int p, int o, double &dx, double &dy, double &dz, double &esq)
{
  const double ex = x[p][0] - x[w][0], ey = x[p][1] - x[w][1], ez = x[p][2] - x[w][2];
  const double mx = x[w][0] + 0.5 * ex, my = x[w][1] + 0.5 * ey, mz = x[w][2] + 0.5 * ez;
  dx = x[o][0] - mx;
  dy = x[o][1] - my;
  dz = x[o][2] - mz;
  esq = ex * ex + ey * ey + ez * ez;
  return dx * dx + dy * dy + dz * dz;
}

// the midpoint's law at distance d (dsq = d^2): repulsion below av, and with vatt the attraction beyond a up
// to ca; fv = F/d (> 0 repulsive), the energy into *e if e is given.  false: the midpoint exerts nothing
// (beyond av, no attraction)
inline bool midpoint_law(bool vatt, double f0, double f0a, double av, double a, double ca, double d, double dsq,
                         double &fv, double *e)
{
  if (vatt) {
    const double en = contact_law(f0, f0a, av, a, ca, true, dsq, fv, e != nullptr);
    if (e) *e = en;
    return true;
  }
  if (d > av) return false;
  const double q2 = (av * av) / dsq;
  const double q4 = q2 * q2;
  fv = f0 * (q4 * q4 - q4) / dsq;
  if (e) *e = f0 * (0.125 - phi(av, d));
  return true;
}

// 'virtual segment': atom o against the line of element (w, p), weighted by a smooth bump of o's
// projection t along the element: s(t) = S(t + 1/2) for t < 1/2, S(3/2 - t) beyond, S(x) = 3x^2 - 2x^3,
// zero outside -1/2 < t < 3/2.  The bumps of a straight wall's elements sum to 1, so a flat wall pushes
// normal to itself wherever o is.  U = s(t) u(d), d the distance from o to the element's line, u the
// contact law (repulsion below a, attraction beyond a up to ca if att).  wellcut = phi(a, ca) with att
// (the caller's, once per type pair), else 1/8.  fo, fp: the forces on o and p (the force on w is
// -(fo + fp)); e the energy, v the virial tensor.  false: nothing within reach.  Two divisions and no
// square root: the law needs d only as d^2 (F/d = f0 [(a/d)^8 - (a/d)^4] / d^2)
// segment_force_e: the same with the element's e, |e|^2 and 1/|e|^2 given (PairCellwallLJ::Element)
inline bool segment_force_e(double *const *x, int w, int o, double ex, double ey, double ez, double esq,
                            double einv, double f0, double f0a, double a, double ca, bool att, double wellcut,
                            double reach, double fo[3], double fp[3], double &e, double v[6])
{
  const double qx = x[o][0] - x[w][0], qy = x[o][1] - x[w][1], qz = x[o][2] - x[w][2];
  const double qe = qx * ex + qy * ey + qz * ez;
  // one test of "-1/2 < t < 3/2 and d < reach" without a division (d^2 |e|^2 = |q|^2 |e|^2 - (q.e)^2,
  // 1e-9 loose so that it never drops a pair the exact tests below keep): most candidates miss, in a
  // pattern the branch predictor does not learn in a large system, so one branch instead of three
  const double qq = qx * qx + qy * qy + qz * qz;
  // (a sum of the three, as the compiler splits a && or & chain into three branches again)
  const int within = (int) (qe > -0.5 * esq) + (int) (qe < 1.5 * esq) +
      (int) (qq * esq - qe * qe < (1.0 + 1e-9) * (reach * reach) * esq);
  if (within != 3) return false;
  const double t = qe * einv;
  const double dx = qx - t * ex, dy = qy - t * ey, dz = qz - t * ez;
  const double dsq = dx * dx + dy * dy + dz * dz;
  if (dsq >= reach * reach || dsq == 0.0) return false;
  const double asq = a * a;
  const bool repel = dsq <= asq;
  if (!repel && !(att && dsq < ca * ca)) return false;
  // the contact law over d, and its energy U(d) = integral_d^ca F (repulsion or attraction written as
  // selects: which one applies is again a data pattern)
  const double dinv2 = 1.0 / dsq;
  const double q2 = asq * dinv2;
  const double q4 = q2 * q2;
  const double ph = phi_q4(q4);    // phi(a, d)
  const double ur = f0 * (0.125 - ph) + (att ? f0a * (wellcut - 0.125) : 0.0), ua = f0a * (wellcut - ph);
  const double fd = (repel ? f0 : f0a) * (q4 * q4 - q4) * dinv2;    // F/d
  const double u = repel ? ur : ua;                                  // U
  const bool low = t < 0.5;
  const double xx = low ? t + 0.5 : 1.5 - t;
  const double sw = xx * xx * (3.0 - 2.0 * xx);
  const double dsw = (low ? 6.0 : -6.0) * xx * (1.0 - xx);
  const double fn = sw * fd;
  const double g = u * dsw * einv;
  fo[0] = fn * dx - g * ex;
  fo[1] = fn * dy - g * ey;
  fo[2] = fn * dz - g * ez;
  fp[0] = -fn * t * dx - g * (qx - 2.0 * t * ex);
  fp[1] = -fn * t * dy - g * (qy - 2.0 * t * ey);
  fp[2] = -fn * t * dz - g * (qz - 2.0 * t * ez);
  e = sw * u;
  v[0] = qx * fo[0] + ex * fp[0];
  v[1] = qy * fo[1] + ey * fp[1];
  v[2] = qz * fo[2] + ez * fp[2];
  v[3] = qx * fo[1] + ex * fp[1];
  v[4] = qx * fo[2] + ex * fp[2];
  v[5] = qy * fo[2] + ey * fp[2];
  return true;
}

inline bool segment_force(double *const *x, int w, int p, int o, double f0, double f0a, double a, double ca,
                          bool att, double wellcut, double reach, double fo[3], double fp[3], double &e, double v[6],
                          double &esq)
{
  const double ex = x[p][0] - x[w][0], ey = x[p][1] - x[w][1], ez = x[p][2] - x[w][2];
  esq = ex * ex + ey * ey + ez * ez;
  return segment_force_e(x, w, o, ex, ey, ez, esq, 1.0 / esq, f0, f0a, a, ca, att, wellcut, reach, fo, fp, e, v);
}
}    // namespace

/* ---------------------------------------------------------------------- */

PairCellwallLJ::PairCellwallLJ(LAMMPS *_lmp) : Pair(_lmp), cut_global(0.0), virtual_flag(0), wall_seg(0), vmaxp(1)
{
  writedata = 1;
  restartinfo = 1;
  f0rep = f0att = r0 = r0v = cut_att = cut = nullptr;
  reset_settings();
  ref_ready = 0;
  fix_ref = nullptr;
  cut_scale = 1.0;
  hcut_h = hcut_hmax = nullptr;
  lmax = 0.0;
  unlisted12 = 0;
  rvmaxp = 1;
  load_geom = nullptr;
  nextra = 3;    // pvector: the wall load of the direct, virtual and wall-wall contacts
  pvector = new double[nextra];
  for (int k = 0; k < nextra; k++) pvector[k] = 0.0;
}

PairCellwallLJ::~PairCellwallLJ()
{
  delete[] pvector;
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(f0rep);
    memory->destroy(f0att);
    memory->destroy(r0);
    memory->destroy(r0v);
    memory->destroy(cut_att);
    memory->destroy(cut);
  }
}

/* ----------------------------------------------------------------------
   F/r (fr, > 0 repulsive) of the direct law at squared distance rsq for the
   type pair (i,j), without its repulsion if !repel; returns the energy U(r) = integral_r^cut F ds
------------------------------------------------------------------------- */

double PairCellwallLJ::pair_force(int i, int j, double rsq, double &fr, bool energy, bool repel) const
{
  const double a = r0[i][j];
  const double ca = cut_att[i][j] * cut_scale;
  return contact_law(repel ? f0rep[i][j] : 0.0, f0att[i][j], a, a, ca, f0att[i][j] > 0.0 && ca > a, rsq, fr,
                     energy);
}

/* ----------------------------------------------------------------------
   the law of a pair of unlike types under 'ref' whose reference distance is
   rr (< 0: the pair has none; it was not within refcut when recorded):
   repulsion below min(rr, r0) ('ref repel'; r0 otherwise), attraction only
   for recorded pairs and only beyond max(rr, repulsion reach) ('ref
   attract'; the global band beyond r0 otherwise)
------------------------------------------------------------------------- */

double PairCellwallLJ::pair_force_ref(int i, int j, double rsq, double rr, double &fr, bool energy) const
{
  const bool known = rr > 0.0;
  double a = r0[i][j], b = r0[i][j];
  if ((ref_mode & REF_REP) && known) a = std::min(std::max(rr, refmin), a);
  bool att = f0att[i][j] > 0.0;
  if (ref_mode & REF_ATT) {
    att = att && known;
    b = known ? std::max(rr, a) : a;
  } else
    b = std::max(b, a);
  const double ca = cut_att[i][j] * cut_scale;
  att = att && ca > b;
  return contact_law(f0rep[i][j], f0att[i][j], a, b, ca, att, rsq, fr, energy);
}

/* ---------------------------------------------------------------------- */

void PairCellwallLJ::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  double **x = atom->x;
  double **f = atom->f;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const double *special_lj = force->special_lj;

  const int inum = list->inum;
  const int *ilist = list->ilist;
  int **firstneigh = list->firstneigh;

  for (int k = 0; k < nextra; k++) pvector[k] = 0.0;
  if (hcut_h0 > 0.0) cut_scale = *hcut_h / hcut_h0;
  if (virtual_flag) find_partners();
  if (ref_mode && !ref_ready) record_partners();
  if (neighbor->ncalls != sorted_build) sort_neighbours();
  // most steps need the forces alone: the lean loop gives the same forces, bit for bit
  if (!evflag && !ref_mode && newton_pair) {
    if (virtual_flag) {
      if (seg_flag) {
        if (permol) eval_forces<1, 1, 1>();
        else eval_forces<1, 0, 1>();
      } else {
        if (permol) eval_forces<1, 1, 0>();
        else eval_forces<1, 0, 0>();
      }
    } else {
      if (permol) eval_forces<0, 1, 0>();
      else eval_forces<0, 0, 0>();
    }
    return;
  }
  const tagint *tag = atom->tag;
  // 'permolecule yes': atoms of unlike types (fluid and wall) meet only within one molecule (cell);
  // sort_neighbours put the pairs of two cells past nlive
  // the load split is read only through compute pair, which asks for the energy on its steps:
  // on the other steps it is not summed
  load_now = load_type && eflag_global;
  if (load_now) {
    // the centroid of this step's wall polygon (the fluid fix usually has it evaluated already)
    if (load_geom->invoked_vector != update->ntimestep) {
      load_geom->compute_vector();
      load_geom->invoked_flag |= Compute::INVOKED_VECTOR;
    }
    // the radial direction of each wall atom once per step, not once per contact
    const double cx = load_geom->vector[6], cy = load_geom->vector[7];
    const int nall = nlocal + atom->nghost;
    if ((int) load_u.size() < 2 * nall) load_u.resize(2 * nall);
    for (int a = 0; a < nall; a++) {
      double ux = 0.0, uy = 0.0;
      if (type[a] == load_type) {
        const double dx = x[a][0] - cx, dy = x[a][1] - cy;
        const double d = std::sqrt(dx * dx + dy * dy);
        if (d > 0.0) {
          ux = dx / (d * 2.0 * M_PI);
          uy = dy / (d * 2.0 * M_PI);
        }
      }
      load_u[2 * a] = ux;
      load_u[2 * a + 1] = uy;
    }
  }

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xtmp = x[i][0], ytmp = x[i][1], ztmp = x[i][2];
    const int itype = type[i];
    const int *jlist = firstneigh[i];
    const int jnum = nlive[i];    // the neighbours that can interact (sort_neighbours)

    for (int jj = 0; jj < jnum; jj++) {
      int j = jlist[jj];
      const double factor_lj = special_lj[sbmask(j)];
      j &= NEIGHMASK;
      const int jtype = type[j];
      const double delx = xtmp - x[j][0];
      const double dely = ytmp - x[j][1];
      const double delz = ztmp - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      if (rsq >= cutsq[itype][jtype]) continue;
      const double r = std::sqrt(rsq);

      // direct contact of the pair ('virtual segment': unlike types keep only its attraction, and with
      // segment/attract nothing: the elements carry the rest)
      const bool like = (itype == jtype);
      const bool segpair = seg_flag && (!like || wall_seg);
      if (factor_lj > 0.0 && rsq > 0.0 && !(segpair && virtual_att && !like)) {
        double fr;
        double evdwl = segpair ? pair_force(itype, jtype, rsq, fr, eflag, false)
            : (ref_mode && itype != jtype)
            ? pair_force_ref(itype, jtype, rsq, fix_ref->find(i, tag[j]), fr, eflag)
            : pair_force(itype, jtype, rsq, fr, eflag);
        if (fr != 0.0 || evdwl != 0.0) {
          const double fpair = factor_lj * fr;
          f[i][0] += delx * fpair;
          f[i][1] += dely * fpair;
          f[i][2] += delz * fpair;
          if (newton_pair || j < nlocal) {
            f[j][0] -= delx * fpair;
            f[j][1] -= dely * fpair;
            f[j][2] -= delz * fpair;
          }
          if (eflag) evdwl *= factor_lj;
          if (evflag) ev_tally(i, j, nlocal, newton_pair, evdwl, 0.0, fpair, delx, dely, delz);
          if (load_now) {
            // each listed pair once over all ranks (newton on): both of its atoms count here
            const int kind = (itype == jtype) ? 2 : 0;
            add_load(kind, i, delx * fpair, dely * fpair);
            add_load(kind, j, -delx * fpair, -dely * fpair);
          }
        }
      }

      // virtual particles at the element midpoints (Section 2.4) repel atoms of other types
      if (virtual_flag && (!like || (wall_seg && f0rep[itype][jtype] > 0.0)) &&
          (f0rep[itype][jtype] > 0.0 || virtual_att))
        virtual_contacts(i, j, itype, jtype, r, eflag, false);
    }
  }

  if (vflag_fdotr) virial_fdotr_compute();
}

/* ----------------------------------------------------------------------
   once per neighbour build: each atom's neighbours in order of distance
   over the pair's cut-off (r^2 / cutsq; with 'permolecule yes' the fluid-wall
   pairs of two cells last, as they never interact), so that the loops'
   cut-off test is true for a run of neighbours and false after it.  In list
   order its outcome is a random pattern that the branch predictor learns
   only in a small system that repeats it every step.  A permutation of each
   atom's list, harmless to any other reader of it.
------------------------------------------------------------------------- */

void PairCellwallLJ::sort_neighbours()
{
  double **x = atom->x;
  const int *type = atom->type;
  const tagint *molecule = permol ? atom->molecule : nullptr;
  if ((int) nlive.size() < atom->nlocal) nlive.resize(atom->nlocal);
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int itype = type[i];
    int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    if (jnum > (int) sortkey.size()) sortkey.resize(jnum);
    double *key = sortkey.data();
    int live = 0;
    for (int jj = 0; jj < jnum; jj++) {
      const int jfull = jlist[jj];
      const int j = jfull & NEIGHMASK;
      const int jtype = type[j];
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      const double csq = cutsq[itype][jtype];
      const double k = ((molecule && itype != jtype && molecule[j] != molecule[i]) || !(csq > 0.0))
          ? HUGE_VAL : (dx * dx + dy * dy + dz * dz) / csq;
      live += (k != HUGE_VAL);
      Cellsph::insert_by_key(jlist, key, jj, jfull, k);
    }
    nlive[i] = live;
  }
  sorted_build = neighbor->ncalls;
}

/* ----------------------------------------------------------------------
   the forces of compute() without energy, virial, load or references: the
   same operations in the same order (so the same bits), with each type
   pair's coefficients gathered once and atom i's force summed in registers.
   Needs newton_pair on.  Atom i is never the partner p of a midpoint met
   through one of its own pairs (p has the wall's type, i the other's), so
   every force on i within its loop is a direct or a midpoint term of i.
------------------------------------------------------------------------- */

template <int VIRT, int PERMOL, int SEG> void PairCellwallLJ::eval_forces()
{
  const bool segatt = SEG && virtual_att;    // segment/attract: unlike types have no direct contact
  const double lmaxsq = lmax * lmax;
  double **x = atom->x;
  double **f = atom->f;
  const int *type = atom->type;
  const tagint *tag = atom->tag;
  const tagint *molecule = atom->molecule;
  const double *special_lj = force->special_lj;
  const int ntypes = atom->ntypes;
  const int nt1 = ntypes + 1;
  const int inum = list->inum;
  const int *ilist = list->ilist;
  int **firstneigh = list->firstneigh;
  const bigint ntagv = (bigint) vstart.size() - 1;
  const bigint ntagr = (bigint) rvstart.size() - 1;    // wallseg's elements by their higher ID

  tcoef.resize((size_t) nt1 * nt1);
  for (int it = 1; it <= ntypes; it++)
    for (int jt = 1; jt <= ntypes; jt++) {
      TypeCoef &c = tcoef[(size_t) it * nt1 + jt];
      c.cutsq = cutsq[it][jt];
      c.f0r = f0rep[it][jt];
      c.f0a = f0att[it][jt];
      c.a = r0[it][jt];
      c.asq = c.a * c.a;
      c.ca = cut_att[it][jt] * cut_scale;
      c.att = (c.f0a > 0.0 && c.ca > c.a) ? 1 : 0;
      c.virt = (VIRT && (it != jt || (SEG && wall_seg && c.f0r > 0.0)) && (c.f0r > 0.0 || virtual_att)) ? 1 : 0;
      c.va = r0v[it][jt];
      c.vatt = (virtual_att && c.f0a > 0.0 && c.ca > c.va) ? 1 : 0;
      const double reach = c.vatt ? c.ca : c.va;
      c.vlim = seg_reach(reach);
      c.vlimsq = c.vlim * c.vlim;
      c.casq = c.ca * c.ca;
      c.vreachsq = reach * reach;
      c.wellcut = c.vatt ? phi(c.va, c.ca) : 0.125;
    }

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xtmp = x[i][0], ytmp = x[i][1], ztmp = x[i][2];
    double fxi = f[i][0], fyi = f[i][1], fzi = f[i][2];
    const int itype = type[i];
    const TypeCoef *crow = &tcoef[(size_t) itype * nt1];
    const int *jlist = firstneigh[i];
    const int jnum = nlive[i];    // the neighbours that can interact (sort_neighbours)

    for (int jj = 0; jj < jnum; jj++) {
      int j = jlist[jj];
      const double factor_lj = special_lj[sbmask(j)];
      j &= NEIGHMASK;
      const int jtype = type[j];
      const double delx = xtmp - x[j][0];
      const double dely = ytmp - x[j][1];
      const double delz = ztmp - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const TypeCoef &c = crow[jtype];
      if (rsq >= c.cutsq) continue;

      // direct contact (contact_law with b = a, no energy, the same operations); 'virtual segment':
      // unlike types repel through the elements only (and with segment/attract attract through them too)
      const bool like = (itype == jtype);
      const bool segpair = SEG && (!like || wall_seg);
      if (factor_lj > 0.0 && rsq > 0.0 && !(segpair && segatt && !like)) {
        double fr = 0.0;
        if (rsq <= c.asq) {
          if (!segpair) {
            const double rinv2 = 1.0 / rsq;
            const double q2 = c.asq * rinv2;
            const double q4 = q2 * q2;
            fr = c.f0r * (q4 * q4 - q4) * rinv2;
          }
        } else if (c.att && rsq < c.casq) {
          const double rinv2 = 1.0 / rsq;
          const double q2 = c.asq * rinv2;
          const double q4 = q2 * q2;
          fr = c.f0a * (q4 * q4 - q4) * rinv2;
        }
        if (fr != 0.0) {
          const double fpair = factor_lj * fr;
          fxi += delx * fpair;
          fyi += dely * fpair;
          fzi += delz * fpair;
          f[j][0] -= delx * fpair;
          f[j][1] -= dely * fpair;
          f[j][2] -= delz * fpair;
        }
      }

      // virtual midpoints (virtual_contacts without energy or references)
      if (!VIRT || !c.virt || rsq >= c.vlimsq) continue;
      for (int side = 0; side < 2; side++) {
        const int w = side ? j : i;
        const int o = side ? i : j;
        const tagint tw = tag[w];
        if (tw < 0) continue;
        // the elements with w as their lower end (none for an ID beyond the table)
        const bigint m0 = (tw <= ntagv - 1) ? vstart[tw] : 0, m1 = (tw <= ntagv - 1) ? vstart[tw + 1] : 0;
        // wallseg: every element of w ends at w, so none acts on a bond partner of w (one search, not one per element)
        if (SEG && like && bonded(tag[o], tw)) continue;
        for (bigint m = m0; m < m1; m++) {
          const int p = vpidx[(size_t) w * vmaxp + (size_t) (m - m0)];
          if (p < 0) continue;
          if (type[p] != type[w]) continue;
          if (PERMOL && molecule[p] != molecule[w]) continue;
          if (SEG && like && (tag[o] == tag[p] || bonded(tag[o], tag[p]))) continue;
          if (SEG) {
            const Element &el = velem[(size_t) w * vmaxp + (size_t) (m - m0)];
            if (el.esq > lmaxsq)
              error->one(FLERR, "Pair cellwall/lj virtual: element {}-{} is longer than {} = "
                         "1.5 x the bond equilibrium length", tw, vpartner[m], lmax);
            // o within reach of the line and its projection within -1/2 < t < 3/2 needs
            // |o - w|^2 < reach^2 + (3/2)^2 |e|^2 (rsq is |o - w|^2, of either sign): a third of the
            // listed candidates fail this one test (loose by 2e-9, so it drops none that hits)
            if (rsq >= (c.vreachsq + 2.25 * el.esq) * (1.0 + 2e-9)) continue;
            double fo[3], fpp[3], e, v[6];
            const bool hit = segment_force_e(x, w, o, el.ex, el.ey, el.ez, el.esq, el.einv, c.f0r, c.f0a, c.va,
                                             c.ca, c.vatt, c.wellcut, c.vatt ? c.ca : c.va, fo, fpp, e, v);
            if (!hit) continue;
            if (side) {    // o = i
              fxi += fo[0];
              fyi += fo[1];
              fzi += fo[2];
              f[w][0] -= fo[0] + fpp[0];
              f[w][1] -= fo[1] + fpp[1];
              f[w][2] -= fo[2] + fpp[2];
            } else {    // w = i
              f[o][0] += fo[0];
              f[o][1] += fo[1];
              f[o][2] += fo[2];
              fxi -= fo[0] + fpp[0];
              fyi -= fo[1] + fpp[1];
              fzi -= fo[2] + fpp[2];
            }
            f[p][0] += fpp[0];
            f[p][1] += fpp[1];
            f[p][2] += fpp[2];
            continue;
          }
          double dx, dy, dz, esq;
          const double dsq = midpoint_delta(x, w, p, o, dx, dy, dz, esq);
          if (dsq >= c.vreachsq || dsq == 0.0) continue;
          if (esq > lmax * lmax)
            error->one(FLERR, "Pair cellwall/lj virtual: element {}-{} is longer than {} = "
                       "1.5 x the bond equilibrium length", tw, vpartner[m], lmax);
          const double d = std::sqrt(dsq);
          double fv;
          if (!midpoint_law(c.vatt, c.f0r, c.f0a, c.va, c.va, c.ca, d, dsq, fv, nullptr)) continue;
          const double fx = dx * fv, fy = dy * fv, fz = dz * fv;
          if (side) {    // o = i
            fxi += fx;
            fyi += fy;
            fzi += fz;
            f[w][0] -= 0.5 * fx;
            f[w][1] -= 0.5 * fy;
            f[w][2] -= 0.5 * fz;
          } else {    // w = i
            f[o][0] += fx;
            f[o][1] += fy;
            f[o][2] += fz;
            fxi -= 0.5 * fx;
            fyi -= 0.5 * fy;
            fzi -= 0.5 * fz;
          }
          f[p][0] -= 0.5 * fx;
          f[p][1] -= 0.5 * fy;
          f[p][2] -= 0.5 * fz;
        }
        // wallseg: the elements (q, w) whose lower end q is bonded to o by a non-element bond (a
        // lamella), so that the pair (o, q) is not listed: met here, through (o, w)
        if (!(SEG && like && unlisted12) || tw > ntagr - 1) continue;
        for (bigint m = rvstart[tw]; m < rvstart[tw + 1]; m++) {
          const int q = rvpidx[(size_t) w * rvmaxp + (size_t) (m - rvstart[tw])];
          if (q < 0 || type[q] != type[w]) continue;
          if (PERMOL && molecule[q] != molecule[w]) continue;
          if (tag[o] == tag[q] || bonded(tag[o], tag[q]) || !unlisted(tag[o], tag[q])) continue;
          double fo[3], fpp[3], e, v[6], esq;
          const bool hit =
              segment_force(x, q, w, o, c.f0r, c.f0a, c.va, c.ca, c.vatt, c.wellcut, c.vatt ? c.ca : c.va, fo, fpp, e,
                            v, esq);
          if (esq > lmaxsq)
            error->one(FLERR, "Pair cellwall/lj virtual: element {}-{} is longer than {} = "
                       "1.5 x the bond equilibrium length", rvpartner[m], tw, lmax);
          if (!hit) continue;
          if (side) {    // o = i
            fxi += fo[0];
            fyi += fo[1];
            fzi += fo[2];
            f[w][0] += fpp[0];
            f[w][1] += fpp[1];
            f[w][2] += fpp[2];
          } else {    // w = i
            f[o][0] += fo[0];
            f[o][1] += fo[1];
            f[o][2] += fo[2];
            fxi += fpp[0];
            fyi += fpp[1];
            fzi += fpp[2];
          }
          f[q][0] -= fo[0] + fpp[0];
          f[q][1] -= fo[1] + fpp[1];
          f[q][2] -= fo[2] + fpp[2];
        }
      }
    }
    f[i][0] = fxi;
    f[i][1] = fyi;
    f[i][2] = fzi;
  }
}

/* ----------------------------------------------------------------------
   'virtual yes': for every local and ghost atom, the closest image of each of
   its element partners (the IDs of vpartner), once per step
------------------------------------------------------------------------- */

void PairCellwallLJ::find_partners()
{
  const int nall = atom->nlocal + atom->nghost;
  const tagint *tag = atom->tag;
  const bigint ntagv = (bigint) vstart.size() - 1;
  double **x = atom->x;
  vpidx.assign((size_t) nall * vmaxp, -1);
  if (seg_flag) velem.resize((size_t) nall * vmaxp);
  for (int a = 0; a < nall; a++) {
    const tagint t = tag[a];
    if (t < 0 || t > ntagv - 1) continue;
    for (bigint m = vstart[t]; m < vstart[t + 1]; m++) {
      int p = atom->map(vpartner[m]);
      if (p < 0) continue;
      p = domain->closest_image(a, p);
      const size_t k = (size_t) a * vmaxp + (size_t) (m - vstart[t]);
      vpidx[k] = p;
      if (seg_flag) {
        Element &el = velem[k];
        el.ex = x[p][0] - x[a][0];
        el.ey = x[p][1] - x[a][1];
        el.ez = x[p][2] - x[a][2];
        el.esq = el.ex * el.ex + el.ey * el.ey + el.ez * el.ez;
        el.einv = 1.0 / el.esq;
      }
    }
  }
  if (!wall_seg || !unlisted12) return;
  const bigint ntagr = (bigint) rvstart.size() - 1;
  rvpidx.assign((size_t) nall * rvmaxp, -1);
  for (int a = 0; a < nall; a++) {
    const tagint t = tag[a];
    if (t < 0 || t > ntagr - 1) continue;
    for (bigint m = rvstart[t]; m < rvstart[t + 1]; m++) {
      const int q = atom->map(rvpartner[m]);
      if (q >= 0) rvpidx[(size_t) a * rvmaxp + (size_t) (m - rvstart[t])] = domain->closest_image(a, q);
    }
  }
}

/* ----------------------------------------------------------------------
   wall-load diagnostic: the outward radial component of force (fx, fy) on
   an atom of the load type, divided by 2 pi: summed over a ring under a
   uniform radial load it is the hoop tension that load needs (F_e = P r Z)
------------------------------------------------------------------------- */

void PairCellwallLJ::add_load(int kind, int a, double fx, double fy)
{
  // load_u is zero for atoms of other types
  pvector[kind] += fx * load_u[2 * a] + fy * load_u[2 * a + 1];
}

/* ----------------------------------------------------------------------
   virtual particles of the listed pair (i, j) of types itype != jtype at
   distance r: the midpoint of element (w, p) with tag[w] < tag[p] and
   type[p] = type[w] repels atom o of the other type.  Each (o, element) is
   met exactly once: through the one listing of the pair (o, w) with w the
   lower-ID end.  The midpoint's force, energy and virial are shared equally
   by w and p.
------------------------------------------------------------------------- */

void PairCellwallLJ::virtual_contacts(int i, int j, int itype, int jtype, double r, int eflag, bool record)
{
  const double a = r0v[itype][jtype];
  // 'virtual attract': the midpoint also attracts beyond r0v, up to the pair's attraction cut-off
  const double f0a = f0att[itype][jtype], ca = cut_att[itype][jtype] * cut_scale;
  const bool vatt = virtual_att && f0a > 0.0 && ca > a;
  const double reach = vatt ? ca : a;
  // a midpoint within reach of o needs |o - w| < reach + lmax/2 (an element: seg_reach)
  if (r >= seg_reach(reach)) return;
  const double wellcut = vatt ? phi(a, ca) : 0.125;    // the segment law's U at d = a

  double **x = atom->x;
  double **f = atom->f;
  const int *type = atom->type;
  const tagint *tag = atom->tag;
  const bigint ntagv = (bigint) vstart.size() - 1;
  const double f0 = f0rep[itype][jtype];
  // 'wallseg': a wall atom against another wall's element (kind 2 of the load split, the wall-wall's)
  const bool like = (itype == jtype);
  const int kind = like ? 2 : 1;

  for (int side = 0; side < 2; side++) {
    const int w = side ? j : i;
    const int o = side ? i : j;
    const tagint tw = tag[w];
    if (tw < 0) continue;
    // the elements with w as their lower end (none for an ID beyond the table)
    const bigint m0 = (tw <= ntagv - 1) ? vstart[tw] : 0, m1 = (tw <= ntagv - 1) ? vstart[tw + 1] : 0;
    // 'wallseg': no contact with an element that ends at o or at one of o's bond partners (w ends every
    // element of this loop: tested once)
    if (like && bonded(tag[o], tw)) continue;
    for (bigint m = m0; m < m1; m++) {
      const int p = vpidx[(size_t) w * vmaxp + (size_t) (m - m0)];
      if (p < 0) continue;    // not within the ghost cut-off: its midpoint is out of range
      if (type[p] != type[w]) continue;
      // 'permolecule yes': a bond between two cells (the middle lamella) is no wall element
      if (permol && atom->molecule[p] != atom->molecule[w]) continue;
      if (like && (tag[o] == tag[p] || bonded(tag[o], tag[p]))) continue;
      if (seg_flag) {
        double fo[3], fpp[3], e, v[6], esq;
        const bool hit = segment_force(x, w, p, o, f0, f0a, a, ca, vatt, wellcut, reach, fo, fpp, e, v, esq);
        if (esq > lmax * lmax)
          error->one(FLERR, "Pair cellwall/lj virtual: element {}-{} is longer than {} = "
                     "1.5 x the bond equilibrium length", tw, vpartner[m], lmax);
        if (!hit) continue;
        for (int k = 0; k < 3; k++) {
          f[o][k] += fo[k];
          f[w][k] -= fo[k] + fpp[k];
          f[p][k] += fpp[k];
        }
        if (load_now) {
          add_load(kind, w, -(fo[0] + fpp[0]), -(fo[1] + fpp[1]));
          add_load(kind, p, fpp[0], fpp[1]);
          if (like) add_load(kind, o, fo[0], fo[1]);
        }
        if (evflag) tally_element(o, w, p, e, v);
        continue;
      }
      double dx, dy, dz, esq;
      const double dsq = midpoint_delta(x, w, p, o, dx, dy, dz, esq);
      if (dsq >= reach * reach || dsq == 0.0) continue;
      // the pair (o, w) is listed only while |o - w| < reach + lmax/2 (+ skin)
      if (esq > lmax * lmax)
        error->one(FLERR, "Pair cellwall/lj virtual: element {}-{} is longer than {} = "
                   "1.5 x the bond equilibrium length", tw, vpartner[m], lmax);
      const double d = std::sqrt(dsq);
      // 'ref repel|both': each (atom, element) within r0v at the start is recorded with its distance,
      // in the store of o under the element's key and in the store of w under o's key, so that the
      // rank computing the pair reads it from its local atom (w on side 0, o on side 1)
      const tagint keyo = -2 * (tagint) (m + 1);
      const tagint keyw = -(2 * (4 * tag[o] + (tagint) (m - vstart[tw])) + 1);
      if (record) {
        if (d < a) {
          fix_ref->add(o, keyo, d);
          fix_ref->add(w, keyw, d);
        }
        continue;
      }
      double av = a;    // the repulsion's reference
      if ((ref_mode & REF_REP) && ref_virtual) {
        const double d0 = side ? fix_ref->find(o, keyo) : fix_ref->find(w, keyw);
        if (d0 > 0.0) av = std::min(std::max(d0, refmin), a);
      }
      double fv, e = 0.0;    // F/d and the energy
      if (!midpoint_law(vatt, f0, f0a, av, a, ca, d, dsq, fv, eflag ? &e : nullptr)) continue;
      const double fx = dx * fv, fy = dy * fv, fz = dz * fv;
      f[o][0] += fx;
      f[o][1] += fy;
      f[o][2] += fz;
      f[w][0] -= 0.5 * fx;
      f[w][1] -= 0.5 * fy;
      f[w][2] -= 0.5 * fz;
      f[p][0] -= 0.5 * fx;
      f[p][1] -= 0.5 * fy;
      f[p][2] -= 0.5 * fz;
      if (load_now) {
        add_load(1, w, -0.5 * fx, -0.5 * fy);
        add_load(1, p, -0.5 * fx, -0.5 * fy);
      }
      if (evflag) {
        // like a pair (o, midpoint); the midpoint's share split between w and p
        const double v[6] = {dx * fx, dy * fy, dz * fz, dx * fy, dx * fz, dy * fz};
        tally_element(o, w, p, e, v);
      }
    }
    // 'wallseg': the elements (q, w) whose lower end q is bonded to o by a non-element bond (a lamella),
    // whose pair (o, q) is not listed: met here, through (o, w) (the lean loop's same operations)
    if (!(seg_flag && like && unlisted12)) continue;
    const bigint ntagr = (bigint) rvstart.size() - 1;
    if (tw > ntagr - 1) continue;
    for (bigint m = rvstart[tw]; m < rvstart[tw + 1]; m++) {
      const int q = rvpidx[(size_t) w * rvmaxp + (size_t) (m - rvstart[tw])];
      if (q < 0 || type[q] != type[w]) continue;
      if (permol && atom->molecule[q] != atom->molecule[w]) continue;
      if (tag[o] == tag[q] || bonded(tag[o], tag[q]) || !unlisted(tag[o], tag[q])) continue;
      double fo[3], fpp[3], e, v[6], esq;
      const bool hit = segment_force(x, q, w, o, f0, f0a, a, ca, vatt, wellcut, reach, fo, fpp, e, v, esq);
      if (esq > lmax * lmax)
        error->one(FLERR, "Pair cellwall/lj virtual: element {}-{} is longer than {} = "
                   "1.5 x the bond equilibrium length", rvpartner[m], tw, lmax);
      if (!hit) continue;
      for (int k = 0; k < 3; k++) {
        f[o][k] += fo[k];
        f[w][k] += fpp[k];
        f[q][k] -= fo[k] + fpp[k];
      }
      if (load_now) {
        add_load(kind, q, -(fo[0] + fpp[0]), -(fo[1] + fpp[1]));
        add_load(kind, w, fpp[0], fpp[1]);
        add_load(kind, o, fo[0], fo[1]);
      }
      if (evflag) tally_element(o, q, w, e, v);
    }
  }
}

/* ----------------------------------------------------------------------
   energy e and virial v of an (atom o, element (w, p)) term: o holds half,
   w and p a quarter each, as for a pair (o, virtual particle) whose share
   the element's two atoms split
------------------------------------------------------------------------- */

void PairCellwallLJ::tally_element(int o, int w, int p, double e, const double v[6])
{
  if (eflag_global) eng_vdwl += e;
  if (eflag_atom) {
    eatom[o] += 0.5 * e;
    eatom[w] += 0.25 * e;
    eatom[p] += 0.25 * e;
  }
  if (vflag_global)
    for (int k = 0; k < 6; k++) virial[k] += v[k];
  if (vflag_atom)
    for (int k = 0; k < 6; k++) {
      vatom[o][k] += 0.5 * v[k];
      vatom[w][k] += 0.25 * v[k];
      vatom[p][k] += 0.25 * v[k];
    }
}

/* ---------------------------------------------------------------------- */

void PairCellwallLJ::allocate()
{
  allocated = 1;
  const int np1 = atom->ntypes + 1;
  memory->create(setflag, np1, np1, "pair:setflag");
  for (int i = 1; i < np1; i++)
    for (int j = i; j < np1; j++) setflag[i][j] = 0;
  memory->create(cutsq, np1, np1, "pair:cutsq");
  memory->create(f0rep, np1, np1, "pair:f0rep");
  memory->create(f0att, np1, np1, "pair:f0att");
  memory->create(r0, np1, np1, "pair:r0");
  memory->create(r0v, np1, np1, "pair:r0v");
  memory->create(cut_att, np1, np1, "pair:cut_att");
  memory->create(cut, np1, np1, "pair:cut");
}

/* ----------------------------------------------------------------------
   the defaults of every optional keyword of pair_style
------------------------------------------------------------------------- */

void PairCellwallLJ::reset_settings()
{
  virtual_flag = virtual_att = seg_flag = 0;
  wall_seg = 0;
  load_type = 0;
  load_now = 0;
  hcut_h0 = 0.0;
  ref_mode = REF_NONE;
  refcut_global = refmin = 0.0;
  ref_virtual = 0;
  refmax = 64;
  permol = 0;
}

/* ----------------------------------------------------------------------
   pair_style cellwall/lj cutoff [virtual yes|no|attract] [load T geoID]
              [ref none|attract|repel|both] [refcut D] [refmax N] [permolecule yes|no]
------------------------------------------------------------------------- */

void PairCellwallLJ::settings(int narg, char **arg)
{
  if (narg < 1)
    error->all(FLERR, "Illegal pair_style cellwall/lj command: expected 'pair_style cellwall/lj "
               "cutoff [virtual yes|no|attract] [load T geoID] [ref none|attract|repel|both] "
               "[refcut D] [refmax N] [permolecule yes|no] [wallseg yes|no]'");
  cut_global = utils::numeric(FLERR, arg[0], false, lmp);
  if (!(cut_global > 0.0))
    error->all(FLERR, "Pair cellwall/lj: cutoff = {} must be > 0", cut_global);
  reset_settings();
  int iarg = 1;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "virtual") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Pair cellwall/lj: missing value after 'virtual'");
      if (strcmp(arg[iarg + 1], "attract") == 0) {
        virtual_flag = virtual_att = 1;
      } else if (strcmp(arg[iarg + 1], "segment") == 0 || strcmp(arg[iarg + 1], "segment/attract") == 0) {
        // virtual_flag 2 marks the segments (and keeps the restart layout); virtual_att: they attract too
        virtual_flag = 2;
        seg_flag = 1;
        virtual_att = (strcmp(arg[iarg + 1], "segment/attract") == 0) ? 1 : 0;
      } else {
        const int v = utils::logical(FLERR, arg[iarg + 1], false, lmp);
        virtual_flag = v;
      }
      iarg += 2;
    } else if (strcmp(arg[iarg], "wallseg") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Pair cellwall/lj: missing value after 'wallseg'");
      wall_seg = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "ref") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Pair cellwall/lj: missing value after 'ref'");
      const std::string v = arg[iarg + 1];
      if (v == "none") ref_mode = REF_NONE;
      else if (v == "attract") ref_mode = REF_ATT;
      else if (v == "repel") ref_mode = REF_REP;
      else if (v == "both") ref_mode = REF_BOTH;
      else
        error->all(FLERR, "Pair cellwall/lj: ref = {} must be none, attract, repel or both", v);
      iarg += 2;
    } else if (strcmp(arg[iarg], "refcut") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Pair cellwall/lj: missing value after 'refcut'");
      refcut_global = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(refcut_global > 0.0))
        error->all(FLERR, "Pair cellwall/lj: refcut = {} must be > 0", refcut_global);
      iarg += 2;
    } else if (strcmp(arg[iarg], "hcut") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Pair cellwall/lj: missing value after 'hcut'");
      hcut_h0 = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(hcut_h0 > 0.0)) error->all(FLERR, "Pair cellwall/lj: hcut h0 = {} must be > 0", hcut_h0);
      iarg += 2;
    } else if (strcmp(arg[iarg], "refvirtual") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Pair cellwall/lj: missing value after 'refvirtual'");
      ref_virtual = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "refmin") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Pair cellwall/lj: missing value after 'refmin'");
      refmin = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(refmin >= 0.0)) error->all(FLERR, "Pair cellwall/lj: refmin = {} must be >= 0", refmin);
      iarg += 2;
    } else if (strcmp(arg[iarg], "refmax") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Pair cellwall/lj: missing value after 'refmax'");
      refmax = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (refmax < 1) error->all(FLERR, "Pair cellwall/lj: refmax = {} must be >= 1", refmax);
      iarg += 2;
    } else if (strcmp(arg[iarg], "permolecule") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Pair cellwall/lj: missing value after 'permolecule'");
      permol = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "load") == 0) {
      if (iarg + 3 > narg) error->all(FLERR, "Pair cellwall/lj: 'load' needs a wall atom type and a compute ID");
      load_type = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (load_type < 1 || load_type > atom->ntypes)
        error->all(FLERR, "Pair cellwall/lj: load wall type {} is not an atom type (1-{})", load_type, atom->ntypes);
      load_geom_id = utils::strmatch(arg[iarg + 2], "^c_") ? std::string(arg[iarg + 2] + 2) : std::string(arg[iarg + 2]);
      iarg += 3;
    } else
      error->all(FLERR, "Pair cellwall/lj: unknown keyword {}", arg[iarg]);
  }
  if (wall_seg && !seg_flag)
    error->all(FLERR, "Pair cellwall/lj: wallseg yes needs virtual segment or segment/attract (the wall "
               "elements' lines), not virtual {}", virtual_flag ? (virtual_att ? "attract" : "yes") : "no");
  // the segments replace the direct unlike-type contacts, which the references belong to
  if (seg_flag && ref_mode != REF_NONE)
    error->all(FLERR, "Pair cellwall/lj: ref {} needs the direct fluid-wall contacts, which virtual segment "
               "replaces; use ref none, or the point contacts (virtual yes, attract or no)",
               ref_mode == REF_ATT ? "attract" : (ref_mode == REF_REP ? "repel" : "both"));
  // reset per-pair cut-offs that followed the old global one
  if (allocated)
    for (int i = 1; i <= atom->ntypes; i++)
      for (int j = i; j <= atom->ntypes; j++)
        if (setflag[i][j]) cut_att[i][j] = cut_global;
}

/* ----------------------------------------------------------------------
   pair_coeff I J f0_rep f0_att r0 [cut [r0_virtual]]
------------------------------------------------------------------------- */

void PairCellwallLJ::coeff(int narg, char **arg)
{
  if (narg < 5 || narg > 7)
    error->all(FLERR, "Incorrect args for pair coefficients: expected 'pair_coeff I J f0_rep "
               "f0_att r0 [cut [r0_virtual]]' for pair style cellwall/lj");
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  const double rep = utils::numeric(FLERR, arg[2], false, lmp);
  const double att = utils::numeric(FLERR, arg[3], false, lmp);
  const double a = utils::numeric(FLERR, arg[4], false, lmp);
  const double c = (narg >= 6) ? utils::numeric(FLERR, arg[5], false, lmp) : cut_global;
  const double av = (narg == 7) ? utils::numeric(FLERR, arg[6], false, lmp) : a;
  if (!(rep >= 0.0)) error->all(FLERR, "Pair cellwall/lj: f0_rep = {} must be >= 0", rep);
  if (!(att >= 0.0)) error->all(FLERR, "Pair cellwall/lj: f0_att = {} must be >= 0", att);
  if (!(a > 0.0)) error->all(FLERR, "Pair cellwall/lj: r0 = {} must be > 0", a);
  if (!(c > 0.0)) error->all(FLERR, "Pair cellwall/lj: cut = {} must be > 0", c);
  if (!(av > 0.0)) error->all(FLERR, "Pair cellwall/lj: r0_virtual = {} must be > 0", av);
  if (att > 0.0 && !(c > a))
    error->all(FLERR, "Pair cellwall/lj: cut = {} must exceed r0 = {} when f0_att > 0", c, a);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = std::max(jlo, i); j <= jhi; j++) {
      f0rep[i][j] = rep;
      f0att[i][j] = att;
      r0[i][j] = a;
      r0v[i][j] = av;
      cut_att[i][j] = c;
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients");
}

/* ---------------------------------------------------------------------- */

void PairCellwallLJ::init_style()
{
  if (permol && !atom->molecule_flag)
    error->all(FLERR, "Pair cellwall/lj permolecule yes needs an atom style with molecule IDs");
  neighbor->add_request(this);
  sorted_build = -1;
  fix_ref = nullptr;
  ref_ready = 0;
  cut_scale = 1.0;
  hcut_h = hcut_hmax = nullptr;
  if (hcut_h0 > 0.0) {
    Pair *fluid = force->pair_match("sph/cellfluid", 1, 0);
    int dim;
    if (fluid) {
      hcut_h = (double *) fluid->extract("h", dim);
      hcut_hmax = (double *) fluid->extract("hmax", dim);
    }
    if (!hcut_h || !hcut_hmax)
      error->all(FLERR, "Pair cellwall/lj hcut needs pair sph/cellfluid (its smoothing length)");
  }
  if (ref_mode) {
    if (!force->newton_pair) error->all(FLERR, "Pair cellwall/lj ref requires newton_pair on");
    // the store is created here, before atom->init() drops the per-atom restart data, so a
    // run after read_restart gets its partners back (matched by ID and style)
    const char *fid = "CELLWALL_REF";
    Fix *f = modify->get_fix_by_id(fid);
    if (!f) f = modify->add_fix(fmt::format("{} all cellwall/ref {}", fid, refmax));
    fix_ref = dynamic_cast<FixCellwallRef *>(f);
    if (!fix_ref) error->all(FLERR, "Pair cellwall/lj ref: fix {} is not a fix cellwall/ref", fid);
    if (fix_ref->maxp != refmax)
      error->all(FLERR, "Pair cellwall/lj ref: refmax = {} differs from the {} of the partners "
                 "recorded before (fix {}); use refmax {}", refmax, fix_ref->maxp, fid, fix_ref->maxp);
  }
  load_geom = nullptr;
  if (load_type) {
    load_geom = modify->get_compute_by_id(load_geom_id);
    if (!load_geom) error->all(FLERR, "Pair cellwall/lj load: compute {} does not exist", load_geom_id);
    if (strcmp(load_geom->style, "cell/geometry") != 0)
      error->all(FLERR, "Pair cellwall/lj load: compute {} is a {}, not a cell/geometry", load_geom_id,
                 load_geom->style);
  }
  vstart.clear();
  vpartner.clear();
  if (virtual_flag) {
    if (!atom->molecular) error->all(FLERR, "Pair cellwall/lj virtual yes needs an atom style with bonds");
    // forces on the element's atoms may fall on ghosts: they must be reverse-communicated
    if (!force->newton_pair) error->all(FLERR, "Pair cellwall/lj virtual yes requires newton_pair on");
    if (atom->map_style == Atom::MAP_NONE)
      error->all(FLERR, "Pair cellwall/lj virtual yes requires an atom map (atom_modify map array)");
    // elements longer than lmax would need a longer neighbour cut-off than init_one() asks for
    if (!force->bond) error->all(FLERR, "Pair cellwall/lj virtual yes needs a bond style");
    gather_elements();
    lmax = 0.0;
    for (int b = 1; b <= atom->nbondtypes; b++)
      if (element_type[b]) lmax = std::max(lmax, 1.5 * force->bond->equilibrium_distance(b));
    if (!(lmax > 0.0))
      error->all(FLERR, "Pair cellwall/lj virtual yes: the wall elements' bond equilibrium lengths must be > 0 "
                 "(and with permolecule yes some bond must join two atoms of one molecule); longest: {}", lmax);
  }
}

/* ----------------------------------------------------------------------
   every rank gets all wall elements as (lower ID, higher ID) pairs; the
   bonds are fixed during a run, and a cell has a few hundred of them.
   'permolecule yes': a bond between two molecules (a middle lamella) is no
   element: it is left out, and its type does not set lmax unless some bond
   of that type lies within one molecule
------------------------------------------------------------------------- */

void PairCellwallLJ::gather_elements()
{
  const int nlocal = atom->nlocal;
  const tagint *tag = atom->tag;
  // (lower ID, higher ID, bond type) of the local atoms' bonds
  std::vector<tagint> mine;
  for (int i = 0; i < nlocal; i++)
    for (int m = 0; m < atom->num_bond[i]; m++) {
      const tagint a = tag[i], b = atom->bond_atom[i][m];
      mine.push_back(std::min(a, b));
      mine.push_back(std::max(a, b));
      mine.push_back((tagint) std::abs(atom->bond_type[i][m]));    // < 0: turned off, still a bond
    }
  const std::vector<tagint> all = Cellsph::allgather_concat(world, mine, MPI_LMP_TAGINT);

  // 'permolecule yes': the molecule of every atom that has a bond (sorted by ID); an atom that is
  // only ever a bond's second atom is not found, and its bonds count as elements (lmax can only grow)
  std::vector<std::pair<tagint, tagint>> mol;
  if (permol) {
    std::vector<tagint> mm;
    for (int i = 0; i < nlocal; i++)
      if (atom->num_bond[i] > 0) {
        mm.push_back(tag[i]);
        mm.push_back(atom->molecule[i]);
      }
    const std::vector<tagint> allm = Cellsph::allgather_concat(world, mm, MPI_LMP_TAGINT);
    for (size_t k = 0; k < allm.size(); k += 2) mol.emplace_back(allm[k], allm[k + 1]);
    std::sort(mol.begin(), mol.end());
  }
  auto molecule_of = [&mol](tagint t) -> tagint {
    auto it = std::lower_bound(mol.begin(), mol.end(), std::make_pair(t, (tagint) MAXTAGINT));
    if (it != mol.begin() && (it - 1)->first == t) return (it - 1)->second;
    return -1;
  };

  element_type.assign(atom->nbondtypes + 1, 0);
  std::vector<std::pair<tagint, tagint>> el;
  for (size_t k = 0; k < all.size(); k += 3) {
    if (permol) {
      const tagint ma = molecule_of(all[k]), mb = molecule_of(all[k + 1]);
      if (ma >= 0 && mb >= 0 && ma != mb) continue;    // a lamella, not an element
    }
    el.emplace_back(all[k], all[k + 1]);
    if (all[k + 2] >= 1 && all[k + 2] <= atom->nbondtypes) element_type[all[k + 2]] = 1;
  }
  std::sort(el.begin(), el.end());
  el.erase(std::unique(el.begin(), el.end()), el.end());    // newton_bond off lists bonds twice
  // wallseg's exclusions: the elements' own bonds, so a lamella partner's elements (another cell's
  // wall, facing this atom) still repel it; skipping them left a gap in that wall two elements wide
  bonded_pairs = el;
  bond_pairs.clear();
  for (size_t k = 0; k < all.size(); k += 3) bond_pairs.emplace_back(all[k], all[k + 1]);
  std::sort(bond_pairs.begin(), bond_pairs.end());
  bond_pairs.erase(std::unique(bond_pairs.begin(), bond_pairs.end()), bond_pairs.end());
  unlisted12 = (force->special_lj[1] == 0.0) ? 1 : 0;

  tagint tmax = 0;
  for (auto &e : el) tmax = std::max(tmax, e.first);
  vstart.assign(tmax + 2, 0);
  for (auto &e : el) vstart[e.first + 1]++;
  for (tagint t = 0; t <= tmax; t++) vstart[t + 1] += vstart[t];
  vpartner.resize(el.size());
  for (size_t k = 0; k < el.size(); k++) vpartner[k] = el[k].second;    // sorted: CSR order
  vmaxp = 1;
  for (tagint t = 0; t <= tmax; t++) vmaxp = std::max(vmaxp, (int) (vstart[t + 1] - vstart[t]));

  // 'wallseg': the elements by their higher ID too
  rvstart.clear();
  rvpartner.clear();
  rvmaxp = 1;
  if (!wall_seg) return;
  tagint hmax = 0;
  for (auto &e : el) hmax = std::max(hmax, e.second);
  std::vector<std::pair<tagint, tagint>> rel;
  for (auto &e : el) rel.emplace_back(e.second, e.first);
  std::sort(rel.begin(), rel.end());
  rvstart.assign(hmax + 2, 0);
  for (auto &e : rel) rvstart[e.first + 1]++;
  for (tagint t = 0; t <= hmax; t++) rvstart[t + 1] += rvstart[t];
  rvpartner.resize(rel.size());
  for (size_t k = 0; k < rel.size(); k++) rvpartner[k] = rel[k].second;
  for (tagint t = 0; t <= hmax; t++) rvmaxp = std::max(rvmaxp, (int) (rvstart[t + 1] - rvstart[t]));
}

/* ----------------------------------------------------------------------
   distance within which pairs of the unlike types (i, j) are recorded
------------------------------------------------------------------------- */

double PairCellwallLJ::ref_radius(int i, int j) const
{
  if (refcut_global > 0.0) return refcut_global;
  return (f0att[i][j] > 0.0) ? cut_att[i][j] : r0[i][j];
}

/* ----------------------------------------------------------------------
   'ref' on a fresh start (not a restart): every pair of unlike types within
   ref_radius is recorded with its distance in the stores of both atoms, from
   the half list (each pair once over all ranks); a ghost's record goes to its
   owner by reverse communication.  Both atoms then hold the same distance,
   on any number of ranks.
------------------------------------------------------------------------- */

void PairCellwallLJ::record_partners()
{
  ref_ready = 1;
  int *npart = fix_ref->npartner;
  const int nlocal = atom->nlocal;
  int todo = 0;
  for (int i = 0; i < nlocal; i++)
    if (npart[i] < 0) todo = 1;
  int any = 0;
  MPI_Allreduce(&todo, &any, 1, MPI_INT, MPI_MAX, world);
  if (!any) return;    // restored from a restart file

  const int nall = nlocal + atom->nghost;
  for (int i = 0; i < nall; i++) npart[i] = 0;
  double **x = atom->x;
  const int *type = atom->type;
  const tagint *tag = atom->tag;
  const double *special_lj = force->special_lj;
  // the virtual midpoints' references too (repulsion only) with 'refvirtual'
  const bool vrec = virtual_flag && (ref_mode & REF_REP) && ref_virtual;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int itype = type[i];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      int j = jlist[jj];
      if (special_lj[sbmask(j)] == 0.0) continue;
      j &= NEIGHMASK;
      const int jtype = type[j];
      if (jtype == itype) continue;
      if (permol && atom->molecule[i] != atom->molecule[j]) continue;
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (rsq == 0.0) continue;
      const double rc = ref_radius(itype, jtype);
      if (rsq < rc * rc) {
        const double r = std::sqrt(rsq);
        fix_ref->add(i, tag[j], r);
        fix_ref->add(j, tag[i], r);
      }
      if (vrec && (f0rep[itype][jtype] > 0.0 || virtual_att) && rsq < cutsq[itype][jtype])
        virtual_contacts(i, j, itype, jtype, std::sqrt(rsq), 0, true);
    }
  }
  comm->reverse_comm(fix_ref);
}

/* ---------------------------------------------------------------------- */

double PairCellwallLJ::init_one(int i, int j)
{
  if (setflag[i][j] == 0)
    error->all(FLERR, "Pair cellwall/lj: coefficients for type pair {} {} are not set (no mixing)",
               i, j);
  // a pair with every term off needs no neighbours at all
  double c = (f0rep[i][j] > 0.0) ? r0[i][j] : 0.0;
  // 'hcut': the attraction reaches cut * hmax / h0 at most
  const double grow = (hcut_h0 > 0.0) ? std::max(1.0, *hcut_hmax / hcut_h0) : 1.0;
  if (f0att[i][j] > 0.0) c = std::max(c, cut_att[i][j] * grow);
  // virtual midpoints: the pair (o, w) must be listed while the midpoint of an element of
  // length up to lmax is within r0v of o, i.e. |o - w| < r0v + lmax/2 ('virtual segment': while o is
  // within r0v of the element's line and its projection within half an element of it, seg_reach)
  if (virtual_flag && i != j && f0rep[i][j] > 0.0) c = std::max(c, seg_reach(r0v[i][j]));
  // 'wallseg': like types (the walls) meet the elements' lines within r0v
  if (wall_seg && i == j && f0rep[i][j] > 0.0) c = std::max(c, seg_reach(r0v[i][j]));
  // 'virtual attract': the midpoint attracts up to the attraction cut-off
  if (virtual_att && i != j && f0att[i][j] > 0.0 && cut_att[i][j] > r0v[i][j])
    c = std::max(c, seg_reach(cut_att[i][j] * grow));
  // 'ref': the partners are recorded from the pair's neighbour list
  if (ref_mode && i != j && ref_radius(i, j) > std::max(c, cut_att[i][j]))
    error->all(FLERR, "Pair cellwall/lj: refcut = {} exceeds the cut-off {} of type pair {} {}",
               ref_radius(i, j), std::max(c, cut_att[i][j]), i, j);
  cut[i][j] = c;

  f0rep[j][i] = f0rep[i][j];
  f0att[j][i] = f0att[i][j];
  r0[j][i] = r0[i][j];
  r0v[j][i] = r0v[i][j];
  cut_att[j][i] = cut_att[i][j];
  cut[j][i] = c;
  return c;
}

/* ---------------------------------------------------------------------- */

void PairCellwallLJ::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) {
        fwrite(&f0rep[i][j], sizeof(double), 1, fp);
        fwrite(&f0att[i][j], sizeof(double), 1, fp);
        fwrite(&r0[i][j], sizeof(double), 1, fp);
        fwrite(&cut_att[i][j], sizeof(double), 1, fp);
        fwrite(&r0v[i][j], sizeof(double), 1, fp);
      }
    }
}

void PairCellwallLJ::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (setflag[i][j]) {
        if (me == 0) {
          utils::sfread(FLERR, &f0rep[i][j], sizeof(double), 1, fp, nullptr, error);
          utils::sfread(FLERR, &f0att[i][j], sizeof(double), 1, fp, nullptr, error);
          utils::sfread(FLERR, &r0[i][j], sizeof(double), 1, fp, nullptr, error);
          utils::sfread(FLERR, &cut_att[i][j], sizeof(double), 1, fp, nullptr, error);
          utils::sfread(FLERR, &r0v[i][j], sizeof(double), 1, fp, nullptr, error);
        }
        MPI_Bcast(&f0rep[i][j], 1, MPI_DOUBLE, 0, world);
        MPI_Bcast(&f0att[i][j], 1, MPI_DOUBLE, 0, world);
        MPI_Bcast(&r0[i][j], 1, MPI_DOUBLE, 0, world);
        MPI_Bcast(&cut_att[i][j], 1, MPI_DOUBLE, 0, world);
        MPI_Bcast(&r0v[i][j], 1, MPI_DOUBLE, 0, world);
      }
    }
}

void PairCellwallLJ::write_restart_settings(FILE *fp)
{
  fwrite(&cut_global, sizeof(double), 1, fp);
  fwrite(&virtual_flag, sizeof(int), 1, fp);
  fwrite(&virtual_att, sizeof(int), 1, fp);
  fwrite(&ref_mode, sizeof(int), 1, fp);
  fwrite(&refcut_global, sizeof(double), 1, fp);
  fwrite(&refmax, sizeof(int), 1, fp);
  fwrite(&hcut_h0, sizeof(double), 1, fp);
  fwrite(&refmin, sizeof(double), 1, fp);
  fwrite(&ref_virtual, sizeof(int), 1, fp);
  fwrite(&permol, sizeof(int), 1, fp);
  fwrite(&wall_seg, sizeof(int), 1, fp);
}

void PairCellwallLJ::read_restart_settings(FILE *fp)
{
  if (comm->me == 0) {
    utils::sfread(FLERR, &cut_global, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &virtual_flag, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &virtual_att, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &ref_mode, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &refcut_global, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &refmax, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &hcut_h0, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &refmin, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &ref_virtual, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &permol, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &wall_seg, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(&cut_global, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&virtual_flag, 1, MPI_INT, 0, world);
  MPI_Bcast(&virtual_att, 1, MPI_INT, 0, world);
  MPI_Bcast(&ref_mode, 1, MPI_INT, 0, world);
  MPI_Bcast(&refcut_global, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&refmax, 1, MPI_INT, 0, world);
  MPI_Bcast(&hcut_h0, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&refmin, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&ref_virtual, 1, MPI_INT, 0, world);
  MPI_Bcast(&permol, 1, MPI_INT, 0, world);
  MPI_Bcast(&wall_seg, 1, MPI_INT, 0, world);
  seg_flag = (virtual_flag == 2) ? 1 : 0;
}

void PairCellwallLJ::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    utils::print(fp, "{} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", i, f0rep[i][i], f0att[i][i],
                 r0[i][i], cut_att[i][i], r0v[i][i]);
}

void PairCellwallLJ::write_data_all(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      utils::print(fp, "{} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", i, j, f0rep[i][j],
                   f0att[i][j], r0[i][j], cut_att[i][j], r0v[i][j]);
}

/* ----------------------------------------------------------------------
   direct contact only (the virtual particles are not a pair property)
------------------------------------------------------------------------- */

double PairCellwallLJ::single(int i, int j, int itype, int jtype, double rsq,
                              double /*factor_coul*/, double factor_lj, double &fforce)
{
  fforce = 0.0;
  if (rsq <= 0.0) return 0.0;
  double fr;
  // under 'ref' the pair's own reference, from the store of local atom i
  const bool useref = ref_mode && itype != jtype && fix_ref && ref_ready && i < atom->nlocal;
  const double e = useref ? pair_force_ref(itype, jtype, rsq, fix_ref->find(i, atom->tag[j]), fr)
                          : pair_force(itype, jtype, rsq, fr);
  fforce = factor_lj * fr;
  return factor_lj * e;
}

void *PairCellwallLJ::extract(const char *str, int &dim)
{
  dim = 2;
  if (strcmp(str, "f0_rep") == 0) return (void *) f0rep;
  if (strcmp(str, "f0_att") == 0) return (void *) f0att;
  if (strcmp(str, "r0") == 0) return (void *) r0;
  if (strcmp(str, "r0_virtual") == 0) return (void *) r0v;
  return nullptr;
}
