/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(cell/geometry,ComputeCellGeometry);
// clang-format on
#else

#ifndef CELLSPH_COMPUTE_CELL_GEOMETRY_H
#define CELLSPH_COMPUTE_CELL_GEOMETRY_H

#include "compute.h"

#include <vector>

namespace LAMMPS_NS {

// Geometry of the cell outlined by the wall ring (the compute's group), in the
// ImageJ sense of the paper (Section 3): area, perimeter, Feret-equivalent
// diameter, roundness, elongation, compactness, centroid; plus fluid counts.
class ComputeCellGeometry : public Compute {
 public:
  // entries of the global vector (0-based); doc/styles/compute_cell_geometry.md
  enum {
    AREA = 0, PERIMETER, DIAMETER, ROUNDNESS, ELONGATION, COMPACTNESS,
    XCENTROID, YCENTROID, NWALL, NFLUID, FLUIDMASS, MAJOR, MINOR, NVALUES
  };

  ComputeCellGeometry(class LAMMPS *, int, char **);
  ~ComputeCellGeometry() override;
  void init() override;
  void compute_vector() override;
  void compute_array() override;

  // wall vertices of the last compute_vector() call, in ring order, unwrapped
  // so that consecutive vertices are minimum images of each other
  const std::vector<double> &ring_xy() const { return ring; }

 private:
  int fluidgroup, fluidbit;
  std::vector<double> ring;    // x0 y0 x1 y1 ... in ring order

  // The ring order only changes when the topology does, and which rank owns which
  // wall atom only on re-neighbouring: both are rebuilt then, positions every call.
  bigint topo_ncalls;              // neighbor->ncalls at the last rebuild (-1: never)
  bigint topo_lastcall;            // and neighbor->lastcall, the step of that build
  std::vector<tagint> order;       // wall atom IDs in ring order
  std::vector<int> slot_of_tag;    // position in 'order' of each atom ID (-1: not wall)
  std::vector<int> counts, displs;    // per-rank sizes of the position gather
  std::vector<double> sendbuf, recvbuf;

  // 'permolecule yes': one row per molecule ID, from local bonds and per-molecule sums
  int permol;
  int nmol;
  double **marray;
  std::vector<double> msum, mall;
  std::vector<int> edges_from;
  void size_molecules();

  static void shape(const double *s, double ox, double oy, double *v);
  void rebuild_ring();
  void gather_ring();
  double fluid_mass();
};

}    // namespace LAMMPS_NS

#endif
#endif
