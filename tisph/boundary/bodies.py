"""Moving wall bodies: prescribed translations (:mod:`tisph.motion`) of groups of wall particles.

Each wall particle carries the index of its body (``ps.body``, -1 for fixed walls). The body's velocity and
acceleration at the middle of a step enter the wall velocity (SGFGP), the Neumann vector f = g - a_wall and
the guard; after the step the body's particles translate by its displacement over the step.
"""
import numpy as np
import taichi as ti

from .. import backend
from ..kinds import WALL

MAX_BODIES = 16


@ti.data_oriented
class Bodies:
    def __init__(self, ps):
        f = backend.float_type()
        self.ps = ps
        self.v = ti.Vector.field(3, dtype=f, shape=MAX_BODIES)
        self.a = ti.Vector.field(3, dtype=f, shape=MAX_BODIES)
        self.dx = ti.Vector.field(3, dtype=f, shape=MAX_BODIES)    # displacement over the step
        self.bodies = []                                          # tisph.motion.Body, index = ps.body

    @ti.func
    def velocity(self, j):
        """Velocity of particle j's body (zero for a fixed wall); a select, as the neighbour loops want."""
        b = self.ps.body[j]
        return ti.select(b >= 0, self.v[ti.max(b, 0)], ti.Vector([0.0, 0.0, 0.0]))

    @ti.func
    def acceleration(self, j):
        b = self.ps.body[j]
        return ti.select(b >= 0, self.a[ti.max(b, 0)], ti.Vector([0.0, 0.0, 0.0]))

    @ti.kernel
    def _translate(self, n: ti.i32):
        for j in range(n):
            b = self.ps.body[j]
            if self.ps.kind[j] == WALL and b >= 0:
                self.ps.x[j] += self.dx[b]

    def set(self, bodies):
        if len(bodies) > MAX_BODIES:
            raise ValueError(f"at most {MAX_BODIES} moving bodies (got {len(bodies)})")
        self.bodies = list(bodies)
        self.set_kinematics(0.0)

    def set_kinematics(self, t):
        """Velocity and acceleration of every body at time t into the kernel fields."""
        if not self.bodies:
            return
        v = np.zeros((MAX_BODIES, 3))
        a = np.zeros((MAX_BODIES, 3))
        for b, body in enumerate(self.bodies):
            _, v[b], a[b] = body.motion.state(t)
        self.v.from_numpy(v)
        self.a.from_numpy(a)

    def move(self, t0, t1):
        """Translate every body's wall particles by its displacement from t0 to t1."""
        if not self.bodies:
            return
        dx = np.zeros((MAX_BODIES, 3))
        for b, body in enumerate(self.bodies):
            dx[b] = body.motion.displacement(t1) - body.motion.displacement(t0)
        if np.any(dx):
            self.dx.from_numpy(dx)
            self._translate(self.ps.n)

    def max_speed(self, t) -> float:
        """The largest body speed at t (a moving wall sweeps its neighbours along: the adaptive step sees it)."""
        return max([float(np.linalg.norm(b.motion.state(t)[1])) for b in self.bodies], default=0.0)
