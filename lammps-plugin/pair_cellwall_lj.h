/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(cellwall/lj,PairCellwallLJ);
// clang-format on
#else

#ifndef CELLSPH_PAIR_CELLWALL_LJ_H
#define CELLSPH_PAIR_CELLWALL_LJ_H

#include "pair.h"

#include <cmath>

#include <string>

#include <algorithm>
#include <utility>
#include <vector>

namespace LAMMPS_NS {

// LJ-type wall contacts of Karunasena et al. (2014), Eq. 5-6: repulsion
// F = f0_rep [(r0/r)^8 - (r0/r)^4] / r for r <= r0 (fluid-wall f0_rf, non-bonded
// wall-wall f0_rw) and the same law with f0_att for r0 < r < cut (wall-fluid
// attraction).  Optional massless virtual particles at the midpoints of wall
// elements (Section 2.4) repel atoms of other types; their force is shared
// equally by the element's two atoms.
class PairCellwallLJ : public Pair {
 public:
  PairCellwallLJ(class LAMMPS *);
  ~PairCellwallLJ() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void write_data(FILE *) override;
  void write_data_all(FILE *) override;
  double single(int, int, int, int, double, double, double, double &) override;
  void *extract(const char *, int &) override;

 protected:
  double cut_global;
  int virtual_flag;
  double **f0rep, **f0att, **r0, **r0v, **cut_att, **cut;
  double lmax;    // longest element the virtual-particle search covers
  int seg_flag;    // 1: 'virtual segment', the elements push along their normals (virtual_flag = 2)
  // how far from an element's lower-ID end an atom can be felt at distance reach ('virtual segment':
  // up to 3/2 element lengths along it; midpoints: half an element)
  double seg_reach(double reach) const
  {
    return seg_flag ? std::sqrt(reach * reach + 2.25 * lmax * lmax) : reach + 0.5 * lmax;
  }
  int virtual_att;    // 1: the virtual midpoints also attract (virtual attract)
  // 'wallseg yes' (with virtual segment): the non-bonded wall-wall repulsion acts between a wall atom and
  // the lines of the other wall elements, like the fluid's contact, instead of between wall atoms: two
  // atoms repel only a finite amount when a third passes between them, a line does not let it through
  int wall_seg;
  // every element's bond as (lower ID, higher ID), sorted, replicated on all ranks with the elements: an
  // atom bonded by an element to an element's end gets no contact from that element (a tissue's middle
  // lamella is no element: a lamella partner's elements do act)
  std::vector<std::pair<tagint, tagint>> bonded_pairs;
  bool bonded(tagint a, tagint b) const
  {
    const std::pair<tagint, tagint> k(std::min(a, b), std::max(a, b));
    return std::binary_search(bonded_pairs.begin(), bonded_pairs.end(), k);
  }
  // 'wallseg': every bond of any type (lamellae too), sorted: with special_bonds lj 0 for 1-2 such a
  // pair is not in the neighbour list, so an element (q, w) whose lower end q is bonded to o but not by
  // an element is met through the listed pair (o, w) instead (unlisted12: special_lj[1] == 0)
  std::vector<std::pair<tagint, tagint>> bond_pairs;
  int unlisted12;
  bool unlisted(tagint a, tagint b) const
  {
    if (!unlisted12) return false;
    const std::pair<tagint, tagint> k(std::min(a, b), std::max(a, b));
    return std::binary_search(bond_pairs.begin(), bond_pairs.end(), k);
  }

  // per-pair reference distances (keyword 'ref'): each pair of unlike types acts relative to its
  // own distance when first seen (within refcut), kept per atom by fix cellwall/ref
  enum { REF_NONE = 0, REF_ATT = 1, REF_REP = 2, REF_BOTH = 3 };
  int ref_mode;
  double refcut_global;    // 0: each pair's attraction cut-off (or r0 if it does not attract)
  double refmin;           // the repulsion's reference is at least this (m; 0: no floor)
  int ref_virtual;         // 1: the virtual midpoints' repulsion has per-(atom, element) references too
  int permol;              // 1: fluid and wall atoms meet only within one molecule; elements only within one
  int refmax;              // partners per atom
  int ref_ready;           // partners of every atom recorded in this run
  class FixCellwallRef *fix_ref;
  double ref_radius(int, int) const;

