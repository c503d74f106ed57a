/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   One step of the insertion sort by which pair sph/cellfluid and pair
   cellwall/lj put each atom's neighbours in order of a key (distance) once
   per neighbour build.  Not a style: the name keeps it out of the style list.
------------------------------------------------------------------------- */

#ifndef CELLSPH_NEIGH_H
#define CELLSPH_NEIGH_H

namespace LAMMPS_NS {
namespace Cellsph {

  // entries 0..jj-1 of jlist are in order of key: insert the entry jfull (the list's own, with its
  // special bits) with key k among them.  Stable: an equal key goes after its equals, so equal keys
  // keep the build's order.  A list holds tens of atoms, so the quadratic sort is the cheap one.
  inline void insert_by_key(int *jlist, double *key, int jj, int jfull, double k)
  {
    int m = jj;
    for (; m > 0 && key[m - 1] > k; m--) {
      key[m] = key[m - 1];
      jlist[m] = jlist[m - 1];
    }
    key[m] = k;
    jlist[m] = jfull;
  }

}    // namespace Cellsph
}    // namespace LAMMPS_NS

#endif
