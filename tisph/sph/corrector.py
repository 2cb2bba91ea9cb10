"""The corrector (thesis 2.28)-(2.29): v^{n+1} = v* - dt/rho0 grad(p), x^{n+1} = x^n + dt v^{n+1}.

The pressure gradient is the symmetric form (2.33) divided by the lattice moment lambda, or (default
``pressure_gradient = "corrected"``) the renormalised difference form sum_j V_j (p_j - p_i) grad W_ij with
the inverse of the moment matrix M = sum_j V_j x_ji (x) grad W_ij (exact for linear fields; the symmetric form
where M is singular). Wall neighbours carry their SGFGP pressure (3.13); with the adjoint wall pair
(``wall_divergence = "body"`` at level 0) they carry the level-0 pair closure p_j = p_i + rho0 f.(x_j - x_i)
instead, the gradient whose adjoint is the divergence of :mod:`tisph.sph.predictor`, so that the projection
cannot create kinetic energy at the walls. The wall guard (:mod:`tisph.boundary.guard`) then limits the
speed into the walls. The positions move in a kernel of their own: the gradients read the neighbours'
positions, which must all be those of the start of the step.
"""
import taichi as ti

from .. import backend
from ..kernels import cubic_dwdr, lattice_gradient_moment
from ..kinds import FLUID, WALL


@ti.data_oriented
class Corrector:
    def __init__(self, ps, grid, prm, dt_f, walls, guard, predictor, shifting):
        self.ps, self.grid, self.dt_f = ps, grid, dt_f
        self.walls, self.guard, self.predictor, self.shifting = walls, guard, predictor, shifting
        self.h = prm.h
        self.rho0 = prm.rho0
        self.lam = lattice_gradient_moment(prm.h_factor)
        self.corrected_gradient = prm.pressure_gradient == "corrected"
        self.pair_gradient = prm.adjoint_walls()
        # with pair collisions the predictor's v* field holds the displacement velocity (tisph.sph.collisions)
        self.collided = float(prm.collision_distance) > 0.0
        self.stats = ti.field(dtype=backend.float_type(), shape=3)   # 0 max speed, 1 NaN count, 2 largest shift

    @ti.func
    def _gradient(self, i, j, acc: ti.template()):
        """Neighbour j's terms of the symmetric (2.33) and the difference gradient and of the moment matrix."""
        h = self.h
        xij = self.ps.x[i] - self.ps.x[j]
        r = xij.norm()
        gradW = cubic_dwdr(r, h) * xij / ti.max(r, 1e-12 * h)
        V = self.ps.m[j] / self.rho0
        pj = self.ps.p[j]
        if ti.static(self.pair_gradient):
            # the level-0 pair closure p_j = p_i + rho0 f.(x_j - x_i) (3.12) for a wall neighbour, as in the PPE;
            # a select, not a branch: the kinds of a particle's neighbours follow no pattern a predictor learns
            pj = ti.select(self.ps.kind[j] == WALL,
                           self.ps.p[i] - self.rho0 * self.walls.neumann(i, j).dot(xij), pj)
        acc.gsym += V * (self.ps.p[i] + pj) * gradW                    # (2.33), rho = rho0
        if ti.static(self.corrected_gradient):
            acc.gdif += V * (pj - self.ps.p[i]) * gradW
            acc.M += V * (-xij).outer_product(gradW)

    @ti.kernel
    def correct(self, n: ti.i32):
        dt = self.dt_f[None]
        self.stats[0] = 0.0
        self.stats[1] = 0.0
        self.stats[2] = 0.0
        for k in range(self.grid.n_fluid()):          # the fluid list: balanced over the threads
            i = self.grid.fluid[k]
            if self.ps.kind[i] == FLUID:
                acc = ti.Struct(gsym=ti.Vector([0.0, 0.0, 0.0]), gdif=ti.Vector([0.0, 0.0, 0.0]),
                                M=ti.Matrix.zero(float, 3, 3))
                self.grid.for_each_neighbor(i, self._gradient, acc)
                gsym, gdif, M = acc.gsym, acc.gdif, acc.M
                grad = gsym / self.lam
                if ti.static(self.corrected_gradient):
                    if ti.abs(M.determinant()) > 0.1:
                        grad = M.inverse().transpose() @ gdif
                vnew = self.predictor.vs[i] - dt / self.rho0 * grad            # (2.28)
                vnew = self.guard.limit(i, vnew)
                self.ps.a[i] = (vnew - self.ps.v[i]) / dt
                self.ps.v[i] = vnew
                s = vnew.norm()
                if s != s:
                    ti.atomic_add(self.stats[1], 1.0)
                else:
                    ti.atomic_max(self.stats[0], s)

    @ti.kernel
    def advect(self, n: ti.i32) -> ti.types.vector(3, float):
        """x^{n+1} = x^n + dt v^{n+1} (2.29), plus the particle shift where shifting is on; returns the step's
        (max speed, NaN count, largest shift). After pair collisions v^{n+1} is the collided velocity limited
        by the wall guard (:mod:`tisph.sph.collisions`)."""
        dt = self.dt_f[None]
        for k in range(self.grid.n_fluid()):
            i = self.grid.fluid[k]
            if self.ps.kind[i] == FLUID:
                vel = self.ps.v[i]
                if ti.static(self.collided):
                    vel = self.predictor.vs[i]
                dx = dt * vel                                                  # (2.29)
                if ti.static(self.shifting.on):
                    ds = self.shifting.displacement(i, dt)
                    ti.atomic_max(self.stats[2], ds[3])
                    dx += ti.Vector([ds[0], ds[1], ds[2]])
                self.ps.x[i] += dx
        return ti.Vector([self.stats[0], self.stats[1], self.stats[2]])
