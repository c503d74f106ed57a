/* ----------------------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   fix cell/history: a sliding window of the last W samples of global
   scalars, taken every N steps.  Row 0 of the global array is the oldest
   sample, row count-1 the newest.  The window, its fill and the next
   sampling step are written to restart files: a run resumed from a restart
   holds the same window, and a slope() test on it gives the same answer at
   the same step as the uninterrupted run.
------------------------------------------------------------------------- */

#include "fix_cell_history.h"

#include "comm.h"
#include "compute.h"
#include "error.h"
#include "input.h"
#include "modify.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixCellHistory::FixCellHistory(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), window(0), count(0), head(0), nextstep(0)
{
  if (narg < 6) utils::missing_cmd_args(FLERR, "fix cell/history N W value1 [value2 ...]", error);
  nevery = utils::inumeric(FLERR, arg[3], false, lmp);
  if (nevery < 1) error->all(FLERR, "Fix cell/history: sampling interval N = {} must be >= 1", nevery);
  window = utils::inumeric(FLERR, arg[4], false, lmp);
  if (window < 2) error->all(FLERR, "Fix cell/history: window W = {} must be >= 2 samples", window);

  for (int iarg = 5; iarg < narg; iarg++) {
    const std::string word = arg[iarg];
    Value v;
    if (utils::strmatch(word, "^c_")) v.which = COMPUTE;
    else if (utils::strmatch(word, "^f_")) v.which = FIX;
    else if (utils::strmatch(word, "^v_")) v.which = VARIABLE;
    else
      error->all(FLERR, "Fix cell/history: value {} must be c_ID, c_ID[i], f_ID, f_ID[i] or v_name", word);
    std::string name = word.substr(2);
    v.index = 0;
    const auto open = name.find('[');
    if (open != std::string::npos) {
      if (name.back() != ']' || v.which == VARIABLE)
        error->all(FLERR, "Fix cell/history: cannot read value {}", word);
      v.index = utils::inumeric(FLERR, name.substr(open + 1, name.size() - open - 2), false, lmp);
      if (v.index < 1) error->all(FLERR, "Fix cell/history: index of {} must be >= 1", word);
      name = name.substr(0, open);
    }
    v.id = name;
    v.ivar = -1;
    values.push_back(v);
  }

  array_flag = 1;
  size_array_cols = (int) values.size();
  size_array_rows = 0;
  size_array_rows_variable = 1;
  extarray = 0;
  global_freq = nevery;
  time_depend = 1;
  restart_global = 1;

  ring.assign((size_t) window * values.size(), 0.0);
  // sample on multiples of N, as fix vector does
  nextstep = (update->ntimestep / nevery) * nevery;
  if (nextstep < update->ntimestep) nextstep += nevery;
}

/* ---------------------------------------------------------------------- */

int FixCellHistory::setmask()
{
  return END_OF_STEP;
}

/* ---------------------------------------------------------------------- */

void FixCellHistory::init()
{
  // checked here, not in the constructor: a value may be defined after this fix
  for (auto &v : values) {
    if (v.which == COMPUTE) {
      const Compute *c = modify->get_compute_by_id(v.id);
      if (!c) error->all(FLERR, "Fix cell/history: compute {} does not exist", v.id);
      if (v.index == 0 && !c->scalar_flag)
        error->all(FLERR, "Fix cell/history: compute {} has no global scalar", v.id);
      if (v.index > 0 && (!c->vector_flag || v.index > c->size_vector))
        error->all(FLERR, "Fix cell/history: compute {} has no global vector element {}", v.id, v.index);
    } else if (v.which == FIX) {
      const Fix *f = modify->get_fix_by_id(v.id);
      if (!f) error->all(FLERR, "Fix cell/history: fix {} does not exist", v.id);
      if (v.index == 0 && !f->scalar_flag)
        error->all(FLERR, "Fix cell/history: fix {} has no global scalar", v.id);
      if (v.index > 0 && (!f->vector_flag || v.index > f->size_vector))
        error->all(FLERR, "Fix cell/history: fix {} has no global vector element {}", v.id, v.index);
      if (nevery % f->global_freq)
        error->all(FLERR, "Fix cell/history: fix {} is not computed every {} steps", v.id, nevery);
    } else {
      v.ivar = input->variable->find(v.id.c_str());
      if (v.ivar < 0) error->all(FLERR, "Fix cell/history: variable {} does not exist", v.id);
      if (!input->variable->equalstyle(v.ivar))
        error->all(FLERR, "Fix cell/history: variable {} is not equal-style", v.id);
    }
  }
  // computes must know that they are needed on the next sampling step
  modify->addstep_compute_all(nextstep);
}

