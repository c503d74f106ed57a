/* ----------------------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   Plugin entry point.  Every style header of lammps-plugin/ carries a
   PairStyle(), BondStyle(), AngleStyle(), FixStyle() or ComputeStyle()
   line, as LAMMPS' own styles do; the generated cellsph_styles.h includes
   them all, and lammpsplugin_init() includes it once per category with the
   matching macro defined, so a new style registers itself by existing.
------------------------------------------------------------------------- */

#include "cellsph_plugin_abi.h"

#include "cellsph_styles.h"    // class declarations of every style

using namespace LAMMPS_NS;

namespace {

template <typename T> void *make1(void *lmp)
{
  return new T(static_cast<LAMMPS *>(lmp));
}

template <typename T> void *make2(void *lmp, int narg, char **arg)
{
  return new T(static_cast<LAMMPS *>(lmp), narg, arg);
}

struct Registrar {
  void *lmp, *handle;
  cellsph_regfunc reg;

  void add(const char *style, const char *name, cellsph_factory1 *f1, cellsph_factory2 *f2)
  {
    cellsph_plugin_t p;
    p.version = CELLSPH_LAMMPS_VERSION;
    p.style = style;
    p.name = name;
    p.info = "cellsph SPH-DEM plant cell model";
    p.author = "cellsph developers";
    if (f1)
      p.creator.v1 = f1;
    else
      p.creator.v2 = f2;
    p.handle = handle;
    reg(&p, lmp);
  }
};

}    // namespace

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  Registrar r{lmp, handle, reinterpret_cast<cellsph_regfunc>(regfunc)};

#define PAIR_CLASS
#define PairStyle(key, Class) r.add("pair", #key, &make1<Class>, nullptr);
#include "cellsph_styles.h"
#undef PairStyle
#undef PAIR_CLASS

#define BOND_CLASS
#define BondStyle(key, Class) r.add("bond", #key, &make1<Class>, nullptr);
#include "cellsph_styles.h"
#undef BondStyle
#undef BOND_CLASS

#define ANGLE_CLASS
#define AngleStyle(key, Class) r.add("angle", #key, &make1<Class>, nullptr);
#include "cellsph_styles.h"
#undef AngleStyle
#undef ANGLE_CLASS

#define FIX_CLASS
#define FixStyle(key, Class) r.add("fix", #key, nullptr, &make2<Class>);
#include "cellsph_styles.h"
#undef FixStyle
#undef FIX_CLASS

#define COMPUTE_CLASS
#define ComputeStyle(key, Class) r.add("compute", #key, nullptr, &make2<Class>);
#include "cellsph_styles.h"
#undef ComputeStyle
#undef COMPUTE_CLASS
}
