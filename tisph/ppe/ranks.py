"""The PPE solve over MPI ranks: ``mpirun -n R python scripts/run.py CASE`` runs the particles on rank 0 and
the Krylov solve on all R ranks.

Rank 0 builds the scene, steps the particles with Taichi's threads and assembles the PPE as before. Each
solve, it splits the rows into R contiguous blocks of about equal non-zero counts (the rows are cell-sorted,
so a block is a slab of the fluid), sends every other rank its block with mpi4py, and all ranks solve one
distributed PETSc system (MPIAIJ): CG or BiCGStab run in parallel, and the preconditioner is PETSc's block
Jacobi with the one-process preconditioner (ICC / ILU) on each rank's block, unless the command line names
another (``-pc_type gamg``, ``-sub_pc_type ...``). Rank 0 gathers the solution and goes on.

The other ranks wait for rank 0's next message in a sleeping poll (a blocking receive would spin on a core
that rank 0's Taichi threads need between the solves). What crosses between the ranks per step is the
matrix block, the right-hand side and the solution: 12 bytes per non-zero, through shared memory on one
machine.

Only the solve is distributed: the particle arrays live on rank 0, so its memory bounds the scene size.
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np

_CMD = 101            # tags of the messages from rank 0
_DATA = 102
_X = 103
_POLL_S = 2.0e-4      # the waiting ranks' poll period: far below a step's solve, far above a context switch


def launched_rank() -> int | None:
    """This process's rank when an MPI launcher started two or more ranks (from the launcher's environment,
    without starting MPI), else None. A one-process MPI start (a singleton, whose variables a child process
    inherits) counts as none."""
    for rank_var, size_var in (("OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"), ("PMI_RANK", "PMI_SIZE")):
        try:
            if int(os.environ.get(size_var, "1")) > 1:
                return int(os.environ[rank_var])
        except (KeyError, ValueError):
            return None
    return None


def _comm():
    from mpi4py import MPI
    return MPI.COMM_WORLD


def world():
    """(rank, size) of MPI_COMM_WORLD: (0, 1) for a plain ``python`` run."""
    c = _comm()
    return c.Get_rank(), c.Get_size()


def row_blocks(indptr, size: int):
    """Row offsets [0, r1, ..., n] splitting a CSR matrix into ``size`` contiguous blocks of about equal
    non-zero counts (each at least one row while there are rows enough)."""
    indptr = np.asarray(indptr)
    n = len(indptr) - 1
    nnz = int(indptr[-1])
    cuts = np.searchsorted(indptr, nnz * np.arange(1, size) / size, side="left")
    cuts = np.clip(cuts, 0, n)
    split = np.concatenate([[0], cuts, [n]]).astype(np.int64)
    return np.maximum.accumulate(split)


class RootLink:
    """Rank 0's side: starts solvers on the other ranks and ships each solve's blocks to them."""

    def __init__(self):
        self.comm = _comm()
        self.size = self.comm.Get_size()
        self.n_solvers = 0
        self.stopped = False

    def _tell(self, msg):
        for r in range(1, self.size):
            self.comm.send(msg, dest=r, tag=_CMD)

    def start_petsc(self):
        """PETSc's initialisation is collective: the other ranks start it with rank 0's."""
        self._tell(("petsc",))

    def new_solver(self, kwargs) -> int:
        sid = self.n_solvers
        self.n_solvers += 1
        self._tell(("new", sid, kwargs))
        return sid

    def send_blocks(self, sid, indptr, indices, data, b, x, symmetric, split):
        """Each other rank's rows (local row pointers from 0), right-hand side and initial guess."""
        n = len(b)
        self._tell(("solve", sid, n, bool(symmetric), split.tolist()))
        for r in range(1, self.size):
            lo, hi = int(split[r]), int(split[r + 1])
            a, e = int(indptr[lo]), int(indptr[hi])
            self.comm.Send(np.ascontiguousarray(indptr[lo:hi + 1] - a, dtype=np.int32), dest=r, tag=_DATA)
            self.comm.Send(np.ascontiguousarray(indices[a:e], dtype=np.int32), dest=r, tag=_DATA)
            self.comm.Send(np.ascontiguousarray(data[a:e], dtype=np.float64), dest=r, tag=_DATA)
            self.comm.Send(np.ascontiguousarray(b[lo:hi], dtype=np.float64), dest=r, tag=_DATA)
            self.comm.Send(np.ascontiguousarray(x[lo:hi], dtype=np.float64), dest=r, tag=_DATA)

    def gather(self, x, split):
        for r in range(1, self.size):
            lo, hi = int(split[r]), int(split[r + 1])
            self.comm.Recv(x[lo:hi], source=r, tag=_X)     # a contiguous slice: received in place

    def stop(self):
        if not self.stopped:
            self.stopped = True
            self._tell(("stop",))


