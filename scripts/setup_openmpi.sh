#!/usr/bin/env bash
# Idempotent setup of the Open MPI path (docs/openmpi.md): the same decks, runner, analysis and
# tests on LAMMPS built from source with Debian's Open MPI, beside the wheel/MPICH path of setup.sh.
#  1. Debian's Open MPI (apt-get install libopenmpi-dev openmpi-bin), skipped when installed;
#  2. the LAMMPS source, Debian's source package of $LAMMPS_DEB_VERSION from suite sid (only its
#     .orig.tar.gz, through a private apt state: the machine's apt sources are not changed);
#  3. LAMMPS (MOLECULE, PLUGIN, SPH; shared library, MPI) built and installed in a cache outside
#     the repository, $CELLSPH_CACHE/lammps-<version>-openmpi, reused while its stamp matches;
#  4. .venv-openmpi/: the pinned dependencies of constraints.txt except the wheel's lammps and
#     mpich, mpi4py compiled against Open MPI, the site build's lammps Python module, and the
#     cellsph package (editable);
#  5. the plugin built against that LAMMPS with Open MPI's mpicxx into
#     .venv-openmpi/share/cellsph/plugin/ (never analysis/cellsph/_plugin/, the MPICH copy),
#     where cellsph.plugin finds it in this environment; the build must give no warning;
#  6. .venv-openmpi/bin/lmp (site lmp with the plugin), mpirun and mpiexec (Open MPI).
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$top"
PY=${PYTHON:-python3}
venv="$top/.venv-openmpi"
cache=${CELLSPH_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/cellsph}
deb_version=${LAMMPS_DEB_VERSION:-20260704+dfsg-2}   # Debian source package version (sid)
upstream=${deb_version%%+*}                           # 20260704: LAMMPS 4 Jul 2026
upstream=${upstream%%-*}
orig="lammps_${deb_version%-*}.orig.tar.gz"
key="$cache/lammps-$upstream-openmpi"
jobs=$(nproc 2>/dev/null || echo 2)
log() { printf '[setup-openmpi] %s\n' "$*" >&2; }
die() { printf '[setup-openmpi] error: %s\n' "$*" >&2; exit 1; }
SUDO=""
if [ "$(id -u)" != 0 ]; then command -v sudo >/dev/null && SUDO="sudo -n" || SUDO=""; fi
t_start=$SECONDS

# --- 1. Open MPI -------------------------------------------------------------------------------
if ! dpkg -s libopenmpi-dev openmpi-bin >/dev/null 2>&1; then
  log "installing Debian's Open MPI (apt-get install libopenmpi-dev openmpi-bin)"
  $SUDO apt-get update -q >&2
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q libopenmpi-dev openmpi-bin >&2
fi
# the .openmpi names, not mpicxx/mpirun: those may be MPICH's (an activated .venv, alternatives)
MPICXX=/usr/bin/mpicxx.openmpi MPICC=/usr/bin/mpicc.openmpi MPIRUN=/usr/bin/mpirun.openmpi
for f in "$MPICXX" "$MPICC" "$MPIRUN"; do [ -x "$f" ] || die "$f missing after installing Open MPI"; done
ompi_version=$("$MPIRUN" --version 2>/dev/null | head -1)

# --- 2. LAMMPS source --------------------------------------------------------------------------
mkdir -p "$cache/downloads"
tarball="$cache/downloads/$orig"
if [ ! -s "$tarball" ]; then
  log "downloading Debian's LAMMPS source package $deb_version (suite sid, 214 MB)"
  apt_dir="$cache/apt"
  mkdir -p "$apt_dir/lists/partial" "$apt_dir/cache/archives/partial" "$apt_dir/get"
  # a deb-src stanza like the machine's Debian sources, in a private apt state
  cat >"$apt_dir/sid-src.sources" <<'EOF'
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: sid
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  apt_opts=(-o "Dir::Etc::SourceList=$apt_dir/sid-src.sources" -o "Dir::Etc::SourceParts=$apt_dir/none"
            -o "Dir::State::Lists=$apt_dir/lists" -o "Dir::Cache=$apt_dir/cache")
  apt-get "${apt_opts[@]}" update -q >&2
  # the SHA-256 of the .orig tarball in the stanza of that version
  sha=$(apt-cache "${apt_opts[@]}" showsrc lammps 2>/dev/null | awk -v v="$deb_version" -v f="$orig" \
        '/^Version:/ { ok = ($2 == v) } ok && $3 == f && length($1) == 64 { print $1; exit }')
  [ -n "$sha" ] || die "Debian (sid) offers no LAMMPS source $deb_version; versions offered: $(apt-cache \
"${apt_opts[@]}" showsrc lammps 2>/dev/null | awk '/^Version:/ {print $2}' | tr '\n' ' ')(set LAMMPS_DEB_VERSION=<one>)"
  # only the .orig tarball is needed; the .dsc and .debian.tar.xz may 404, so apt-get exits
  # non-zero after downloading it: the checksum below decides
  (cd "$apt_dir/get" && apt-get "${apt_opts[@]}" source --download-only "lammps=$deb_version" >&2) \
    || log "apt-get source reported an error (expected when only the .orig tarball is published)"
  [ -s "$apt_dir/get/$orig" ] || die "apt-get source did not download $orig"
  echo "$sha  $apt_dir/get/$orig" | sha256sum -c --quiet - || die "$orig: SHA-256 differs from Debian's"
  mv "$apt_dir/get/$orig" "$tarball"
  rm -rf "$apt_dir/get"
