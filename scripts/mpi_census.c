/* mpi_census.c: an MPI profiling (PMPI) shim for scripts/mpi_census.py.
 *
 * Preloaded into each rank, it counts the calls of the MPI functions LAMMPS and the plugin use per
 * call site (the caller's address, named through dladdr when first seen, before a plugin can be
 * unloaded) and the wall time spent inside them, and prints one line per site with at least
 * CENSUS_MIN calls (default 1000) at MPI_Finalize:
 *   CENSUS <rank> <function> <calls> <seconds> <symbol> <object>
 * The time in a blocking call is latency plus the wait for the slower rank.
 * This file is part of cellsph (GPL-2.0). */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define NSITE 1024
enum { ALLREDUCE, SEND, ISEND, IRECV, SENDRECV, WAIT, WAITALL, WAITANY, BCAST, REDUCE, BARRIER, RECV, NKIND };
static const char *kind_name[NKIND] = {"Allreduce", "Send",  "Isend",  "Irecv",   "Sendrecv", "Wait",
                                       "Waitall",   "Waitany", "Bcast", "Reduce", "Barrier", "Recv"};
static void *site_addr[NSITE];
static int site_kind[NSITE];
static long site_calls[NSITE];
static double site_time[NSITE];
static char site_name[NSITE][320];
static int nsite = 0;

/* the clock without MPI: LAMMPS may call MPI after MPI_Finalize has printed the table */
static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int site_of(int kind, void *addr)
{
  for (int i = 0; i < nsite; i++)
    if (site_addr[i] == addr && site_kind[i] == kind) return i;
  if (nsite == NSITE) return -1;
  const int i = nsite++;
  site_addr[i] = addr;
  site_kind[i] = kind;
  Dl_info info;
  if (dladdr(addr, &info) && info.dli_fname)
    snprintf(site_name[i], sizeof site_name[i], "%s %s", info.dli_sname ? info.dli_sname : "?", info.dli_fname);
  else
    snprintf(site_name[i], sizeof site_name[i], "? ?");
  return i;
}

#define TIMED(kind, call)                                                   \
  do {                                                                      \
    const int census_site = site_of(kind, __builtin_return_address(0));     \
    const double census_t0 = now();                                         \
    const int census_rc = call;                                             \
    if (census_site >= 0) {                                                 \
      site_calls[census_site]++;                                            \
      site_time[census_site] += now() - census_t0;                          \
    }                                                                       \
    return census_rc;                                                       \
  } while (0)

int MPI_Allreduce(const void *sb, void *rb, int n, MPI_Datatype t, MPI_Op op, MPI_Comm c)
{
  TIMED(ALLREDUCE, PMPI_Allreduce(sb, rb, n, t, op, c));
}
int MPI_Send(const void *b, int n, MPI_Datatype t, int dst, int tag, MPI_Comm c)
{
  TIMED(SEND, PMPI_Send(b, n, t, dst, tag, c));
}
int MPI_Isend(const void *b, int n, MPI_Datatype t, int dst, int tag, MPI_Comm c, MPI_Request *r)
{
  TIMED(ISEND, PMPI_Isend(b, n, t, dst, tag, c, r));
}
int MPI_Irecv(void *b, int n, MPI_Datatype t, int src, int tag, MPI_Comm c, MPI_Request *r)
{
  TIMED(IRECV, PMPI_Irecv(b, n, t, src, tag, c, r));
}
int MPI_Sendrecv(const void *sb, int sn, MPI_Datatype st, int dst, int stag, void *rb, int rn, MPI_Datatype rt,
                 int src, int rtag, MPI_Comm c, MPI_Status *s)
{
  TIMED(SENDRECV, PMPI_Sendrecv(sb, sn, st, dst, stag, rb, rn, rt, src, rtag, c, s));
}
int MPI_Wait(MPI_Request *r, MPI_Status *s) { TIMED(WAIT, PMPI_Wait(r, s)); }
int MPI_Waitall(int n, MPI_Request *r, MPI_Status *s) { TIMED(WAITALL, PMPI_Waitall(n, r, s)); }
/* comm_style tiled waits for its receives one at a time */
int MPI_Waitany(int n, MPI_Request *r, int *idx, MPI_Status *s) { TIMED(WAITANY, PMPI_Waitany(n, r, idx, s)); }
int MPI_Bcast(void *b, int n, MPI_Datatype t, int root, MPI_Comm c) { TIMED(BCAST, PMPI_Bcast(b, n, t, root, c)); }
int MPI_Reduce(const void *sb, void *rb, int n, MPI_Datatype t, MPI_Op op, int root, MPI_Comm c)
{
  TIMED(REDUCE, PMPI_Reduce(sb, rb, n, t, op, root, c));
}
int MPI_Barrier(MPI_Comm c) { TIMED(BARRIER, PMPI_Barrier(c)); }
int MPI_Recv(void *b, int n, MPI_Datatype t, int src, int tag, MPI_Comm c, MPI_Status *s)
{
  TIMED(RECV, PMPI_Recv(b, n, t, src, tag, c, s));
}

int MPI_Finalize(void)
{
  int rank = 0;
  PMPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const char *env = getenv("CENSUS_MIN");
  const long nmin = env ? atol(env) : 1000;
  for (int i = 0; i < nsite; i++)
    if (site_calls[i] >= nmin)
      fprintf(stderr, "CENSUS %d %s %ld %.9f %s\n", rank, kind_name[site_kind[i]], site_calls[i], site_time[i],
              site_name[i]);
  return PMPI_Finalize();
}
