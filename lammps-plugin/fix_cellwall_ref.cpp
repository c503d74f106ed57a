/* ----------------------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   fix cellwall/ref: the per-pair reference distances of pair cellwall/lj
   'ref', stored per atom (each atom holds its own partners, so both atoms
   of a pair hold the same distance and the pair's owner never needs a
   ghost's store).  Created and filled by the pair style; see
   docs/styles/fix_cellwall_ref.md.
------------------------------------------------------------------------- */

#include "fix_cellwall_ref.h"

#include "atom.h"
#include "error.h"
#include "memory.h"
#include "utils.h"

using namespace LAMMPS_NS;

FixCellwallRef::FixCellwallRef(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), npartner(nullptr), partner(nullptr), rref(nullptr)
{
  if (narg != 4) error->all(FLERR, "Illegal fix cellwall/ref command: expected 'fix ID group cellwall/ref maxp'");
  maxp = utils::inumeric(FLERR, arg[3], false, lmp);
  if (maxp < 1) error->all(FLERR, "Fix cellwall/ref: maxp = {} must be >= 1", maxp);
  restart_peratom = 1;
  comm_reverse = 1 + 2 * maxp;    // a ghost's partners, recorded on another rank, go to the owner
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  // atoms that exist now have no record yet
  for (int i = 0; i < atom->nlocal; i++) npartner[i] = -1;
}

FixCellwallRef::~FixCellwallRef()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(npartner);
  memory->destroy(partner);
  memory->destroy(rref);
}

int FixCellwallRef::setmask()
{
  return 0;
}

void FixCellwallRef::grow_arrays(int nmax)
{
  memory->grow(npartner, nmax, "cellwall/ref:npartner");
  memory->grow(partner, nmax, maxp, "cellwall/ref:partner");
  memory->grow(rref, nmax, maxp, "cellwall/ref:rref");
}

void FixCellwallRef::copy_arrays(int i, int j, int /*delflag*/)
{
  npartner[j] = npartner[i];
  for (int k = 0; k < npartner[i]; k++) {
    partner[j][k] = partner[i][k];
    rref[j][k] = rref[i][k];
  }
}

// the count, then (ID, distance) per partner; the same layout in restart files after the size
int FixCellwallRef::pack_exchange(int i, double *buf)
{
  int m = 0;
  buf[m++] = npartner[i];
  for (int k = 0; k < npartner[i]; k++) {
    buf[m++] = ubuf(partner[i][k]).d;
    buf[m++] = rref[i][k];
  }
  return m;
}

int FixCellwallRef::unpack_exchange(int nlocal, double *buf)
{
  int m = 0;
  const int n = static_cast<int>(buf[m++]);
  if (n > maxp)
    error->one(FLERR, "Fix cellwall/ref: atom with {} partners, more than maxp = {}", n, maxp);
  npartner[nlocal] = n;
  for (int k = 0; k < n; k++) {
    partner[nlocal][k] = (tagint) ubuf(buf[m++]).i;
    rref[nlocal][k] = buf[m++];
  }
  return m;
}

int FixCellwallRef::pack_restart(int i, double *buf)
{
  const int m = pack_exchange(i, buf + 1);
  buf[0] = m + 1;
  return m + 1;
}

void FixCellwallRef::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  // skip to the nth set of values of this atom
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  const int n = static_cast<int>(extra[nlocal][m + 1]);
  if (n > maxp)
    error->one(FLERR, "Fix cellwall/ref: the restart file holds an atom with {} partners, more "
               "than maxp = {}: raise pair cellwall/lj refmax", n, maxp);
  unpack_exchange(nlocal, &extra[nlocal][m + 1]);
}

int FixCellwallRef::size_restart(int nlocal)
{
  return 2 + 2 * (npartner[nlocal] > 0 ? npartner[nlocal] : 0);
}

int FixCellwallRef::maxsize_restart()
{
  return 2 + 2 * maxp;
}

void FixCellwallRef::add(int i, tagint t, double r)
{
  if (npartner[i] >= maxp)
    error->one(FLERR, "Pair cellwall/lj ref: atom {} has more than refmax = {} partners within "
               "refcut; raise refmax", atom->tag[i], maxp);
  partner[i][npartner[i]] = t;
  rref[i][npartner[i]] = r;
  npartner[i]++;
}

// ghosts' partners (recorded from pairs this rank owns) are appended to their owners' stores
int FixCellwallRef::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    buf[m++] = npartner[i];
    for (int k = 0; k < npartner[i]; k++) {
      buf[m++] = ubuf(partner[i][k]).d;
      buf[m++] = rref[i][k];
    }
  }
  return m;
}

void FixCellwallRef::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++) {
    const int j = list[i];
    const int c = static_cast<int>(buf[m++]);
    for (int k = 0; k < c; k++) {
      const tagint t = (tagint) ubuf(buf[m++]).i;
      add(j, t, buf[m++]);
    }
  }
}

double FixCellwallRef::memory_usage()
{
  return (double) atom->nmax * (sizeof(int) + maxp * (sizeof(tagint) + sizeof(double)));
}
