/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   Replicating small per-rank lists on every rank (the wall ring, the wall
   elements: a few hundred entries), with MPI_Allgatherv.  Not a style: the
   name keeps it out of the style list.
------------------------------------------------------------------------- */

#ifndef CELLSPH_GATHER_H
#define CELLSPH_GATHER_H

#include <mpi.h>

#include <vector>

namespace LAMMPS_NS {
namespace Cellsph {

  // Layout of an MPI_Allgatherv in which this rank sends n items: every rank's count and
  // displacement (rank order); returns the total.  Kept by callers that gather the same
  // layout again and again.
  int allgather_layout(MPI_Comm comm, int n, std::vector<int> &counts, std::vector<int> &displs);

  // Every rank's items, concatenated in rank order, on every rank.
  template <typename T>
  std::vector<T> allgather_concat(MPI_Comm comm, const std::vector<T> &mine, MPI_Datatype type)
  {
    std::vector<int> counts, displs;
    const int n = (int) mine.size();
    std::vector<T> all(allgather_layout(comm, n, counts, displs));
    MPI_Allgatherv(mine.data(), n, type, all.data(), counts.data(), displs.data(), type, comm);
    return all;
  }

}    // namespace Cellsph
}    // namespace LAMMPS_NS

#endif
