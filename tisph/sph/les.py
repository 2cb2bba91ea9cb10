"""Static Smagorinsky LES (thesis 2.39)-(2.43): nu_T = (Cs d0)^2 |S|, nu_e = nu + nu_T in the viscous term."""
import taichi as ti

from .. import backend
from ..kernels import cubic_dwdr
from ..kinds import FLUID


@ti.data_oriented
class Smagorinsky:
    def __init__(self, ps, grid, prm):
        self.ps, self.grid = ps, grid
        self.h = prm.h
        self.rho0 = prm.rho0
        self.eta2 = 1.0e-4 * prm.h ** 2
        self.cs_delta2 = (prm.cs * prm.d0) ** 2                # (Cs Delta)^2, Delta = d0 (2.39)
        self.nu_t = ti.field(dtype=backend.float_type(), shape=ps.capacity)

    @ti.kernel
    def eddy_viscosity(self, n: ti.i32):
        """nu_T = (Cs d0)^2 |S| (2.39) with the particle strain rate of Violeau and Issa (2.42):
        |S|_i^2 = -sum_j m_j (rho_i + rho_j)/(rho_i rho_j) |u_ij|^2 x_ij.grad W_ij / (2 (r^2 + eta^2))
        (rho = rho0); wall neighbours enter with their SGFGP-mapped velocity. For a linear velocity field
        this sum is G:G (G the velocity gradient), i.e. 2 S:S in pure shear."""
        for i in range(n):
            if self.ps.kind[i] != FLUID:
                self.nu_t[i] = 0.0
        for k in range(self.grid.n_fluid()):          # the fluid list: balanced over the threads
            i = self.grid.fluid[k]
            acc = ti.Struct(s2=0.0)
            self.grid.for_each_neighbor(i, self._strain, acc)
            self.nu_t[i] = self.cs_delta2 * ti.sqrt(ti.max(acc.s2, 0.0))

    @ti.func
    def _strain(self, i, j, acc: ti.template()):
        xij = self.ps.x[i] - self.ps.x[j]
        r = xij.norm()
        uij = self.ps.v[i] - self.ps.v[j]
        acc.s2 -= self.ps.m[j] / self.rho0 * uij.dot(uij) * r * cubic_dwdr(r, self.h) / (r * r + self.eta2)
