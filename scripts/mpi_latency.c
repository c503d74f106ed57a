/* The MPI stack's two costs that a step of the cell pays many times on 2 ranks: the one-way time of a
   point-to-point message of the size of a halo exchange (ping-pong, 1600 bytes, half the round trip)
   and the time of an MPI_Allreduce of one int.  Built and run by scripts/bench_cell.py (2 ranks);
   prints "p2p_us X allreduce_us Y" (medians of 5 batches of 20 000 after a warm-up batch). */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>

enum { NDOUBLE = 200, NCALL = 20000, NBATCH = 6 };

static int by_value(const void *a, const void *b)
{
  const double x = *(const double *) a, y = *(const double *) b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);
  int rank, size;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size != 2) {
    if (rank == 0) fprintf(stderr, "mpi_latency: needs exactly 2 ranks, got %d\n", size);
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  double buf[NDOUBLE] = {0.0};
  double p2p[NBATCH], red[NBATCH];
  const int other = 1 - rank;
  for (int b = 0; b < NBATCH; b++) {
    MPI_Barrier(MPI_COMM_WORLD);
    double t = MPI_Wtime();
    for (int i = 0; i < NCALL; i++) {
      if (rank == 0) {
        MPI_Send(buf, NDOUBLE, MPI_DOUBLE, other, 0, MPI_COMM_WORLD);
        MPI_Recv(buf, NDOUBLE, MPI_DOUBLE, other, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      } else {
        MPI_Recv(buf, NDOUBLE, MPI_DOUBLE, other, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        MPI_Send(buf, NDOUBLE, MPI_DOUBLE, other, 0, MPI_COMM_WORLD);
      }
    }
    p2p[b] = (MPI_Wtime() - t) / (2.0 * NCALL) * 1e6;
    int in = rank, out = 0;
    MPI_Barrier(MPI_COMM_WORLD);
    t = MPI_Wtime();
    for (int i = 0; i < NCALL; i++) MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    red[b] = (MPI_Wtime() - t) / NCALL * 1e6;
  }
  /* the first batch warms up the shared-memory queues; the median of the rest */
  qsort(p2p + 1, NBATCH - 1, sizeof(double), by_value);
  qsort(red + 1, NBATCH - 1, sizeof(double), by_value);
  if (rank == 0) printf("p2p_us %.3f allreduce_us %.3f\n", p2p[1 + (NBATCH - 1) / 2], red[1 + (NBATCH - 1) / 2]);
  MPI_Finalize();
  return 0;
}
