/* ----------------------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   compute cell/geometry: polygon geometry of the wall ring.  The ring order
   is recovered from the bonds between wall atoms, not assumed from atom
   IDs; every rank gathers the (few hundred) wall atoms, so the result is
   the same on every rank and for every domain decomposition.
------------------------------------------------------------------------- */

#include "compute_cell_geometry.h"

#include "atom.h"
#include "cellsph_gather.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <utility>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

ComputeCellGeometry::ComputeCellGeometry(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), topo_ncalls(-1), topo_lastcall(-1), permol(0), nmol(0), marray(nullptr)
{
  if (narg != 4 && narg != 6)
    error->all(FLERR, "Illegal compute cell/geometry command: expected 'compute ID wallgroup cell/geometry "
               "fluidgroup [permolecule yes|no]'");
  fluidgroup = group->find(arg[3]);
  if (fluidgroup < 0) error->all(FLERR, "Compute cell/geometry: fluid group {} does not exist", arg[3]);
  fluidbit = group->bitmask[fluidgroup];
  if (narg == 6) {
    if (strcmp(arg[4], "permolecule") != 0)
      error->all(FLERR, "Illegal compute cell/geometry keyword {}: expected permolecule", arg[4]);
    permol = utils::logical(FLERR, arg[5], false, lmp);
  }

  if (!atom->molecular) error->all(FLERR, "Compute cell/geometry needs an atom style with bonds (e.g. angle)");
  if (domain->dimension != 2) error->all(FLERR, "Compute cell/geometry requires dimension 2");
  if (permol && !atom->molecule_flag)
    error->all(FLERR, "Compute cell/geometry permolecule yes needs an atom style with molecule IDs");

  vector = nullptr;
  if (permol) {
    // one row per molecule ID 1..nmol; sized here so that the array can be referenced before a run
    array_flag = 1;
    size_array_cols = NVALUES;
    extarray = 0;
    size_molecules();
  } else {
    vector_flag = 1;
    size_vector = NVALUES;
    extvector = 0;
    vector = new double[NVALUES];
    for (int k = 0; k < NVALUES; k++) vector[k] = 0.0;
  }
}

ComputeCellGeometry::~ComputeCellGeometry()
{
  delete[] vector;
  memory->destroy(marray);
}

/* ----------------------------------------------------------------------
   permolecule: rows for molecule IDs 1 .. the largest ID among the wall atoms
------------------------------------------------------------------------- */

void ComputeCellGeometry::size_molecules()
{
  tagint mymax = 0, maxmol = 0;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) mymax = std::max(mymax, atom->molecule[i]);
  MPI_Allreduce(&mymax, &maxmol, 1, MPI_LMP_TAGINT, MPI_MAX, world);
  if (maxmol < 1) error->all(FLERR, "Compute cell/geometry permolecule yes: no wall atom has a molecule ID >= 1");
  if (maxmol > MAXSMALLINT) error->all(FLERR, "Compute cell/geometry permolecule yes: molecule ID {} is too large", maxmol);
  if ((int) maxmol != nmol || !marray) {
    nmol = (int) maxmol;
    memory->destroy(marray);
    memory->create(marray, nmol, NVALUES, "cell/geometry:array");
    for (int m = 0; m < nmol; m++)
      for (int k = 0; k < NVALUES; k++) marray[m][k] = 0.0;
    array = marray;
    size_array_rows = nmol;
  }
}

/* ---------------------------------------------------------------------- */

void ComputeCellGeometry::init()
{
  fluidgroup = group->find(group->names[fluidgroup]);
  if (fluidgroup < 0) error->all(FLERR, "Compute cell/geometry: fluid group was deleted");
  fluidbit = group->bitmask[fluidgroup];
  if (permol) {
    if (!force->newton_bond)
      error->all(FLERR, "Compute cell/geometry permolecule yes requires newton_bond on: it takes each wall "
                 "edge's direction from the bond's stored order");
    size_molecules();
  }
}

