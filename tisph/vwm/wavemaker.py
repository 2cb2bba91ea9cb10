"""The matrix-arrayed virtual wave maker (thesis chapter 4; METHOD.md "Virtual wave maker").

Cells of size d0 on an :class:`~tisph.vwm.plane.InflowPlane`, three columns deep, one VWM particle per cell
(kind VWM: a boundary particle with prescribed velocity). Each row r (one line position x one height) has
its travel L_r, moved along the main-flow direction only (4.1):

    L_r^{n+1} = L_r^n + dt U_lv0(t^{n+1/2}) . N_f,     |L_r| <= L_max = d0.

* **inflow**: when L_r reaches d0, the front cell (column 0) releases its particle as a FLUID particle with
  the current Level-0 velocity, the queue shifts one column toward the water and a new cell particle
  enters at the back (column 2); L_r -= d0;
* **outflow**: when L_r reaches -d0, the back cell wraps to the front (L_r += d0), and every fluid particle
  that has moved into the wave maker (xi < L_r, behind the front face of the cells) is removed;
* over a varying bed (``InflowPlane.bed``) each line position's rows start at its own bed;
* only rows below the local Level-0 water level are active: by default (``top_row = "fraction"``) every row
  whose bottom is below it, the part-wet top row releasing the share phi = (level - bottom)/d0 of its full
  cells (the others are dropped), so that the cells hold the whole water column and the released volume is
  the record's flux u x level; ``top_row = "centre"`` (4.1 as written) takes the rows whose centre is
  below; a row that falls dry loses its three particles and keeps its travel L_r, a row that becomes wet
  gets three (at the kept L_r, 0 at the first wetting), so that the travel integrates the record's flux
  over every wet interval;
* the Level-0 velocity and water level are taken, in version 2, at the first fluid layer, xi = +d0/2 ahead
  of the plane (where the cells' velocity reaches the fluid; :mod:`tisph.vwm.records`) and, in version 1, at
  the front cells' centres, xi = -d0/2 (``level0_xi``, in d0, overrides either);
* every cell particle of a row carries the row's Level-0 velocity U (full vector, uniform over depth for a
  2D Level-0) and acceleration a = dU/dt; the Neumann vector of the SGFGP closure is f = g - a.

Pressure (4.2):

* **version 2** (default, 4.2.2): the cell particles take part in the PPE like SGFGP level-0 wall particles
  (p_j = p_i + rho0 f.(x_j - x_i) in the assembly; for the gradient, the fluid pressures around the cell
  carried to it with f); their velocity enters div(v*), and the Neumann vector carries the projection's
  normal-velocity term f += max(follow (v_i - U).n / dt, -|g|) n (n = -N_f; ``follow`` = 0.5 by default), so
  that the fluid next to the cells moves with them: without it the fluid overtook the retreating cells during
  outflow (measured, vwm_coupling at d0 = 0.2 over 6 s: 314 particles removed against 134 created with
  follow = 0, 200 with 0.5, 178 with 1; follow = 1 let vwm_zoom blow up at t = 2.2 s, 0.5 runs through). The
  pull on fluid that lags behind retreating cells is at most g: unbounded, it drove the pressure in front of
  the cells to -10 kPa in the Monai zone's 4 cm of water and threw particles out at 3 m/s; without any pull
  (a one-sided term) vwm_coupling's head deviation grew from 0.021 to 0.033.
  The relaxation coefficient is alpha = 0 in
  transition layer A (``layers_a`` = 2 cells ahead of the plane) and ramps linearly to alpha across layer B
  (``layers_b`` = 3) (4.4)-(4.5). Only Level-0 velocity is needed.
* **version 1** (4.2.1): the cell particles carry the Level-0 pressure as known (Dirichlet) neighbours of the
  PPE; fluid pressures in layer I (``layers_i`` = 5) are the Level-0 pressure (``layer_i = "dirichlet"``: known
  rows of the PPE; ``"overwrite"``: solved, then overwritten, the thesis' order) and in
  layer II (``layers_ii`` = 15) blended, p = w P_lv0 + (1 - w) p_sph, w = (L_II - l)/L_II (4.2)-(4.3).

Capacity: the ParticleSet is sized once from an upper bound of what the wave maker can create over the run
(:meth:`VirtualWaveMaker.capacity_bound`: for every row, the positive travel integrated from the record,
over d0, plus the row's three cells), so no step reallocates; removed particles (kind GONE) are compacted
away by the next neighbour sort.
"""