fi

# --- 3. LAMMPS build ---------------------------------------------------------------------------
src="$key/src" build="$key/build" prefix="$key/prefix"
cmake_args=(-DCMAKE_BUILD_TYPE=Release -DBUILD_MPI=on -DBUILD_SHARED_LIBS=on -DBUILD_OMP=off
            -DPKG_MOLECULE=on -DPKG_PLUGIN=on -DPKG_SPH=on -DLAMMPS_EXCEPTIONS=on
            -DWITH_JPEG=off -DWITH_PNG=off -DWITH_FFMPEG=off
            -DCMAKE_CXX_COMPILER="$MPICXX" -DCMAKE_C_COMPILER="$MPICC" -DCMAKE_CXX_FLAGS=-DOMPI_SKIP_MPICXX
            -DCMAKE_INSTALL_PREFIX="$prefix")
stamp_text="lammps $deb_version; $ompi_version; ${cmake_args[*]}"
if [ "$(cat "$key/stamp" 2>/dev/null)" != "$stamp_text" ]; then
  log "building LAMMPS $upstream with Open MPI in $key (about 3-4 min on 2 cores)"
  t0=$SECONDS
  rm -rf "$key"
  mkdir -p "$src"
  tar -xzf "$tarball" -C "$src"
  [ -f "$src/cmake/CMakeLists.txt" ] && [ -f "$src/src/version.h" ] || die "$orig: no LAMMPS tree at its top level"
  cmake -S "$src/cmake" -B "$build" "${cmake_args[@]}" >"$key/build.log" 2>&1 || { tail -40 "$key/build.log" >&2; die "LAMMPS configure failed"; }
  cmake --build "$build" -j "$jobs" >>"$key/build.log" 2>&1 || { tail -40 "$key/build.log" >&2; die "LAMMPS build failed"; }
  cmake --install "$build" >>"$key/build.log" 2>&1 || { tail -40 "$key/build.log" >&2; die "LAMMPS install failed"; }
  [ -x "$prefix/bin/lmp" ] && [ -f "$prefix/lib/liblammps.so" ] || die "no lmp / liblammps.so in $prefix"
  printf '%s' "$stamp_text" >"$key/stamp"
  log "LAMMPS built in $((SECONDS - t0)) s"
fi

# --- 4. Python environment ---------------------------------------------------------------------
if [ ! -x "$venv/bin/python" ]; then
  log "creating $venv"
  "$PY" -m venv "$venv"
