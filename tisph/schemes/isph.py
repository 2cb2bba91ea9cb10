"""One stabilized ISPH step (projection, predictor-corrector) with SGFGP walls: the sequence.

Each term lives in a module named after it (docs/method.md maps them to the thesis' equations):

1. neighbours: counting sort by cell and neighbour lists (:mod:`tisph.neighbors`); particles that left
   the domain box (:mod:`tisph.schemes.bookkeeping`);
2. the moving bodies' velocity and acceleration at the middle of the step (:mod:`tisph.boundary.bodies`) and
   the wave makers' cells (:mod:`tisph.vwm`);
3. SGFGP wall velocity and Neumann vector (:mod:`tisph.boundary.sgfgp`);
4. numerical density and free surface (:mod:`tisph.sph.density`);
5. eddy viscosity (:mod:`tisph.sph.les`), predictor and div(v*) (:mod:`tisph.sph.predictor`);
6. the PPE: assembly (:mod:`tisph.ppe.assembly`) and PETSc solve (:mod:`tisph.ppe.pressure_solver`);
7. wall pressure (:mod:`tisph.boundary.sgfgp`);
8. corrector with the wall guard (:mod:`tisph.sph.corrector`, :mod:`tisph.boundary.guard`), pair
   collisions (:mod:`tisph.sph.collisions`), positions with particle shifting (:mod:`tisph.sph.shifting`);
9. bodies and wave makers move; time step control (:mod:`tisph.schemes.timestep`).
"""
import math
import time
from contextlib import contextmanager

import taichi as ti

from .. import backend
from ..boundary import Bodies, SGFGPWalls, WallFriction, WallGuard
from ..errors import StepFailure
from ..kinds import FLUID
from ..ppe.assembly import PPEAssembly
from ..sph import Corrector, DensityAndSurface, PairCollisions, Predictor, Shifting, Smagorinsky
from .bookkeeping import FluidBookkeeping
from .timestep import adaptive_dt, courant_stop