/* ---------------------------------------------------------------------- */

void FixCellHistory::setup(int)
{
  end_of_step();
}

/* ---------------------------------------------------------------------- */

double FixCellHistory::sample(const Value &v) const
{
  if (v.which == COMPUTE) {
    Compute *c = modify->get_compute_by_id(v.id);
    if (v.index == 0) {
      if (!(c->invoked_flag & Compute::INVOKED_SCALAR)) {
        c->compute_scalar();
        c->invoked_flag |= Compute::INVOKED_SCALAR;
      }
      return c->scalar;
    }
    if (!(c->invoked_flag & Compute::INVOKED_VECTOR)) {
      c->compute_vector();
      c->invoked_flag |= Compute::INVOKED_VECTOR;
    }
    return c->vector[v.index - 1];
  }
  if (v.which == FIX) {
    Fix *f = modify->get_fix_by_id(v.id);
    return (v.index == 0) ? f->compute_scalar() : f->compute_vector(v.index - 1);
  }
  return input->variable->compute_equal(v.ivar);    // by index: the string overload parses a formula
}

void FixCellHistory::end_of_step()
{
  if (update->ntimestep != nextstep) return;
  const int nv = (int) values.size();
  // the newest sample takes the slot after the last one, or the oldest's when full
  int slot;
  if (count < window) {
    slot = (head + count) % window;
    count++;
  } else {
    slot = head;
    head = (head + 1) % window;
  }
  modify->clearstep_compute();
  for (int k = 0; k < nv; k++) ring[(size_t) slot * nv + k] = sample(values[k]);
  nextstep += nevery;
  modify->addstep_compute(nextstep);
  size_array_rows = count;
}

/* ---------------------------------------------------------------------- */

double FixCellHistory::compute_array(int i, int j)
{
  if (i < 0 || i >= count) return 0.0;
  const int slot = (head + i) % window;
  return ring[(size_t) slot * values.size() + j];
}

/* ----------------------------------------------------------------------
   restart: N, W, the number of values, count, nextstep, then the samples
   oldest first (so a restart may be read with another W: the newest kept)
------------------------------------------------------------------------- */

void FixCellHistory::write_restart(FILE *fp)
{
  const int nv = (int) values.size();
  std::vector<double> list;
  list.reserve(5 + (size_t) count * nv);
  list.push_back((double) nevery);
  list.push_back((double) window);
  list.push_back((double) nv);
  list.push_back((double) count);
  list.push_back((double) nextstep);
  for (int i = 0; i < count; i++)
    for (int k = 0; k < nv; k++) list.push_back(compute_array(i, k));
  if (comm->me == 0) {
    const int size = (int) (list.size() * sizeof(double));
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list.data(), sizeof(double), list.size(), fp);
  }
}

void FixCellHistory::restart(char *buf)
{
  const double *list = (const double *) buf;
  const int n_old = (int) list[0];
  const int nv_old = (int) list[2];
  const int count_old = (int) list[3];
  const int nv = (int) values.size();
  if (n_old != nevery || nv_old != nv) {
    if (comm->me == 0)
      error->warning(FLERR,
                     "Fix cell/history {}: restart holds N = {} with {} values, this fix N = {} with {}: "
                     "the window starts empty",
                     id, n_old, nv_old, nevery, nv);
    return;
  }
  nextstep = (bigint) list[4];
  const int keep = (count_old < window) ? count_old : window;
  head = 0;
  count = keep;
  const double *rows = list + 5 + (size_t) (count_old - keep) * nv;
  for (int i = 0; i < keep; i++)
    for (int k = 0; k < nv; k++) ring[(size_t) i * nv + k] = rows[(size_t) i * nv + k];
  size_array_rows = count;
}
