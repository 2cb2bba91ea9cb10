"""The predictor (thesis 2.26) and the divergence of the predicted velocity (2.34).

v*_i = v^n_i + dt (nu_e lap(v)_i + g) with Morris' Laplacian (2.35) over fluid and wall neighbours, nu_e =
nu + nu_num + nu_T (2.43) with the Smagorinsky eddy viscosity when LES is on (a wall particle takes the eddy
viscosity of the fluid particle it faces), plus the wall shear of the wall model where it is on.

nu_num = ``numerical_viscosity`` h^2 / dt is the scheme's own damping of particle-scale motion: a diffusion
number per step, so that it acts on the particle scale as strongly at every resolution and vanishes like h
(with dt ~ h) on the resolved flow. Without it the projection feeds a particle-scale motion in a resting tank
until it saturates at ~0.04 m/s (docs/stability.md).

div(v*)_i = sum_j m_j (v*_j - v*_i).grad W_ij / (rho0 lambda) over fluid and wave-maker cell neighbours
(2.34); the walls enter the PPE through the Neumann term only, unless the adjoint wall pair is on
(``wall_divergence = "body"`` at SGFGP level 0), where each wall neighbour moves with its body, v*_wall =
v_wall + dt (g - a_wall): the adjoint of the pair-closure gradient of :mod:`tisph.sph.corrector`.
"""
import taichi as ti

from .. import backend
from ..kernels import cubic_dwdr, lattice_gradient_moment
from ..kinds import FLUID, VWM, WALL


@ti.data_oriented
class Predictor:
    def __init__(self, ps, grid, prm, dt_f, bodies, les=None, friction=None):
        f = backend.float_type()
        cap = ps.capacity
        self.ps, self.grid, self.dt_f, self.bodies, self.les, self.friction = ps, grid, dt_f, bodies, les, friction
        self.h = prm.h
        self.rho0 = prm.rho0
        self.nu = float(prm.nu)
        self.kappa = float(prm.numerical_viscosity)
        self.g = ti.Vector(list(prm.gravity), dt=f)
        self.eta2 = 1.0e-4 * prm.h ** 2
        self.lam = lattice_gradient_moment(prm.h_factor)
        self.adjoint = prm.adjoint_walls()
        self.has_les = les is not None
        self.has_friction = friction is not None
        self.vs = ti.Vector.field(3, dtype=f, shape=cap)      # v*
        self.div = ti.field(dtype=f, shape=cap)                # div(v*)

    @ti.func
    def _viscous(self, i, j, acc: ti.template()):
        """Morris (2.35) with rho_i = rho_j = rho0; nu_e = nu + nu_num + nu_T (2.43); the wall model's shear."""
        nu = acc.nu0
        xij = self.ps.x[i] - self.ps.x[j]
        r = xij.norm()
        nu_ij = 2.0 * nu
        if ti.static(self.has_les):
            nu_ij = ti.select(self.ps.kind[j] == FLUID, 2.0 * nu + self.les.nu_t[i] + self.les.nu_t[j],
                              2.0 * acc.nu_i)
        F = r * cubic_dwdr(r, self.h) / (r * r + self.eta2)
        acc.lap += self.ps.m[j] * (nu_ij / self.rho0) * F * (self.ps.v[i] - self.ps.v[j])
        if ti.static(self.has_friction):
            acc.lap += self.friction.acceleration(i, j, xij, r)

    @ti.func
    def _divergence(self, i, j, acc: ti.template()):
        """Neighbour j's term of div(v*)_i (2.34): fluid and cells, and with the adjoint pair the walls."""
        kj = self.ps.kind[j]
        # every neighbour is summed, those that do not enter with a zero weight: selects, not branches
        # (a neighbour loop mispredicts branches on the kinds; docs/performance.md)
        use = (kj == FLUID) | (kj == VWM)
        vj = self.vs[j]
        if ti.static(self.adjoint):
            # adjoint wall pair: the wall neighbour moves with the body
            dt = self.dt_f[None]
            wall = kj == WALL
            use |= wall
            vj = ti.select(wall, self.bodies.velocity(j) + dt * (self.g - 0.5 * self.bodies.acceleration(j)), vj)
        xij = self.ps.x[i] - self.ps.x[j]
        r = xij.norm()
        gradW = cubic_dwdr(r, self.h) / ti.max(r, 1e-12 * self.h) * xij
        acc.dv += ti.select(use, self.ps.m[j], 0.0) * (vj - self.vs[i]).dot(gradW)

    @ti.kernel
    def predict(self, n: ti.i32):
        dt = self.dt_f[None]
        for k in range(self.grid.n_fluid()):          # the fluid list: balanced over the threads
            i = self.grid.fluid[k]
            if self.ps.kind[i] == FLUID:
                nu0 = self.nu + self.kappa * self.h * self.h / dt
                acc = ti.Struct(lap=ti.Vector([0.0, 0.0, 0.0]), nu_i=nu0, nu0=nu0)
                if ti.static(self.has_les):
                    acc.nu_i += self.les.nu_t[i]
                self.grid.for_each_neighbor(i, self._viscous, acc)
                self.vs[i] = self.ps.v[i] + dt * (acc.lap + self.g)   # (2.26)
        for i in range(n):
            if self.ps.kind[i] == VWM:
                # a cell's v* is its velocity at t^n plus the gravity predictor: v*_j = U^{n+1} + dt (g - a)
                # is what the Neumann closure p_j - p_i = rho0 (g - a).(x_j - x_i) projects onto U^{n+1},
                # so a resting or uniformly moving fluid next to the cells has no spurious divergence
                self.vs[i] = self.ps.v[i] + dt * (self.g - 0.5 * self.ps.a[i])
            elif self.ps.kind[i] != FLUID:
                self.vs[i] = self.ps.v[i]
        for i in range(n):
            if self.ps.kind[i] != FLUID:
                self.div[i] = 0.0
        for k in range(self.grid.n_fluid()):
            i = self.grid.fluid[k]
            acc = ti.Struct(dv=0.0)
            if self.ps.kind[i] == FLUID:
                self.grid.for_each_neighbor(i, self._divergence, acc)
            self.div[i] = acc.dv / (self.rho0 * self.lam)