@ti.data_oriented
class ISPHScheme:
    PHASES = ("neighbors", "predictor", "assemble", "solve", "corrector", "bodies", "wavemaker")

    def __init__(self, ps, grid, prm, solver, wavemakers=()):
        """``prm``: the run's :class:`tisph.params.ISPHParams` with dt resolved; ``wavemakers``: the scene's
        :class:`tisph.vwm.VirtualWaveMaker` list (they share one version and one ``follow``)."""
        self.ps, self.grid, self.cfg, self.solver = ps, grid, prm, solver
        self.vwm = list(wavemakers)
        specs = [m.spec for m in self.vwm]
        follow = float(specs[0].follow) if specs else 0.0
        cell_pressure = bool(specs) and int(specs[0].version) == 1
        layer_shifting = max([float(s.shifting) for s in specs if s.version == 1], default=0.0)
        self.cell_pressure = cell_pressure
        self.dt_f = ti.field(dtype=backend.float_type(), shape=())   # the step's dt (it may adapt per step)
        self.dt_f[None] = prm.dt
        self.dt = float(prm.dt)
        self.bodies = Bodies(ps)
        self.walls = SGFGPWalls(ps, grid, prm, self.bodies, self.dt_f, follow, cell_pressure)
        self.guard = WallGuard(ps, grid, prm, self.bodies, self.dt_f)
        self.shifting = Shifting(ps, prm, layer_shifting)
        self.density = DensityAndSurface(ps, grid, prm, self.walls, self.shifting)
        self.les = Smagorinsky(ps, grid, prm) if prm.les else None
        friction = WallFriction(ps, prm, self.walls, self.bodies) if self.walls.friction else None
        self.predictor = Predictor(ps, grid, prm, self.dt_f, self.bodies, self.les, friction)
        self.ppe = PPEAssembly(ps, grid, prm, self.dt_f, self.walls, self.predictor)
        self.corrector = Corrector(ps, grid, prm, self.dt_f, self.walls, self.guard, self.predictor, self.shifting)
        self.collisions = PairCollisions(ps, grid, prm, self.dt_f, self.predictor.vs, self.guard)
        self.books = FluidBookkeeping(ps, grid, prm)
        self.t = 0.0
        self.step_count = 0
        self.timers = {k: 0.0 for k in self.PHASES}
        self.ksp_iterations = []
        self.max_courant = 0.0
        self.last_max_speed = 0.0
        self.dt_min, self.dt_sum, self.n_short_steps = math.inf, 0.0, 0   # steps taken: shortest, sum, < dt
        self.max_shift = 0.0                                   # largest particle shift of the run (m)

    # ------------------------------------------------------------------ set-up
    def set_bodies(self, bodies):
        self.bodies.set(bodies)

    def set_dt(self, dt: float):
        """The next step's dt (the kernels read it from a field, so a new value needs no recompilation)."""
        self.dt = float(dt)
        self.dt_f[None] = self.dt

    def prepare(self):
        """Neighbours, wall velocity and density for the initial state (for probes at t = 0)."""
        self.bodies.set_kinematics(self.t)
        self.grid.update()
        self.walls.wall_velocity(self.ps.n)
        self.density.update(self.ps.n)

    def adaptive_dt(self) -> float:
        speed = max(self.last_max_speed, self.bodies.max_speed(self.t))
        return adaptive_dt(self.cfg, self.dt, speed, self.t)

    @contextmanager
    def _phase(self, name):
        t0 = time.perf_counter()
        yield
        ti.sync()
        self.timers[name] += time.perf_counter() - t0

    # ------------------------------------------------------------------ the step
    def step(self):
        n = self._neighbours()
        with self._phase("wavemaker"):
            self._wavemakers_set_cells()
        with self._phase("predictor"):
            self.walls.wall_velocity(n)
            self.density.update(n)
        with self._phase("wavemaker"):
            for vwm in self.vwm if self.cell_pressure else ():   # version 1: layer I as known values
                vwm.layer_i_rows(self.t + self.dt)
        with self._phase("predictor"):
            if self.les is not None:
                self.les.eddy_viscosity(n)
            self.predictor.predict(n)
        res = self._solve_pressure(n)
        with self._phase("corrector"):
            for vwm in self.vwm if self.cell_pressure else ():   # version 1: layers I and II (4.2)-(4.3)
                vwm.set_record_pressure(self.t + self.dt)
            self.walls.wall_pressure(n)
            self.corrector.correct(n)
            if self.collisions.on:
                self.collisions.apply(n)
            st = self.corrector.advect(n)
        if self.bodies.bodies:
            with self._phase("bodies"):
                self.bodies.move(self.t, self.t + self.dt)
        with self._phase("wavemaker"):
            for vwm in self.vwm:
                vwm.advance(self.t, self.dt)
        self._end_step(n, st)
        return res

    def _neighbours(self) -> int:
        with self._phase("neighbors"):
            self.grid.update()
        n = self.ps.n                    # after the sort: particles removed by the wave maker are gone
        self.books.handle_out_of_grid(self.t)
        # body velocity and acceleration at the middle of the step: the pressure p^{n+1} accelerates the
        # fluid from v^n to v^{n+1}, so the Neumann term carries the wall acceleration of that interval
        self.bodies.set_kinematics(self.t + 0.5 * self.dt)
        return n

    def _wavemakers_set_cells(self):
        if not self.vwm:
            return
        self.ppe.alpha_share.fill(1.0)
        self.shifting.reset()
        shift = self.shifting.coefficient if self.shifting.on else None
        for vwm in self.vwm:
            vwm.set_kinematics(self.t, self.dt, self.ppe.alpha_share, shift)

    def _solve_pressure(self, n):
        with self._phase("assemble"):
            nrows, nnz = self.ppe.assemble()
        with self._phase("solve"):
            p = self.ppe
            if self.cfg.sgfgp_level == 0:
                res = self.solver.solve(*self.ppe.csr(nrows), symmetric=True)
            else:
                res = self.solver.solve_coo(p.coo_i[:nnz], p.indices[:nnz], p.data[:nnz], p.b[:nrows], p.x0[:nrows])
        self.ksp_iterations.append(res.iterations)
        if not res.converged:
            raise StepFailure(f"PPE solver did not converge at step {self.step_count + 1} "
                              f"(t = {self.t + self.dt:.6g} s): {res.reason_name} after {res.iterations} iterations")
        with self._phase("corrector"):
            self.ppe.scatter_solution(n, self.ppe.x0)
        return res

    def _end_step(self, n, st):
        cfg = self.cfg
        self.t += self.dt
        self.step_count += 1
        self.dt_min = min(self.dt_min, self.dt)
        self.dt_sum += self.dt
        self.n_short_steps += self.dt < cfg.dt * (1 - 1e-9)
        self.last_max_speed = float(st[0])
        self.max_shift = max(self.max_shift, float(st[2]))
        courant = self.last_max_speed * self.dt / cfg.h
        self.max_courant = max(self.max_courant, courant)
        if st[1] > 0:
            raise StepFailure(f"NaN velocity in {int(st[1])} particles at t = {self.t:.6g} s")
        if courant > cfg.courant_max:
            courant_stop(cfg, courant, self.t, self.ps.x.to_numpy()[:n], self.ps.v.to_numpy()[:n],
                         self.ps.kind.to_numpy()[:n] == FLUID)

    # ------------------------------------------------------------------ views for diagnostics and tests
    def fluid_totals(self, n):
        return self.books.fluid_totals(n)

    @property
    def n_removed(self):
        return self.books.n_removed

    @property
    def vs(self):
        return self.predictor.vs

    @property
    def wet(self):
        return self.walls.wet

    @property
    def nu_t(self):
        return self.les.nu_t

    def wall_velocity(self, n):
        self.walls.wall_velocity(n)

    def wall_pressure(self, n):
        self.walls.wall_pressure(n)

    def csr(self, nrows=None):
        return self.ppe.csr(nrows)