/* ----------------------------------------------------------------------
   gather every wall atom (tag, bond partners) to all ranks, then walk the
   ring from the smallest tag towards its smaller-tagged neighbour (a
   deterministic order on any rank count); also size the position gather
------------------------------------------------------------------------- */

void ComputeCellGeometry::rebuild_ring()
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  const tagint *tag = atom->tag;

  // per local wall atom: tag, then its stored bond partners
  std::vector<double> mine;
  int nmine = 0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    nmine++;
    mine.push_back((double) tag[i]);
    int nb = atom->num_bond[i];
    mine.push_back((double) nb);
    for (int m = 0; m < nb; m++) mine.push_back((double) atom->bond_atom[i][m]);
  }

  const std::vector<double> all = Cellsph::allgather_concat(world, mine, MPI_DOUBLE);
  const int ntot = (int) all.size();

  // tags are exact in a double up to 2^53
  std::map<tagint, std::vector<tagint>> adj;
  std::vector<std::pair<tagint, tagint>> bonds;
  for (int k = 0; k < ntot;) {
    tagint t = (tagint) all[k];
    adj[t];
    int nb = (int) all[k + 1];
    for (int m = 0; m < nb; m++) bonds.emplace_back(t, (tagint) all[k + 2 + m]);
    k += 2 + nb;
  }
  const int nwall = (int) adj.size();
  if (nwall < 3) error->all(FLERR, "Compute cell/geometry: wall group has {} atoms, need at least 3", nwall);
  for (auto &b : bonds) {
    if (!adj.count(b.second)) continue;    // bond to an atom outside the wall group
    adj[b.first].push_back(b.second);
    adj[b.second].push_back(b.first);
  }
  for (auto &p : adj) {
    auto &nbr = p.second;
    std::sort(nbr.begin(), nbr.end());
    nbr.erase(std::unique(nbr.begin(), nbr.end()), nbr.end());
    if (nbr.size() != 2)
      error->all(FLERR,
                 "Compute cell/geometry: wall atom {} has {} bonded wall neighbours; the wall must be "
                 "one closed ring (for a tissue of several cells: permolecule yes)", p.first, nbr.size());
  }

  order.assign(nwall, 0);
  const tagint start = adj.begin()->first;
  tagint prev = start, cur = start;
  for (int n = 0; n < nwall; n++) {
    if (n > 0 && cur == start)
      error->all(FLERR, "Compute cell/geometry: the wall ring closes after {} of {} atoms; the wall "
                 "must be one closed ring", n, nwall);
    order[n] = cur;
    const auto &nbr = adj[cur];
    tagint next = (n == 0) ? nbr[0] : (nbr[0] == prev ? nbr[1] : nbr[0]);
    prev = cur;
    cur = next;
  }
  if (cur != start)
    error->all(FLERR, "Compute cell/geometry: the wall bonds do not form one closed ring of {} atoms", nwall);

  slot_of_tag.assign(order.back() > 0 ? (size_t) (*std::max_element(order.begin(), order.end())) + 1 : 1, -1);
  for (int n = 0; n < nwall; n++) slot_of_tag[order[n]] = n;

  // the position gather: 3 doubles (tag, x, y) per wall atom of each rank
  recvbuf.resize(Cellsph::allgather_layout(world, 3 * nmine, counts, displs));
  topo_ncalls = neighbor->ncalls;
  topo_lastcall = neighbor->lastcall;
}

/* ----------------------------------------------------------------------
   current wall positions in ring order, unwrapped: the next vertex is the
   minimum image of its stored position relative to the previous one
------------------------------------------------------------------------- */

