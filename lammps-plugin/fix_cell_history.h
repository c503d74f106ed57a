/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(cell/history,FixCellHistory);
// clang-format on
#else

#ifndef CELLSPH_FIX_CELL_HISTORY_H
#define CELLSPH_FIX_CELL_HISTORY_H

#include "fix.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

// The last W samples, taken every N steps, of global scalars (compute or fix
// scalars and vector elements, equal-style variables), as a global array with
// the oldest sample first (docs/styles/fix_cell_history.md).  Unlike fix
// vector, the window is kept in restart files, so a steady-state test on it
// (slope() of a column) continues across a restart as if never interrupted.
class FixCellHistory : public Fix {
 public:
  FixCellHistory(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  double compute_array(int, int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

 private:
  enum { COMPUTE, FIX, VARIABLE };
  struct Value {
    int which;
    int index;    // 0: scalar, k > 0: element k of a global vector
    std::string id;
    int ivar;     // variable index (set in init)
  };
  std::vector<Value> values;
  int window;                     // samples kept
  int count;                      // samples held (<= window)
  int head;                       // ring slot of the oldest sample
  std::vector<double> ring;       // window x values, row-major by slot
  bigint nextstep;                // next step to sample

  double sample(const Value &) const;
};

}    // namespace LAMMPS_NS

#endif
#endif
