/* -*- c++ -*- ----------------------------------------------------------
   cellsph - SPH-DEM plant cell model for LAMMPS.  GPL-2.0-or-later.

   The C ABI through which LAMMPS' "plugin" command registers styles, as
   documented in the LAMMPS manual (Developer_plugins).  The PyPI wheel
   ships no lammpsplugin.h, so the project declares it here.
------------------------------------------------------------------------- */

#ifndef CELLSPH_PLUGIN_ABI_H
#define CELLSPH_PLUGIN_ABI_H

extern "C" {
typedef void *(cellsph_factory1)(void *);                  // pair, bond, angle, command
typedef void *(cellsph_factory2)(void *, int, char **);    // fix, compute

typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    cellsph_factory1 *v1;
    cellsph_factory2 *v2;
  } creator;
  void *handle;
} cellsph_plugin_t;

typedef void (*cellsph_regfunc)(cellsph_plugin_t *, void *);

void lammpsplugin_init(void *lmp, void *handle, void *regfunc);
}

// LAMMPS version the plugin is compiled for; a mismatch only makes LAMMPS warn.
#define CELLSPH_LAMMPS_VERSION "22 Jul 2025"

#endif