  // 'hcut h0': the attraction cut-offs follow the fluid's smoothing length, cut * h / h0
  double hcut_h0;          // 0: off
  double cut_scale;        // h / h0 of this step (1 without hcut)
  double *hcut_h;          // pair sph/cellfluid's current h
  double *hcut_hmax;       // and its bound

  // wall elements for the virtual particles: for every atom ID, the IDs of its
  // bond partners with a larger ID (CSR), replicated on all ranks at init
  std::vector<bigint> vstart;
  std::vector<tagint> vpartner;
  int vmaxp;                  // the most partners of one atom ID
  // per local+ghost atom of this step: the index of each partner's closest image (-1: none within
  // the ghost cut-off), found once per step instead of once per listed pair
  std::vector<int> vpidx;
  // 'virtual segment': each of those elements' vector e = x_p - x_w (m), |e|^2 (m^2) and 1/|e|^2, once
  // per step (each element meets a dozen fluid atoms); the same operations as per pair, the same bits
  struct Element {
    double ex, ey, ez, esq, einv;
  };
  std::vector<Element> velem;
  // 'wallseg': the same for each atom ID's element partners with a smaller ID (reverse CSR)
  std::vector<bigint> rvstart;
  std::vector<tagint> rvpartner;
  int rvmaxp;
  std::vector<int> rvpidx;
  std::vector<int> element_type;    // by bond type: 1 if some bond of the type is a wall element
  void find_partners();
  // the neighbour build whose list sort_neighbours() put in order of distance
  bigint sorted_build = -1;
  std::vector<double> sortkey;    // its scratch: one atom's keys (grown to the longest list, not per step)
  // per listed atom i (by local index, until the next build): how many of its neighbours lead its list
  // with a cut-off (the rest, pairs that never interact, follow them): the loops stop there
  std::vector<int> nlive;
  void sort_neighbours();

  // wall-load diagnostic (keyword 'load T geoID'): the outward radial force on the atoms of
  // type T from each kind of contact, about the centroid of compute cell/geometry geoID
  int load_type;             // 0: off
  int load_now;              // this step sums the load (energy requested: compute pair reads it)
  std::string load_geom_id;
  class Compute *load_geom;
  std::vector<double> load_u;    // per local+ghost atom of type T: outward unit vector / 2 pi (x, y)

  void allocate();
  void reset_settings();
  void gather_elements();
  // F/r and U of the direct law from r^2: (itype, jtype, rsq, fr, ...)
  double pair_force(int, int, double, double &, bool energy = true, bool repel = true) const;
  double pair_force_ref(int, int, double, double, double &, bool energy = true) const;
  void record_partners();
  void add_load(int kind, int atom, double fx, double fy);

 private:
  // forces of the virtual midpoints met through the listed pair (i, j)
  void tally_element(int, int, int, double, const double[6]);
  void virtual_contacts(int, int, int, int, double, int, bool);

  // the forces alone (no energy, virial, load or per-pair references): the loop of most steps,
  // with the coefficients of each type pair gathered once per step
  struct TypeCoef {
    double cutsq, f0r, f0a, a, asq, ca;    // direct law: repulsion below a, attraction a < r < ca
    int att;                               // 1: the direct law attracts
    int virt;                              // 1: the pair meets the other's virtual midpoints
    int vatt;                              // 1: the midpoints attract as well
    double va, vlim, vreachsq;             // midpoints: r0v, reach + lmax/2, reach^2
    double vlimsq, casq;                   // vlim^2, ca^2
    double wellcut;                        // segments: phi(r0v, ca) with vatt, else 1/8
  };
  std::vector<TypeCoef> tcoef;
  template <int VIRT, int PERMOL, int SEG> void eval_forces();
};

}    // namespace LAMMPS_NS

#endif
#endif