import numpy as np
import taichi as ti

from .. import backend
from ..kinds import FLUID, GONE, VWM
from .spec import WaveMakerSpec


@ti.data_oriented
class VirtualWaveMaker:
    def __init__(self, ps, spec: WaveMakerSpec, mass: float, rho0: float, gravity, cell_base: int = 0):
        errs = spec.validate()
        if errs:
            raise ValueError("; ".join(errs))
        self.ps, self.spec = ps, spec
        pl = spec.plane
        self.plane = pl
        self.d0 = float(pl.d0)
        self.mass = float(mass)
        self.rho0 = float(rho0)
        self.g = np.asarray(gravity, float)
        self.version = int(spec.version)
        self.R = pl.n_rows
        # several wave makers share the particle set: this one's cell ids are cell_base + r * 3 + c
        self.cell_base = int(cell_base)
        f = backend.float_type()
        R = max(1, self.R)
        self.base = ti.Vector.field(3, dtype=f, shape=R)       # row centre on the plane
        self.L = ti.field(dtype=f, shape=R)
        self.U = ti.Vector.field(3, dtype=f, shape=R)
        self.A = ti.Vector.field(3, dtype=f, shape=R)
        self.event = ti.field(dtype=ti.i32, shape=R)
        self.active = ti.field(dtype=ti.i32, shape=R)
        self.bed = ti.field(dtype=f, shape=pl.n_s)             # each line position's bed above the origin
        self.bed.from_numpy(pl.bed_zl)
        # 0 appended, 1 emitted, 2 fluid removed, 3 cells removed, 4 fluid removed behind a dry row,
        # 5 front cells dropped (a part-wet top row's releases beyond its wet fraction, top_row = fraction)
        self.counter = ti.field(dtype=ti.i32, shape=6)
        self.nf = ti.Vector(list(pl.n_f), dt=f)
        self.es = ti.Vector(list(pl.e_s), dt=f)
        self.o = ti.Vector(list(pl.o), dt=f)
        s, zl = pl.row_s_z()
        self.row_s, self.row_z = s, zl
        self.base.from_numpy(pl.point(np.zeros_like(s), s, zl))
        self.L_np = np.zeros(self.R)
        self.L_dry = np.zeros(self.R)   # a row's travel when it fell dry, resumed when it is wet again
        self.E = np.zeros(self.R)       # top_row = fraction: a part-wet row's accumulated share of releases
        self.n_dropped = 0
        self.active_np = np.zeros(self.R, dtype=np.int32)
        self.U_np = np.zeros((self.R, 3))
        self._end = None            # (U, wet, t, phi) of the Level-0 state at the end of the current step
        # running totals (probes.csv)
        self.n_created = 0          # fluid particles released
        self.n_removed = 0          # fluid particles removed
        self.n_removed_dry = 0      # of which behind a dry (inactive) row
        self.volume_flux = 0.0
        self.momentum_flux = 0.0
        self.volume_in = 0.0                # m^3: the Level-0 volume through the cells since the start (sum of flux dt)
        self.volume_pending = 0.0           # m^3: of which not yet released (or removed) as particles
        self.events_in = 0
        self.events_out = 0

    # ----------------------------------------------------------------- capacity
    @staticmethod
    def capacity_bound_for(spec, t_end: float, dt: float) -> int:
        """Upper bound of the particles the wave maker can add over [0, t_end]: per row, the positive
        travel of (4.1) over d0 (each release needs a full d0 of it) plus one, and its three cells (a row
        that falls dry and becomes wet again re-creates them: counted per wetting)."""
        src, pl = spec.source, spec.plane
        s, zl = pl.row_s_z()
        tt = np.arange(int(round(t_end / dt)) + 1) * dt        # the step ends, as the run samples them
        travel = np.zeros(pl.n_rows)
        wettings = np.zeros(pl.n_rows)
        ss = (np.arange(pl.n_s) + 0.5) * pl.d0
        prev = None
        for a, b in zip(tt[:-1], tt[1:]):
            un = np.asarray(src.velocity(0.5 * (a + b), s, zl, spec.xi0 * pl.d0)) @ pl.n_f
            travel += np.maximum(un, 0.0) * (b - a)
            lev = np.asarray(src.level(b, ss, spec.xi0 * pl.d0))
            wet = spec.wet_fraction(zl.reshape(pl.n_s, pl.n_z), lev) > 0.0
            if prev is None:
                wettings += wet
            else:
                wettings += wet & ~prev
            prev = wet
        return int(np.sum(np.ceil(travel / pl.d0) + 2) + 3 * np.sum(np.maximum(wettings, 1)))

    # ----------------------------------------------------------------- host: row state
    def _level0(self, t):
        src = self.spec.source
        # version 2: at the first fluid layer, xi = +d0/2 (the cells' velocity reaches the fluid there);
        # version 1: at the front cells, xi = -d0/2, where the recorded pressure is applied as well
        xi = self.spec.xi0 * self.d0
        u = np.asarray(src.velocity(t, self.row_s, self.row_z, xi), float).reshape(self.R, 3)
        lev = np.asarray(src.level(t, (np.arange(self.plane.n_s) + 0.5) * self.d0, xi), float)
        phi = self.spec.wet_fraction(self.row_z.reshape(self.plane.n_s, self.plane.n_z), lev)
        return u, (phi > 0.0).astype(np.int32), phi

    def set_kinematics(self, t, dt, alpha_share, shift_coefficient=None):
        """Before the pressure solve of the step [t, t + dt]: the cells' velocity U(t + dt/2) and acceleration
        dU/dt (the walls take the Neumann vector f = g - a from them); version 2 multiplies the fluid's
        relaxation share ``alpha_share`` (a field reset to 1 before each step) by the layer factors
        (4.4)-(4.5); version 1 raises the shifting coefficient ``shift_coefficient`` (a field, None when
        shifting is off) in its transition layers."""
        # the Level-0 state at t + dt is needed again by advance(): sample it once per step
        u0 = self._end[0] if self._end is not None and self._end[2] == t else self._level0(t)[0]
        u1, wet1, phi1 = self._level0(t + dt)
        self._end = (u1, wet1, t + dt, phi1)
        self.U_np = self._level0(t + 0.5 * dt)[0]
        acc = (u1 - u0) / dt
        self.U.from_numpy(self.U_np)
        self.A.from_numpy(acc)
        self._set_cells(self.ps.n)
        if self.version == 1 and shift_coefficient is not None and self.spec.shifting > 0:
            self._shift_factors(self.ps.n, float((self.spec.layers_i + self.spec.layers_ii) * self.d0),
                                float(self.plane.width), float(self.spec.shifting), shift_coefficient)
        if self.version == 2:
            self._alpha_factors(self.ps.n, float(self.spec.layers_a * self.d0), float(self.spec.layers_b * self.d0),
                                float(self.plane.width), alpha_share)

    def start(self, t=0.0):
        """Create the cells of the rows that are wet at t (L = 0)."""
        _, wet, _ = self._level0(t)
        ev = np.where(wet == 1, 2, 0).astype(np.int32)
        self.U_np = self._level0(t)[0]
        self.U.from_numpy(self.U_np)
        self.A.from_numpy(np.zeros((self.R, 3)))
        self.L_np[:] = 0.0
        self.L.from_numpy(self.L_np)
        self.active_np = wet
        self.active.from_numpy(wet)
        self.event.from_numpy(ev)
        self._apply(t)

    def advance(self, t, dt):
        """After the corrector of the step [t, t + dt]: travel (4.1), releases, wraps, wet/dry rows and
        removal of fluid inside the wave maker."""
        if self._end is not None and self._end[2] == t + dt:
            wet, phi = self._end[1], self._end[3]
        else:
            _, wet, phi = self._level0(t + dt)
        un = self.U_np @ self.plane.n_f
        if self.spec.travel == "column":
            # one travel per line position: the wet rows' mean normal velocity (a flat cell front)
            U2 = un.reshape(self.plane.n_s, self.plane.n_z)
            w2 = wet.reshape(self.plane.n_s, self.plane.n_z).astype(float)
            mean = (U2 * w2).sum(axis=1) / np.maximum(w2.sum(axis=1), 1.0)
            un = np.repeat(mean, self.plane.n_z)
        ev = np.zeros(self.R, dtype=np.int32)
        was = self.active_np
        on = (wet == 1) & (was == 0)
        off = (wet == 0) & (was == 1)
        keep = (wet == 1) & (was == 1)
        L = self.L_np
        L[keep] += dt * un[keep]
        emit = keep & (L >= self.d0)
        wrap = keep & (L <= -self.d0)
        L[emit] -= self.d0
        L[wrap] += self.d0
        if np.any(np.abs(L[keep]) >= self.d0):
            from ..errors import StepFailure
            raise StepFailure("virtual wave maker: a row travelled more than d0 in one step (Level-0 velocity "
                               "times dt > d0); reduce dt")
        # a row that falls dry keeps its unreleased travel and resumes it when it is wet again: resetting it
        # lost the record's volume at every flicker of the surface rows (wavemaker_reference record at
        # d0 = 0.2: 198 wet/dry events in 6 s, 22.7 particles of inflow lost against a net of -2)
        self.L_dry[off] = L[off]
        L[on] = self.L_dry[on]
        L[off] = 0.0
        ev[emit] = 1
        if self.spec.top_row == "fraction":
            # a part-wet row releases the share phi of its full cells; the rest of its releases are dropped
            part = emit & (phi < 1.0)
            self.E[part] += phi[part]
            rel = part & (self.E >= 1.0 - 1e-12)
            self.E[rel] -= 1.0
            ev[part & ~rel] = 3
        ev[wrap] = -1
        ev[on] = 2
        ev[off] = -2
        self.events_in += int(emit.sum())
        self.events_out += int(wrap.sum())
        self.active_np = wet
        act = wet == 1
        area = self.d0 * self.d0
        self.volume_flux = float(np.sum((un * phi)[act]) * area)
        self.volume_in += self.volume_flux * dt
        # what has crossed the plane but is not yet a particle: each wet row's travel times its wet share,
        # and the part-wet rows' accumulated release shares (negative travel: fluid not yet removed)
        self.volume_pending = float(np.sum((L * phi)[act]) * area + np.sum(self.E) * area * self.d0)
        self.momentum_flux = float(self.rho0 * np.sum((un * un * phi)[act]) * area)
        self.L.from_numpy(L)
        self.active.from_numpy(wet)
        self.event.from_numpy(ev)
        self._apply(t + dt)

    def _apply(self, t):
        n0 = self.ps.n
        self.counter.from_numpy(np.zeros(6, dtype=np.int32))
        self._update_cells(n0, self.ps.next_pid, float(self.spec.remove_depth * self.d0), float(self.plane.width),
                           float(self.plane.height))
        cnt = self.counter.to_numpy()
        k = int(cnt[0])
        if n0 + k > self.ps.capacity:
            from ..errors import StepFailure
            raise StepFailure(f"virtual wave maker: particle capacity {self.ps.capacity} exceeded")
        self.ps.n = n0 + k
        self.ps.next_pid += k
        self.n_created += int(cnt[1])
        self.n_removed += int(cnt[2])
        self.n_removed_dry += int(cnt[4])
        self.n_dropped += int(cnt[5])
        if self.version == 1:
            self.set_record_pressure(t, cells_only=True)

    # ----------------------------------------------------------------- kernels
    @ti.func
    def cell_x(self, r, c):
        return self.base[r] + (self.L[r] - (c + 0.5) * self.d0) * self.nf

    @ti.kernel
    def _update_cells(self, n: ti.i32, pid0: ti.i32, rm_depth: ti.f64, width: ti.f64, height: ti.f64):
        d0 = self.d0
        cb = ti.static(self.cell_base)
        for i in range(n):
            if self.ps.kind[i] == VWM and cb <= self.ps.cell[i] < cb + 3 * ti.static(self.R):
                cid = self.ps.cell[i] - cb
                r = cid // 3
                c = cid % 3
                ev = self.event[r]
                if ev == -2:
                    self.ps.kind[i] = GONE
                    self.ps.cell[i] = -1
                    ti.atomic_add(self.counter[3], 1)
                else:
                    if ev == 1 or ev == 3:
                        c -= 1
                    elif ev == -1:
                        c += 1
                        if c == 3:
                            c = 0
                    if c < 0 and ev == 3:
                        # a part-wet top row's release beyond its wet fraction: the front cell is dropped
                        self.ps.kind[i] = GONE
                        self.ps.cell[i] = -1
                        ti.atomic_add(self.counter[5], 1)
                    elif c < 0:
                        # release (4.1): the front cell's particle becomes water at its place, L_old - d0/2
                        self.ps.x[i] = self.base[r] + (self.L[r] + 0.5 * d0) * self.nf
                        self.ps.kind[i] = FLUID
                        self.ps.cell[i] = -1
                        self.ps.v[i] = self.U[r]
                        self.ps.a[i] = ti.Vector([0.0, 0.0, 0.0])
                        self.ps.p[i] = 0.0
                        ti.atomic_add(self.counter[1], 1)
                    else:
                        self.ps.cell[i] = cb + r * 3 + c
                        self.ps.x[i] = self.cell_x(r, c)
                        self.ps.v[i] = self.U[r]
            elif self.ps.kind[i] == FLUID:
                # fluid that has moved into the wave maker is removed
                rel = self.ps.x[i] - self.o
                xi = rel.dot(self.nf)
                s = rel.dot(self.es)
                if 0.0 <= s < width and xi < 0.0:
                    zl = rel[2]
                    ns = ti.min(int(ti.floor(s / d0)), ti.static(self.plane.n_s) - 1)
                    iz = ti.min(ti.max(int(ti.floor((zl - self.bed[ns]) / d0)), 0), ti.static(self.plane.n_z) - 1)
                    r = ns * ti.static(self.plane.n_z) + iz
                    lim = -rm_depth
                    if self.active[r] == 1:
                        lim = self.L[r] - rm_depth
                    if xi < lim:
                        self.ps.kind[i] = GONE
                        ti.atomic_add(self.counter[2], 1)
                        if self.active[r] == 0:
                            ti.atomic_add(self.counter[4], 1)
        for r in range(self.R):
            ev = self.event[r]
            if ev == 1 or ev == 2 or ev == 3:
                c_first = 0 if ev == 2 else 2
                for c in range(c_first, 3):
                    k = ti.atomic_add(self.counter[0], 1)
                    self.ps.init_particle(n + k, self.cell_x(r, c), self.U[r], VWM, self.mass, cb + r * 3 + c,
                                         pid0 + k)
                    self.ps.nw[n + k] = -self.nf
                    self.ps.d[n + k] = 0.0

    @ti.kernel
    def _set_cells(self, n: ti.i32):
        cb = ti.static(self.cell_base)
        for i in range(n):
            if self.ps.kind[i] == VWM and cb <= self.ps.cell[i] < cb + 3 * ti.static(self.R):
                r = (self.ps.cell[i] - cb) // 3
                self.ps.v[i] = self.U[r]
                self.ps.a[i] = self.A[r]

    @ti.kernel
    def _alpha_factors(self, n: ti.i32, la: ti.f64, lb: ti.f64, width: ti.f64, share: ti.template()):
        for i in range(n):
            w = 1.0
            if self.ps.kind[i] == FLUID and share[i] > 0.0:
                rel = self.ps.x[i] - self.o
                xi = rel.dot(self.nf)
                s = rel.dot(self.es)
                if 0.0 <= s < width:
                    if xi < la:
                        w = 0.0                                   # layer A (4.4)
                    elif xi < la + lb:
                        w = (xi - la) / lb                        # layer B (4.5)
            share[i] *= w                          # several wave makers: the product (reset each step)

    @ti.kernel
    def _shift_factors(self, n: ti.i32, depth: ti.f64, width: ti.f64, a: ti.f64, coefficient: ti.template()):
        for i in range(n):
            if self.ps.kind[i] == FLUID:
                rel = self.ps.x[i] - self.o
                xi = rel.dot(self.nf)
                s = rel.dot(self.es)
                if 0.0 <= s < width and 0.0 <= xi < depth:
                    coefficient[i] = ti.max(coefficient[i], a)

    # ----------------------------------------------------------------- version 1: Level-0 pressure
    def _interior_fluid_ahead(self, depth):
        """Host copies (n, kind, surface flags, pressure) and plane coordinates (xi, s, zl) of the live
        particles, with the mask of interior (not Dirichlet) fluid particles on the plane's width within
        ``depth`` m ahead of it."""
        n = self.ps.n
        kind = self.ps.kind.to_numpy()[:n]
        surf = self.ps.surface.to_numpy()
        xi, s, zl = self.plane.local(self.ps.x.to_numpy()[:n])
        fl = ((kind == FLUID) & (surf[:n] == 0) & (s >= 0) & (s < self.plane.width) & (xi >= 0)
              & (xi < depth))
        return n, kind, surf, self.ps.p.to_numpy(), xi, s, zl, fl

    def layer_i_rows(self, t):
        """Version 1, ``layer_i = "dirichlet"``: before the assembly, the interior fluid rows of layer I become
        known values, the Level-0 pressure at t (the value the overwrite gives them after the solve), so that
        the PPE solution in layer II is continuous with layer I at their interface. They carry the known-row flag
        ``surface = 1`` for the step (snapshots show them so)."""
        if self.spec.layers_i <= 0 or self.spec.layer_i != "dirichlet":
            return
        n, _, surf, p, xi, s, zl, fl = self._interior_fluid_ahead(self.spec.layers_i * self.d0)
        if not fl.any():
            return
        p[:n][fl] = self.spec.source.pressure(t, xi[fl], s[fl], zl[fl])
        surf[:n][fl] = 1
        self.ps.p.from_numpy(p)
        self.ps.surface.from_numpy(surf)

    def set_record_pressure(self, t, cells_only=False):
        """Version 1: the cell particles (and, after the solve, the fluid in layers I and II) take the
        Level-0 pressure (4.2)-(4.3); free-surface particles (and the known rows of layer I) keep their value."""
        l1 = self.spec.layers_i * self.d0
        l2 = self.spec.layers_ii * self.d0
        n, kind, _, p, xi, s, zl, fl = self._interior_fluid_ahead(l1 + l2)
        src = self.spec.source
        cells = kind == VWM
        if cells.any():
            p[:n][cells] = src.pressure(t, xi[cells], s[cells], zl[cells])
        if not cells_only and fl.any():
            p0 = src.pressure(t, xi[fl], s[fl], zl[fl])
            w = np.where(xi[fl] < l1, 1.0, (l2 - (xi[fl] - l1)) / l2 if l2 > 0 else 0.0)
            p[:n][fl] = w * p0 + (1 - w) * p[:n][fl]
        self.ps.p.from_numpy(p)

    # ----------------------------------------------------------------- diagnostics
    def columns(self):
        return ["vwm_created", "vwm_removed", "vwm_removed_dry", "vwm_volume_flux", "vwm_momentum_flux", "vwm_cells",
                "vwm_volume_in", "vwm_volume_pending"]

    def row(self):
        return [float(self.n_created), float(self.n_removed), float(self.n_removed_dry), self.volume_flux,
                self.momentum_flux, float(3 * int(self.active_np.sum())), self.volume_in,
                self.volume_pending]