fi
mkdir -p "$venv/share/cellsph"
mpi4py_pin=$(grep -E '^mpi4py==' constraints.txt) || die "constraints.txt pins no mpi4py"
dep_stamp="$venv/share/cellsph/installed"
dep_text="$(cat constraints.txt); $stamp_text"
if [ "$(cat "$dep_stamp" 2>/dev/null)" != "$dep_text" ]; then
  log "installing the pinned dependencies (constraints.txt without the wheel's lammps and mpich)"
  "$venv/bin/python" -m pip install -q --upgrade pip >&2
  grep -vE '^(lammps|mpich|mpi4py)==' constraints.txt | "$venv/bin/python" -m pip install -q -r /dev/stdin >&2
  # mpi4py compiled against Open MPI; the wheel is kept in the cache key, never in pip's own cache
  wheels="$key/wheels"
  if ! ls "$wheels"/mpi4py-"${mpi4py_pin#mpi4py==}"-*.whl >/dev/null 2>&1; then
    log "compiling $mpi4py_pin against Open MPI ($MPICC)"
    MPICC="$MPICC" "$venv/bin/python" -m pip wheel -q --no-cache-dir --no-deps --no-binary mpi4py \
      -w "$wheels" "$mpi4py_pin" >&2
  fi
  "$venv/bin/python" -m pip install -q --no-deps --force-reinstall "$wheels"/mpi4py-"${mpi4py_pin#mpi4py==}"-*.whl >&2
  # the site build's lammps Python module; liblammps.so is found next to it (a symlink into the cache)
  log "installing the lammps Python module of LAMMPS $upstream"
  pydir="$key/python-build"
  rm -rf "$pydir" && cp -r "$src/python" "$pydir"
  (cd "$pydir" && LAMMPS_VERSION_FILE="$src/src/version.h" \
     "$venv/bin/python" -m pip install -q --no-deps --no-build-isolation --force-reinstall . >&2)
  rm -rf "$pydir"
  site=$("$venv/bin/python" -c 'import importlib.util, os; print(os.path.dirname(importlib.util.find_spec("lammps").origin))')
  ln -sf "$prefix/lib/liblammps.so" "$site/liblammps.so"
  log "installing the cellsph package (editable)"
  "$venv/bin/python" -m pip install -q --no-deps --no-build-isolation -e . >&2
  printf '%s' "$dep_text" >"$dep_stamp"
fi
# this environment's MPI, read by cellsph.mpistack
printf 'openmpi\n' >"$venv/share/cellsph/mpi"

# --- 5. the plugin -----------------------------------------------------------------------------
plugin_dir="$venv/share/cellsph/plugin"
log "building the plugin against LAMMPS $upstream (Open MPI)"
CXX="$MPICXX" cmake -S "$top" -B "$top/build-openmpi" -DCMAKE_BUILD_TYPE=Release \
  -DLAMMPS_INCLUDE_DIR="$src/src" -DCELLSPH_PLUGIN_DIR="$plugin_dir" -DCMAKE_CXX_FLAGS=-DOMPI_SKIP_MPICXX \
  >"$top/build-openmpi.log" 2>&1 || { cat "$top/build-openmpi.log" >&2; exit 1; }
cmake --build "$top/build-openmpi" -j "$jobs" >>"$top/build-openmpi.log" 2>&1 \
  || { cat "$top/build-openmpi.log" >&2; exit 1; }
if grep -q 'warning:' "$top/build-openmpi.log"; then
  grep -B2 -A6 'warning:' "$top/build-openmpi.log" >&2
  die "the plugin compiles with warnings against LAMMPS $upstream"
fi

# --- 6. lmp and mpirun of this environment -----------------------------------------------------
for name in mpirun mpiexec; do ln -sf "$MPIRUN" "$venv/bin/$name"; done
cat >"$venv/bin/lmp" <<WRAP
#!/bin/sh
# Written by scripts/setup_openmpi.sh: LAMMPS $upstream built with Open MPI, with the cellsph
# plugin of this environment first on LAMMPS_PLUGIN_PATH (without the MPICH copy of the package).
if [ -n "\${HYDI_CONTROL_FD:-}" ] && [ -z "\${CELLSPH_SKIP_MPI_CHECK:-}" ]; then
  echo "cellsph: error: this lmp is LAMMPS built with Open MPI, but it was started by MPICH's mpiexec" \\
       "(.venv/bin/mpiexec, the wheel's stack); start it with Open MPI's: $venv/bin/mpirun -np N lmp ..." >&2
  exit 2
fi
rest=\$(printf '%s' "\${LAMMPS_PLUGIN_PATH:-}" | tr ':' '\n' | grep -vx -e '' -e '$top/analysis/cellsph/_plugin' | paste -sd: -)
LAMMPS_PLUGIN_PATH="$plugin_dir\${rest:+:\$rest}"
LD_LIBRARY_PATH="$prefix/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
export LAMMPS_PLUGIN_PATH LD_LIBRARY_PATH
exec "$prefix/bin/lmp" "\$@"
WRAP
chmod +x "$venv/bin/lmp"

# fail here, not in a deck, when the styles are not found
OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "$venv/bin/python" -m cellsph.plugin --check >&2
log "ready in $((SECONDS - t_start)) s: $venv (LAMMPS $upstream, $ompi_version)"