_root_link: RootLink | None = None


def root_link() -> RootLink | None:
    """Rank 0's link to the other ranks, or None for a one-process run."""
    global _root_link
    rank, size = world()
    if size == 1:
        return None
    if rank != 0:
        raise RuntimeError("only rank 0 steps the particles; the other ranks serve the solve")
    if _root_link is None:
        _root_link = RootLink()
    return _root_link


def _wait(comm, source, tag):
    """Receive a pickled message without spinning: poll, and sleep between the polls."""
    req = comm.irecv(source=source, tag=tag)
    while True:
        done, msg = req.test()
        if done:
            return msg
        time.sleep(_POLL_S)


def serve(petsc_args=()) -> int:
    """The loop of a rank other than 0: create the solvers rank 0 creates, take part in every solve, and
    return 0 when rank 0 says stop (at its exit, whatever way it exits). PETSc starts when rank 0's starts
    (with the same options), so a run that ends before it has none to finalize on either side."""
    from .petsc_options import init_petsc
    comm = _comm()
    solvers = {}
    while True:
        msg = _wait(comm, 0, _CMD)
        if msg[0] == "stop":
            return 0
        if msg[0] == "petsc":
            init_petsc(list(petsc_args))
            continue
        if msg[0] == "new":
            from .pressure_solver import PressureSolver
            _, sid, kwargs = msg
            solvers[sid] = PressureSolver(**kwargs)
            continue
        _, sid, n, symmetric, split = msg
        rank = comm.Get_rank()
        m = split[rank + 1] - split[rank]
        indptr = np.empty(m + 1, dtype=np.int32)
        comm.Recv(indptr, source=0, tag=_DATA)
        nnz = int(indptr[-1])
        indices = np.empty(nnz, dtype=np.int32)
        comm.Recv(indices, source=0, tag=_DATA)
        data = np.empty(nnz, dtype=np.float64)
        comm.Recv(data, source=0, tag=_DATA)
        b = np.empty(m, dtype=np.float64)
        comm.Recv(b, source=0, tag=_DATA)
        x = np.empty(m, dtype=np.float64)
        comm.Recv(x, source=0, tag=_DATA)
        solvers[sid].solve_block(n, indptr, indices, data, b, x, symmetric, tuple(split))
        comm.Send(x, dest=0, tag=_X)


def widen_affinity(threads: int | None):
    """mpirun binds each rank to one core by default; rank 0's Taichi threads need the cores the run asks
    for."""
    if not hasattr(os, "sched_getaffinity"):
        return
    have = os.sched_getaffinity(0)
    want = threads or os.cpu_count() or 1
    if len(have) < want:
        try:
            os.sched_setaffinity(0, range(os.cpu_count() or 1))
        except OSError as exc:
            print(f"tisph: rank 0 is bound to {len(have)} cores and could not widen it ({exc}); "
                  "run mpirun with --bind-to none", file=sys.stderr)
