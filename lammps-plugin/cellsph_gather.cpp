/* ----------------------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.
------------------------------------------------------------------------- */

#include "cellsph_gather.h"

int LAMMPS_NS::Cellsph::allgather_layout(MPI_Comm comm, int n, std::vector<int> &counts,
                                          std::vector<int> &displs)
{
  int nprocs;
  MPI_Comm_size(comm, &nprocs);
  counts.resize(nprocs);
  displs.resize(nprocs);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  int total = 0;
  for (int p = 0; p < nprocs; p++) {
    displs[p] = total;
    total += counts[p];
  }
  return total;
}
