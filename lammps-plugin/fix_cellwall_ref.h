/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(cellwall/ref,FixCellwallRef);
// clang-format on
#else

#ifndef CELLSPH_FIX_CELLWALL_REF_H
#define CELLSPH_FIX_CELLWALL_REF_H

#include "fix.h"

namespace LAMMPS_NS {

// Per-atom store of contact partners and their reference distances for
// pair cellwall/lj 'ref' (docs/styles/fix_cellwall_ref.md).  Each atom keeps
// the IDs of up to maxp atoms and the distance to each when they were first
// recorded.  The store moves with its atom between ranks and is kept in
// restart files; the pair style creates this fix and fills it.
class FixCellwallRef : public Fix {
 public:
  FixCellwallRef(class LAMMPS *, int, char **);
  ~FixCellwallRef() override;
  int setmask() override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  double memory_usage() override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;

  // append partner t at distance r to atom i (local or ghost)
  void add(int i, tagint t, double r);

  int maxp;          // partners per atom
  int *npartner;     // per atom: -1 not yet recorded, else the number of partners
  tagint **partner;  // per atom: partner IDs
  double **rref;     // per atom: reference distance to each partner (distance units)

  // reference distance of local atom i to the atom with ID t, or -1 if t is not its partner
  double find(int i, tagint t) const
  {
    const int n = npartner[i];
    const tagint *p = partner[i];
    for (int k = 0; k < n; k++)
      if (p[k] == t) return rref[i][k];
    return -1.0;
  }
};

}    // namespace LAMMPS_NS

#endif
#endif
