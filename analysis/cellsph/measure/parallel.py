"""Distributing independent work items (frames, runs) over MPI ranks.

Items go round-robin to the ranks (item k to rank k mod size); every rank gets all results
back in item order, so the output written on rank 0 does not depend on the number of ranks.
Without ``mpiexec`` this runs on one rank.  A failure of any item is re-raised on every rank
(the first failing item in item order), so all ranks stop with the same one-line error.
"""

from __future__ import annotations

import sys
from typing import Callable, Sequence, TypeVar

T = TypeVar("T")
R = TypeVar("R")


def world():
    """MPI.COMM_WORLD (mpi4py), or None when mpi4py cannot be imported."""
    from ..mpistack import check_launcher

    check_launcher()  # a clear error, not an abort in MPI_Init, if the MPI stacks are mixed
    try:
        from mpi4py import MPI
    except ImportError:  # pragma: no cover - mpi4py is a dependency
        return None
    return MPI.COMM_WORLD


def rank_size() -> tuple[int, int]:
    comm = world()
    return (0, 1) if comm is None else (comm.Get_rank(), comm.Get_size())


def progress_enabled(quiet: bool) -> bool:
    """Progress bars on rank 0 only, on a terminal, unless --quiet."""
    return not quiet and rank_size()[0] == 0 and sys.stderr.isatty()


def parallel_map(func: Callable[[T], R], items: Sequence[T], quiet: bool = False, desc: str = "") -> list[R]:
    """``[func(x) for x in items]`` computed over the MPI ranks; the full list on every rank."""
    from tqdm import tqdm

    comm = world()
    rank, size = rank_size()
    mine = list(range(rank, len(items), size))
    local: list[tuple[int, bool, object]] = []
    bar = tqdm(total=len(mine), desc=desc, disable=not progress_enabled(quiet), file=sys.stderr,
               unit="item", leave=False)
    for k in mine:
        try:
            local.append((k, True, func(items[k])))
        except Exception as exc:  # noqa: BLE001 - re-raised below on every rank
            local.append((k, False, exc))
            break
        bar.update(1)
    bar.close()
    gathered = comm.allgather(local) if comm is not None and size > 1 else [local]
    merged = sorted((entry for part in gathered for entry in part), key=lambda e: e[0])
    for _, ok, value in merged:
        if not ok:
            raise value  # type: ignore[misc]
    return [value for _, _, value in merged]  # type: ignore[misc]