void ComputeCellGeometry::gather_ring()
{
  // every run's setup migrates atoms and then sets ncalls back to 0: a run without a re-neighbouring
  // after its setup leaves ncalls where the next setup leaves it, so the step of the build counts too
  if (topo_ncalls != neighbor->ncalls || topo_lastcall != neighbor->lastcall || order.empty()) rebuild_ring();

  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  const tagint *tag = atom->tag;
  double **x = atom->x;

  sendbuf.clear();
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    sendbuf.push_back((double) tag[i]);
    sendbuf.push_back(x[i][0]);
    sendbuf.push_back(x[i][1]);
  }
  const int nme = (int) sendbuf.size();
  if (nme != counts[comm->me])
    error->one(FLERR, "Compute cell/geometry: wall atoms moved between ranks without re-neighbouring");
  MPI_Allgatherv(sendbuf.data(), nme, MPI_DOUBLE, recvbuf.data(), counts.data(), displs.data(),
                 MPI_DOUBLE, world);

  const int nwall = (int) order.size();
  std::vector<double> &raw = ring;    // raw positions by slot first, unwrapped in place below
  raw.assign(2 * nwall, 0.0);
  for (size_t k = 0; k < recvbuf.size(); k += 3) {
    const int s = slot_of_tag[(tagint) recvbuf[k]];
    raw[2 * s] = recvbuf[k + 1];
    raw[2 * s + 1] = recvbuf[k + 2];
  }
  for (int n = 1; n < nwall; n++) {
    double dx = raw[2 * n] - raw[2 * n - 2];
    double dy = raw[2 * n + 1] - raw[2 * n - 1], dz = 0.0;
    domain->minimum_image(FLERR, dx, dy, dz);
    raw[2 * n] = raw[2 * n - 2] + dx;
    raw[2 * n + 1] = raw[2 * n - 1] + dy;
  }
}

/* ---------------------------------------------------------------------- */

double ComputeCellGeometry::fluid_mass()
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  double m = 0.0;
  if (atom->rmass) {
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & fluidbit) m += atom->rmass[i];
  } else {
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & fluidbit) m += atom->mass[atom->type[i]];
  }
  double all = 0.0;
  MPI_Allreduce(&m, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

/* ----------------------------------------------------------------------
   the shape values of one polygon from its shoelace sums about (ox, oy):
   s = {sum c, sum (x_i + x_j) c, sum (y_i + y_j) c, sum (x_i^2 + x_i x_j + x_j^2) c,
   sum (y_i^2 + ...) c, sum (x_i y_j + 2 x_i y_i + 2 x_j y_j + x_j y_i) c, perimeter}
   with c = x_i y_j - x_j y_i over its edges i -> j.  Fills AREA ... YCENTROID,
   MAJOR, MINOR of v; a polygon of zero area gives zeros.
------------------------------------------------------------------------- */

void ComputeCellGeometry::shape(const double *s, double ox, double oy, double *v)
{
  const double a2 = s[0], sx = s[1], sy = s[2], sxx = s[3], syy = s[4], sxy = s[5], per = s[6];
  if (a2 == 0.0) {
    for (int k : {AREA, PERIMETER, DIAMETER, ROUNDNESS, ELONGATION, COMPACTNESS, XCENTROID, YCENTROID, MAJOR, MINOR})
      v[k] = 0.0;
    return;
  }
  // orientation-free: a clockwise ring gives negative signed sums throughout
  const double sgn = (a2 < 0.0) ? -1.0 : 1.0;
  const double area = 0.5 * a2 * sgn;
  const double cx = sx * sgn / (6.0 * area), cy = sy * sgn / (6.0 * area);
  // central second moments: int x^2, int y^2, int xy over the polygon
  const double ixx = sxx * sgn / 12.0 - area * cx * cx;
  const double iyy = syy * sgn / 12.0 - area * cy * cy;
  const double ixy = sxy * sgn / 24.0 - area * cx * cy;

  // ellipse of equal area and second moments: eigenvalues l1 >= l2 of the
  // moment tensor are pi a^3 b / 4 and pi a b^3 / 4, so a/b = sqrt(l1/l2)
  const double tr = 0.5 * (ixx + iyy);
  const double dif = std::sqrt(0.25 * (ixx - iyy) * (ixx - iyy) + ixy * ixy);
  const double l1 = tr + dif, l2 = tr - dif;
  double el = 0.0, major = 0.0, minor = 0.0;
  if (l2 > 0.0) {
    el = std::sqrt(l1 / l2);
    const double ab = area / M_PI;
    const double a = std::sqrt(ab * std::sqrt(l1 / l2));
    major = 2.0 * a;
    minor = 2.0 * ab / a;
  }

  const double diam = std::sqrt(4.0 * area / M_PI);
  v[AREA] = area;
  v[PERIMETER] = per;
  v[DIAMETER] = diam;
  v[ROUNDNESS] = 4.0 * M_PI * area / (per * per);
  v[ELONGATION] = el;
  v[COMPACTNESS] = (major > 0.0) ? diam / major : 0.0;
  v[XCENTROID] = cx + ox;
  v[YCENTROID] = cy + oy;
  v[MAJOR] = major;
  v[MINOR] = minor;
}

/* ---------------------------------------------------------------------- */

void ComputeCellGeometry::compute_vector()
{
  invoked_vector = update->ntimestep;
  gather_ring();

  const int n = (int) ring.size() / 2;
  // shift to the vertex mean so the moment sums do not cancel catastrophically
  double ox = 0.0, oy = 0.0;
  for (int k = 0; k < n; k++) {
    ox += ring[2 * k];
    oy += ring[2 * k + 1];
  }
  ox /= n;
  oy /= n;

  // shoelace sums: area, first and second moments of area, perimeter
  double a2 = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0, per = 0.0;
  for (int k = 0; k < n; k++) {
    int l = (k + 1) % n;
    double xi = ring[2 * k] - ox, yi = ring[2 * k + 1] - oy;
    double xj = ring[2 * l] - ox, yj = ring[2 * l + 1] - oy;
    double c = xi * yj - xj * yi;
    a2 += c;
    sx += (xi + xj) * c;
    sy += (yi + yj) * c;
    sxx += (xi * xi + xi * xj + xj * xj) * c;
    syy += (yi * yi + yi * yj + yj * yj) * c;
    sxy += (xi * yj + 2.0 * xi * yi + 2.0 * xj * yj + xj * yi) * c;
    per += std::sqrt((xj - xi) * (xj - xi) + (yj - yi) * (yj - yi));
  }
  const double sums[7] = {a2, sx, sy, sxx, syy, sxy, per};
  shape(sums, ox, oy, vector);
  vector[NWALL] = (double) n;
  vector[NFLUID] = (double) group->count(fluidgroup);
  vector[FLUIDMASS] = fluid_mass();
}

/* ----------------------------------------------------------------------
   permolecule: every molecule's polygon from its own wall bonds, with no
   gather of the walls.  Each bond between two wall atoms of one molecule is
   an edge atom1 -> atom2 (the order of the data file, kept by LAMMPS with
   newton_bond on); its owner adds its shoelace terms to the molecule's sums
   about that molecule's vertex mean, and one MPI_Allreduce of the sums per
   molecule finishes them.  Bonds between molecules (the middle lamella) are
   not edges.
------------------------------------------------------------------------- */

void ComputeCellGeometry::compute_array()
{
  invoked_array = update->ntimestep;
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  const tagint *molecule = atom->molecule;
  const imageint *image = atom->image;
  double **x = atom->x;

  // vertex mean of each molecule's wall atoms, unwrapped by their image flags
  constexpr int NV = 3, NS = 7, NF = 2;
  msum.assign((size_t) nmol * NV, 0.0);
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const tagint m = molecule[i];
    if (m < 1 || m > nmol)
      error->one(FLERR, "Compute cell/geometry permolecule yes: wall atom {} has molecule ID {}, outside 1..{} "
                 "(molecule IDs fixed at the run's setup)", atom->tag[i], m, nmol);
    double xu[3];
    domain->unmap(x[i], image[i], xu);
    msum[NV * (m - 1)] += xu[0];
    msum[NV * (m - 1) + 1] += xu[1];
    msum[NV * (m - 1) + 2] += 1.0;
  }
  mall.resize(msum.size());
  MPI_Allreduce(msum.data(), mall.data(), (int) msum.size(), MPI_DOUBLE, MPI_SUM, world);
  std::vector<double> origin((size_t) 2 * nmol, 0.0), nwall(nmol, 0.0);
  for (int m = 0; m < nmol; m++) {
    nwall[m] = mall[NV * m + 2];
    if (nwall[m] > 0.0) {
      origin[2 * m] = mall[NV * m] / nwall[m];
      origin[2 * m + 1] = mall[NV * m + 1] / nwall[m];
    }
  }

  // shoelace sums over each molecule's edges; each local wall atom must start exactly one edge
  edges_from.assign(nlocal, 0);
  msum.assign((size_t) nmol * NS, 0.0);
  const int nbondlist = neighbor->nbondlist;
  int **bondlist = neighbor->bondlist;
  for (int n = 0; n < nbondlist; n++) {
    const int i = bondlist[n][0], j = bondlist[n][1];
    if (!(mask[i] & groupbit) || !(mask[j] & groupbit) || molecule[i] != molecule[j]) continue;
    const int m = (int) molecule[i] - 1;
    if (i < nlocal) edges_from[i]++;
    double xu[3];
    domain->unmap(x[i], image[i], xu);
    // the partner is its closest image to atom i (Neighbor::bond_all)
    const double xi = xu[0] - origin[2 * m], yi = xu[1] - origin[2 * m + 1];
    const double xj = xi + (x[j][0] - x[i][0]), yj = yi + (x[j][1] - x[i][1]);
    const double c = xi * yj - xj * yi;
    double *sm = &msum[(size_t) NS * m];
    sm[0] += c;
    sm[1] += (xi + xj) * c;
    sm[2] += (yi + yj) * c;
    sm[3] += (xi * xi + xi * xj + xj * xj) * c;
    sm[4] += (yi * yi + yi * yj + yj * yj) * c;
    sm[5] += (xi * yj + 2.0 * xi * yi + 2.0 * xj * yj + xj * yi) * c;
    sm[6] += std::sqrt((xj - xi) * (xj - xi) + (yj - yi) * (yj - yi));
  }
  for (int i = 0; i < nlocal; i++)
    if ((mask[i] & groupbit) && edges_from[i] != 1)
      error->one(FLERR,
                 "Compute cell/geometry permolecule yes: wall atom {} (molecule {}) starts {} wall bonds of its "
                 "molecule; each ring's bonds must run head to tail, atom1 -> atom2 around the ring, as the "
                 "cellsph builders write them", atom->tag[i], molecule[i], edges_from[i]);
  mall.resize(msum.size());
  MPI_Allreduce(msum.data(), mall.data(), (int) msum.size(), MPI_DOUBLE, MPI_SUM, world);
  for (int m = 0; m < nmol; m++) {
    shape(&mall[(size_t) NS * m], origin[2 * m], origin[2 * m + 1], marray[m]);
    marray[m][NWALL] = nwall[m];
  }

  // fluid atoms and mass per molecule
  msum.assign((size_t) nmol * NF, 0.0);
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & fluidbit)) continue;
    const tagint m = molecule[i];
    if (m < 1 || m > nmol) continue;    // fluid of a molecule without wall atoms: no row
    msum[NF * (m - 1)] += 1.0;
    msum[NF * (m - 1) + 1] += atom->rmass ? atom->rmass[i] : atom->mass[atom->type[i]];
  }
  mall.resize(msum.size());
  MPI_Allreduce(msum.data(), mall.data(), (int) msum.size(), MPI_DOUBLE, MPI_SUM, world);
  for (int m = 0; m < nmol; m++) {
    marray[m][NFLUID] = mall[NF * m];
    marray[m][FLUIDMASS] = mall[NF * m + 1];
  }
}
