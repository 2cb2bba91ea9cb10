"""Level-0 model: nonlinear shallow water in flux form, staggered grid, leap-frog (TUNAMI-N2 style).

Unknowns (Arakawa C grid; METHOD.md "Level-0", thesis 1.1.3 / 5.1; Imamura, Yalciner & Ozyurt,
TUNAMI-N2 manual 2006; Goto et al. 1997):

* ``eta[i, j]`` surface elevation above the still water level and ``h[i, j]`` still depth (positive down; land
  has h < 0) at cell centres x_i = x0 + i dx, y_j = y0 + j dy (i < nx, j < ny); D = eta + h >= 0 total depth;
* ``M[i, j]`` = integral of u over depth at the x-face x_i - dx/2 (i = 0..nx: face 0 and face nx are the
  left and right boundaries), ``N[i, j]`` the same for v at y_j - dy/2 (j = 0..ny).

Leap-frog: eta lives at whole steps n, M and N at half steps n + 1/2. One step is

1. continuity  eta^{n+1} = eta^n - dt (dM/dx + dN/dy)^{n+1/2};  D = eta + h, a cell with D < eps_dry is dry,
   negative depths are clipped to 0 (eta = -h);
2. momentum    M^{n+3/2} (1 + f) = M^{n+1/2} (1 - f) - dt g D_f d(eta^{n+1})/dx - dt [d(M^2/D)/dx + d(MN/D)/dy]
   with f = dt g n^2 sqrt(M^2 + Nbar^2) / (2 D_f^{7/3}) (Manning, semi-implicit), first-order upwind
   convection (the upwind side chosen by the sign of M, resp. of the 4-point average Nbar) and the same in y:
   by default (``convection_depth = "downstream"``) the flux of momentum leaving a face's downstream cell is
   the face's velocity squared times that cell's depth, u_f^2 D_cell (for the cross term u_f v_f times the
   depth at the downstream corner, v being the four neighbouring y-faces' discharge over their own mean
   depth: dividing their mean N by the x-face's depth, as the face form does, reads a shoreline film's N
   with the wrong depth, up to 100 m/s in Thacker's first steps), so that the difference across a face takes two cell depths on either
   side of it: exact to second order for a uniform current over a curved bed. ``"face"`` is TUNAMI-N2's
   upwinded face flux M^2/D_f, whose difference is shifted by dx/2 upstream: a drag u^2 (dx/2) |h''| per
   area that damps a uniform current (Thacker: amplitude 0.943 after one period at dx = 0.02, against
   0.985 with "downstream"; Monai run-up 0.072 m against 0.089 m; docs/method.md);
3. commit: the previous fluxes are kept so that outputs can average M, N over the two leap-frog levels
   (M(t^{n+1}) ~ (M^{n+1/2} + M^{n+3/2}) / 2, aligned with eta^{n+1}).

Moving shoreline (Imamura 1995): a face between two wet cells uses D_f = (D_L + D_R)/2. Between a wet and a
dry cell it carries water only if the wet surface stands above the dry ground (eta_wet > -h_dry), with
D_f = eta_wet + h_dry; otherwise, and between two dry cells, the flux is zero. A shoreline face (one side dry)
keeps the upwind advection of momentum from the wet face behind it, the upwind side taken from the neighbours'
flow while the face is still closed (M = 0): the front then moves with the flow instead of waiting for the
surface gradient alone (measured: plane-beach run-up error 4.1 % -> 0.7 % at dx = 0.0125 d, Thacker slope error
7.9 % -> 5.5 % at dx = 0.02). The face behind a receding shoreline (its upstream cell the last wet one, so
its upstream face has a dry side) advects with its own velocity, u^2 (D_downstream - D_upstream) / dx: without
that term it kept its discharge while the film drained and u = M / D_f grew (Thacker at cfl 0.3: shoreline
3 -> 2 cells; downstream form only). Other advection from a face with a dry side is left out, and each face may take at most
a quarter of the upwind cell's water per step (positivity; without it the thin films blow up). A lake at rest (eta = 0 on every wet cell, M = N = 0) is then an exact discrete
steady state: every pressure gradient between wet cells is zero and no wet/dry face opens.

Boundaries per side (``left`` x = x0, ``right``, ``bottom`` y = y0, ``top``):

* ``wall``: zero normal flux;
* ``open``: radiation M = -s c eta (s = +1 on left/bottom, -1 on right/top, c = sqrt(g h));
* ``inflow``: characteristic incident wave M = s c (2 eta_in(t) - eta), absorbing what comes back;
* ``level``: prescribed total water level eta_in(t) in a ghost cell (with the boundary cell's depth), the
  boundary flux from the momentum equation (no convection).

Cost (docs/performance.md, "Level-0"): each face's depth D_f, velocity M / D_f and the cross velocity (the
four neighbouring faces' mean discharge over their mean depth) are computed once per step, before the flux
loops that read them up to six times. Each step sweeps, row by row, only the span of cells that are wet or
touch a face with flow, now or one step before (:meth:`activity`): outside it the land is dry and still and the
step would leave every value there unchanged, so the result is the full sweep's bit for bit
(``tests/unit/test_swe_model.py``); a ``level`` side's cells are always swept (its ghost level may flood them).

The time step is fixed and chosen by the caller (CFL: dt <= dx / sqrt(2 g h_max) in 2D); :meth:`diagnostics`
reports (sqrt(g D) + |u|) dt / dx for the guard, u being the mean of the cell's face velocities M / D_f (the
cell's discharge over its own depth would read a film draining between deeper faces as several m/s).
"""
import numpy as np
import taichi as ti

from .. import backend

SIDES = ("left", "right", "bottom", "top")
BC_KINDS = {"wall": 0, "open": 1, "inflow": 2, "level": 3}
WALL, OPEN, INFLOW, LEVEL = 0, 1, 2, 3


@ti.func
def inv_depth_7_3(D):
    """D^(-7/3) of Manning's friction without a library call or a division: y = D^(-1/3) from the exponent
    bits (a third of them, subtracted from a magic constant), refined by three Newton steps y (4 - D y^3) / 3
    (relative error 3.4 % from the bits, then 2.4e-3, 1.1e-5, 2.6e-10), then y^7: within 2e-9 of D^(-7/3) for
    D in 1e-5..1e4 m. A call to pow cost 27 ns a face, a third of the momentum kernel's
    time, and kept the loop out of the vector units."""
    y = ti.bit_cast(ti.i64(0x553EF0FF289DD796) - ti.bit_cast(D, ti.i64) // 3, ti.f64)
    for _ in ti.static(range(3)):
        y *= (4.0 - D * y * y * y) * (1.0 / 3.0)
    y2 = y * y
    return y2 * y2 * y2 * y


@ti.data_oriented
class SWEModel:
    """State and kernels of the Level-0 solver on an nx x ny grid of spacing dx, dy."""

    def __init__(self, nx: int, ny: int, dx: float, dy: float, g: float = 9.81, eps_dry: float = 1.0e-5,
                 u_max: float = 0.0, bc=None, convection: bool = True, conv_depth: float = 0.0,
                 convection_depth: str = "downstream"):
        if nx < 2 or ny < 1:
            raise ValueError(f"grid of {nx} x {ny} cells is too small")
        self.nx, self.ny, self.dx, self.dy = int(nx), int(ny), float(dx), float(dy)
        self.rdx, self.rdy = 1.0 / self.dx, 1.0 / self.dy
        self.g, self.eps = float(g), float(eps_dry)
        self.u_max = float(u_max)        # velocity cap |M| <= u_max D_f (0: none)
        self.convection = bool(convection)  # False: linear momentum (no advection terms)
        if convection_depth not in ("downstream", "face"):
            raise ValueError(f"convection_depth must be downstream or face (got {convection_depth!r})")
        # "face": the upwinded flux M^2/D of each face (TUNAMI-N2); "downstream": the upwinded face velocity
        # squared times the depth downstream of that face (module notes)
        self.downstream = convection_depth == "downstream"
        # a face whose upstream cell is the last wet one (a receding shoreline) advects with its own velocity
        self.receding = self.downstream
        # advection terms only between cells deeper than this (thin shoreline films carry none)
        self.eps_conv = float(conv_depth) if conv_depth > 0 else self.eps
        bc = dict(bc or {})
        self.bc = {}
        for side in SIDES:
            kind = bc.get(side, "wall")
            if kind not in BC_KINDS:
                raise ValueError(f"boundary {side} = {kind!r}; valid: {', '.join(BC_KINDS)}")
            self.bc[side] = kind
        self._kinds = [BC_KINDS[self.bc[s]] for s in SIDES]
        f = backend.float_type()
        n, m = self.nx, self.ny
        self.h = ti.field(f, shape=(n, m))
        self.eta = ti.field(f, shape=(n, m))
        self.D = ti.field(f, shape=(n, m))
        self.n2 = ti.field(f, shape=(n, m))          # Manning n^2 at cells
        self.M = ti.field(f, shape=(n + 1, m))
        self.Mn = ti.field(f, shape=(n + 1, m))
        self.Mp = ti.field(f, shape=(n + 1, m))      # previous leap-frog level
        self.N = ti.field(f, shape=(n, m + 1))
        self.Nn = ti.field(f, shape=(n, m + 1))
        self.Np = ti.field(f, shape=(n, m + 1))
        # face depths and velocities, computed once per step from D, M, N by the momentum kernel (each face's
        # value is read by up to six neighbouring faces' convection terms)
        self.Dx = ti.field(f, shape=(n + 1, m))       # x-face depth (the adjacent cell's at a boundary)
        self.ux = ti.field(f, shape=(n + 1, m))       # M / Dx
        self.vx = ti.field(f, shape=(n + 1, m))       # v at the x-face: the four y-faces' mean N over mean Dy
        self.Dy = ti.field(f, shape=(n, m + 1))
        self.vy = ti.field(f, shape=(n, m + 1))       # N / Dy
        self.uy = ti.field(f, shape=(n, m + 1))       # u at the y-face
        self.eta_max = ti.field(f, shape=(n, m))     # max eta while wet (-1e30: never wet)
        self.D_max = ti.field(f, shape=(n, m))       # max total depth
        self.t_arr = ti.field(f, shape=(n, m))       # first time eta > arrival threshold (-1: never)
        self.red = ti.field(f, shape=3)              # reductions: max celerity + speed, max |u|, nan flag
        # active cells of each row i: j in [lo[i], hi[i]) (empty: lo = ny, hi = 0), the hull of the cells that
        # are wet or touch a face with flow now (live) and of those live one step before; everything outside
        # is dry and still, and the step leaves it unchanged
        self.lo = ti.field(ti.i32, shape=n)
        self.hi = ti.field(ti.i32, shape=n)
        self.live_lo = ti.field(ti.i32, shape=n)
        self.live_hi = ti.field(ti.i32, shape=n)
        self.active_sum = ti.field(ti.i64, shape=())  # active cells summed over the steps since set_state
        self.nbytes_per_cell = 8 * 12 + 8 * 7  # 12 face fields (about one face of each per cell), 7 cell fields

    # ------------------------------------------------------------------ set-up
    def set_state(self, h, eta, M=None, N=None, manning=0.0):
        """Still depth ``h`` (nx, ny; positive down), surface ``eta`` and fluxes M (nx+1, ny), N (nx, ny+1).

        eta is clipped so that D >= 0 (dry land: eta = -h)."""
        h = np.asarray(h, dtype=np.float64)
        eta = np.maximum(np.asarray(eta, dtype=np.float64), -h)
        shp = (self.nx, self.ny)
        if h.shape != shp or eta.shape != shp:
            raise ValueError(f"h and eta must have shape {shp} (got {h.shape}, {eta.shape})")
        M = np.zeros((self.nx + 1, self.ny)) if M is None else np.asarray(M, dtype=np.float64)
        N = np.zeros((self.nx, self.ny + 1)) if N is None else np.asarray(N, dtype=np.float64)
        n2 = np.broadcast_to(np.asarray(manning, dtype=np.float64) ** 2, shp).copy()
        self.h.from_numpy(h)
        self.eta.from_numpy(eta)
        self.D.from_numpy(eta + h)
        self.n2.from_numpy(n2)
        for a, b in ((self.M, M), (self.Mp, M), (self.Mn, M), (self.N, N), (self.Np, N), (self.Nn, N)):
            a.from_numpy(np.ascontiguousarray(b))
        D = eta + h
        self.eta_max.from_numpy(np.where(D > self.eps, eta, -1e30))
        self.D_max.from_numpy(D)
        self.t_arr.fill(-1.0)
        self.active_sum[None] = 0
        # the first step sweeps the whole grid (and fills the face fields everywhere)
        for a, v in ((self.lo, 0), (self.hi, self.ny), (self.live_lo, 0), (self.live_hi, self.ny)):
            a.fill(v)

    # ------------------------------------------------------------------ kernels
    @ti.kernel
    def activity(self, kL: ti.i32, kR: ti.i32, kB: ti.i32, kT: ti.i32):
        """The active ranges of this step (see ``lo``): a cell is live if it is wet or one of its faces carries
        flow; a boundary cell on a ``level`` side is always live (the ghost level can flood it)."""
        nx = self.nx
        ny = self.ny
        for i in range(nx):
            a = ny
            b = 0
            always = (i == 0 and kL == LEVEL) or (i == nx - 1 and kR == LEVEL)
            for j in range(ny):
                live = always or (j == 0 and kB == LEVEL) or (j == ny - 1 and kT == LEVEL)
                live = live or self.D[i, j] > self.eps or self.M[i, j] != 0.0 or self.M[i + 1, j] != 0.0
                live = live or self.N[i, j] != 0.0 or self.N[i, j + 1] != 0.0
                if live:
                    a = ti.min(a, j)
                    b = j + 1
            # the hull with last step's live cells: their faces' previous level (Mp, Np) becomes zero now
            lo = ti.min(a, self.live_lo[i])
            hi = ti.max(b, self.live_hi[i])
            self.live_lo[i] = a
            self.live_hi[i] = b
            self.lo[i] = lo
            self.hi[i] = hi
            if hi > lo:
                self.active_sum[None] += hi - lo

    @ti.func
    def xrange(self, i):
        """Active x-faces (i, j) of face row i (0..nx): those of the cells on either side."""
        a = self.ny
        b = 0
        if i > 0:
            a = self.lo[i - 1]
            b = self.hi[i - 1]
        if i < self.nx:
            a = ti.min(a, self.lo[i])
            b = ti.max(b, self.hi[i])
        return a, b

    @ti.func
    def yrange(self, i):
        """Active y-faces (i, j) of cell row i: j in [lo, hi] (the cells' lower and upper faces)."""
        a = self.lo[i]
        b = self.hi[i]
        return a, ti.select(b > a, b + 1, a)

    @ti.kernel
    def continuity(self, dt: ti.f64, t: ti.f64, arrival: ti.f64):
        """eta^{n+1} = eta^n - dt div(M, N); D, wet/dry clip; max and arrival maps at time t."""
        rdx = self.rdx
        rdy = self.rdy
        for i in range(self.nx):
            for j in range(self.lo[i], self.hi[i]):
                e = self.eta[i, j] - dt * ((self.M[i + 1, j] - self.M[i, j]) * rdx
                                           + (self.N[i, j + 1] - self.N[i, j]) * rdy)
                hh = self.h[i, j]
                d = e + hh
                if d < 0.0:
                    d = 0.0
                    e = -hh
                self.eta[i, j] = e
                self.D[i, j] = d
                if d > self.eps:
                    self.eta_max[i, j] = ti.max(self.eta_max[i, j], e)
                    if self.t_arr[i, j] < 0.0 and e > arrival:
                        self.t_arr[i, j] = t
                self.D_max[i, j] = ti.max(self.D_max[i, j], d)

    @ti.func
    def face_flux(self, Mo, Nb, eL, hL, DL, eR, hR, DR, n2f, conv, dt, rd):
        """New flux through one face between cell L (low index) and cell R (wet/dry rule of the module doc)."""
        Mnew = 0.0
        Df = 0.0
        wl = DL > self.eps
        wr = DR > self.eps
        if wl and wr:
            Df = 0.5 * (DL + DR)
        elif wl and eL > -hR:
            Df = eL + hR
        elif wr and eR > -hL:
            Df = eR + hL
        if Df > self.eps:
            fr = 0.0
            if n2f > 0.0:
                fr = 0.5 * dt * self.g * n2f * ti.sqrt(Mo * Mo + Nb * Nb) * inv_depth_7_3(Df)
            Mnew = ((1.0 - fr) * Mo - dt * self.g * Df * (eR - eL) * rd - dt * conv) / (1.0 + fr)
            if self.u_max > 0.0:
                lim = self.u_max * Df
                Mnew = ti.min(ti.max(Mnew, -lim), lim)
            # positivity: one face may take at most a quarter of the upwind cell's water in one step
            if Mnew > 0.0:
                Mnew = ti.min(Mnew, 0.25 * DL * (1.0 / (dt * rd)))
            else:
                Mnew = ti.max(Mnew, -0.25 * DR * (1.0 / (dt * rd)))
        return Mnew

    # x-face helpers: flux depth and "both sides wet" for convection
    @ti.func
    def xface_ok(self, k, j):
        ok = 0
        if k <= 0:
            ok = self.D[0, j] > self.eps_conv
        elif k >= self.nx:
            ok = self.D[self.nx - 1, j] > self.eps_conv
        else:
            ok = (self.D[k - 1, j] > self.eps_conv) and (self.D[k, j] > self.eps_conv)
        return ok

    @ti.func
    def xface_D(self, k, j):
        d = 0.0
        if k <= 0:
            d = self.D[0, j]
        elif k >= self.nx:
            d = self.D[self.nx - 1, j]
        else:
            d = 0.5 * (self.D[k - 1, j] + self.D[k, j])
        return d

    @ti.func
    def yface_ok(self, i, k):
        ok = 0
        if k <= 0:
            ok = self.D[i, 0] > self.eps_conv
        elif k >= self.ny:
            ok = self.D[i, self.ny - 1] > self.eps_conv
        else:
            ok = (self.D[i, k - 1] > self.eps_conv) and (self.D[i, k] > self.eps_conv)
        return ok

    @ti.func
    def yface_D(self, i, k):
        d = 0.0
        if k <= 0:
            d = self.D[i, 0]
        elif k >= self.ny:
            d = self.D[i, self.ny - 1]
        else:
            d = 0.5 * (self.D[i, k - 1] + self.D[i, k])
        return d

    @ti.func
    def nbar(self, i, j):
        """N averaged to the x-face (i, j)."""
        s = 0.0
        if i <= 0:
            s = 0.5 * (self.N[0, j] + self.N[0, j + 1])
        elif i >= self.nx:
            s = 0.5 * (self.N[self.nx - 1, j] + self.N[self.nx - 1, j + 1])
        else:
            s = 0.25 * (self.N[i - 1, j] + self.N[i, j] + self.N[i - 1, j + 1] + self.N[i, j + 1])
        return s

    @ti.func
    def nbar_D(self, i, j):
        """Mean depth of the y-faces that nbar(i, j) averages: nbar / nbar_D is their mean velocity."""
        s = 0.0
        if i <= 0:
            s = 0.5 * (self.Dy[0, j] + self.Dy[0, j + 1])
        elif i >= self.nx:
            s = 0.5 * (self.Dy[self.nx - 1, j] + self.Dy[self.nx - 1, j + 1])
        else:
            s = 0.25 * (self.Dy[i - 1, j] + self.Dy[i, j] + self.Dy[i - 1, j + 1] + self.Dy[i, j + 1])
        return s

    @ti.func
    def mbar_D(self, i, j):
        """Mean depth of the x-faces that mbar(i, j) averages."""
        s = 0.0
        if j <= 0:
            s = 0.5 * (self.Dx[i, 0] + self.Dx[i + 1, 0])
        elif j >= self.ny:
            s = 0.5 * (self.Dx[i, self.ny - 1] + self.Dx[i + 1, self.ny - 1])
        else:
            s = 0.25 * (self.Dx[i, j - 1] + self.Dx[i + 1, j - 1] + self.Dx[i, j] + self.Dx[i + 1, j])
        return s

    @ti.func
    def mbar(self, i, j):
        """M averaged to the y-face (i, j)."""
        s = 0.0
        if j <= 0:
            s = 0.5 * (self.M[i, 0] + self.M[i + 1, 0])
        elif j >= self.ny:
            s = 0.5 * (self.M[i, self.ny - 1] + self.M[i + 1, self.ny - 1])
        else:
            s = 0.25 * (self.M[i, j - 1] + self.M[i + 1, j - 1] + self.M[i, j] + self.M[i + 1, j])
        return s

    @ti.func
    def velocity(self, q, d):
        """q / max(d, eps_dry); a face without flow (every face on dry land) skips the division."""
        return 0.0 if q == 0.0 else q / ti.max(d, self.eps)

    @ti.func
    def conv_x(self, i, j, Mo, Nb):
        """First-order upwind d(M^2/D)/dx + d(MN/D)/dy at the interior x-face (i, j) (discharge Mo, Nb the mean N
        there). The momentum flux of a face is u_f^2 D_cell ("downstream": the face's velocity squared times the
        depth of the cell downstream of it, so that the difference of two cell depths across the face is centred
        and exact for a uniform current over a curved bed) or u_f M_f ("face", TUNAMI-N2)."""
        c = 0.0
        # the face itself needs one wet side (a shoreline face receives the momentum of the flow behind it)
        if ti.static(self.convection) and ((self.D[i - 1, j] > self.eps) or (self.D[i, j] > self.eps)):
            ui = self.ux[i, j]
            sg = Mo
            if Mo == 0.0:                  # a closed face: upwind side from the neighbours' flow
                sg = self.M[i - 1, j] + self.M[i + 1, j]
            k = i - 1
            if sg < 0.0:
                k = i + 1
            use = self.xface_ok(k, j)
            uk = self.ux[k, j]
            qk = self.M[k, j]
            if ti.static(self.receding):
                if not use and self.xface_ok(i, j):
                    # receding shoreline: the upstream cell is the last wet one and drains with this face's
                    # velocity, u^2 (D_downstream - D_upstream) / dx (without it the face keeps its discharge
                    # while its depth falls, and u = M / D_f grows)
                    use = 1
                    uk = ui
            if use:
                fi = ui * Mo
                fk = uk * qk
                if ti.static(self.downstream):
                    # downstream cells of faces i and k: i and k for flow toward +x, i - 1 and k - 1 against it
                    di, dk = (i, k) if sg >= 0.0 else (i - 1, k - 1)
                    fi = ui * ui * self.D[di, j]
                    fk = uk * uk * self.D[dk, j]
                if sg >= 0.0:
                    c += (fi - fk) * self.rdx
                else:
                    c += (fk - fi) * self.rdx
            l = j - 1
            if Nb < 0.0:
                l = j + 1
            if l >= 0 and l < self.ny:
                if self.xface_ok(i, l):
                    gi = ui * Nb
                    gl = self.ux[i, l] * self.nbar(i, l)
                    if ti.static(self.downstream):
                        Dj = self.Dx[i, j]
                        Dc = 0.5 * (Dj + self.Dx[i, l])               # the corner between rows j and l
                        jo = j + 1 if Nb >= 0.0 else j - 1             # face (i, j)'s downstream corner
                        Do = Dj
                        if jo >= 0 and jo < self.ny:
                            Do = 0.5 * (Dj + self.Dx[i, jo])
                        # v from the y-faces' own depths (Nb / Df would read a film's N with the wrong depth)
                        gi = ui * self.vx[i, j] * Do
                        gl = self.ux[i, l] * self.vx[i, l] * Dc
                    if Nb >= 0.0:
                        c += (gi - gl) * self.rdy
                    else:
                        c += (gl - gi) * self.rdy
        return c

    @ti.func
    def conv_y(self, i, j, No, Mb):
        """First-order upwind d(MN/D)/dx + d(N^2/D)/dy at the interior y-face (i, j) (as conv_x)."""
        c = 0.0
        if ti.static(self.convection) and ((self.D[i, j - 1] > self.eps) or (self.D[i, j] > self.eps)):
            vi = self.vy[i, j]
            sg = No
            if No == 0.0:
                sg = self.N[i, j - 1] + self.N[i, j + 1]
            k = j - 1
            if sg < 0.0:
                k = j + 1
            use = self.yface_ok(i, k)
            vk = self.vy[i, k]
            qk = self.N[i, k]
            if ti.static(self.receding):
                if not use and self.yface_ok(i, j):        # receding shoreline (as in conv_x)
                    use = 1
                    vk = vi
            if use:
                fi = vi * No
                fk = vk * qk
                if ti.static(self.downstream):
                    dj, dk = (j, k) if sg >= 0.0 else (j - 1, k - 1)
                    fi = vi * vi * self.D[i, dj]
                    fk = vk * vk * self.D[i, dk]
                if sg >= 0.0:
                    c += (fi - fk) * self.rdy
                else:
                    c += (fk - fi) * self.rdy
            l = i - 1
            if Mb < 0.0:
                l = i + 1
            if l >= 0 and l < self.nx:
                if self.yface_ok(l, j):
                    gi = vi * Mb
                    gl = self.vy[l, j] * self.mbar(l, j)
                    if ti.static(self.downstream):
                        Di = self.Dy[i, j]
                        Dc = 0.5 * (Di + self.Dy[l, j])               # the corner between columns i and l
                        io = i + 1 if Mb >= 0.0 else i - 1
                        Do = Di
                        if io >= 0 and io < self.nx:
                            Do = 0.5 * (Di + self.Dy[io, j])
                        gi = vi * self.uy[i, j] * Do
                        gl = self.vy[l, j] * self.uy[l, j] * Dc
                    if Mb >= 0.0:
                        c += (gi - gl) * self.rdx
                    else:
                        c += (gl - gi) * self.rdx
        return c

    @ti.func
    def boundary_flux(self, kind, s, ein, Mo, Nb, e, hh, d, n2f, dt, rd):
        """Flux through a boundary face next to the cell (e, hh, d); s = +1 for left/bottom, -1 right/top."""
        q = 0.0
        if kind == OPEN or kind == INFLOW:
            if d > self.eps and hh > 0.0:
                c = ti.sqrt(self.g * hh)
                e_in = 0.0
                if kind == INFLOW:
                    e_in = ein
                q = s * c * (2.0 * e_in - e)
        elif kind == LEVEL:
            dg = ein + hh
            if s > 0:
                q = self.face_flux(Mo, Nb, ein, hh, dg, e, hh, d, n2f, 0.0, dt, rd)
            else:
                q = self.face_flux(Mo, Nb, e, hh, d, ein, hh, dg, n2f, 0.0, dt, rd)
        return q

    @ti.kernel
    def momentum(self, dt: ti.f64, kL: ti.i32, kR: ti.i32, kB: ti.i32, kT: ti.i32,
                 bL: ti.f64, bR: ti.f64, bB: ti.f64, bT: ti.f64):
        """M^{n+3/2}, N^{n+3/2} from eta^{n+1} (into Mn, Nn); b* are the boundary levels eta_in(t)."""
        rdx = self.rdx
        rdy = self.rdy
        nx = self.nx
        ny = self.ny
        if ti.static(self.convection):
            # face depths and velocities, once per face
            for i in range(nx + 1):
                a, b = self.xrange(i)
                for j in range(a, b):
                    d = self.xface_D(i, j)
                    self.Dx[i, j] = d
                    self.ux[i, j] = self.velocity(self.M[i, j], d)
            for i in range(nx):
                a, b = self.yrange(i)
                for j in range(a, b):
                    d = self.yface_D(i, j)
                    self.Dy[i, j] = d
                    self.vy[i, j] = self.velocity(self.N[i, j], d)
            for i in range(nx + 1):                   # the cross velocities, from the face depths above
                a, b = self.xrange(i)
                for j in range(a, b):
                    self.vx[i, j] = self.velocity(self.nbar(i, j), self.nbar_D(i, j))
            for i in range(nx):
                a, b = self.yrange(i)
                for j in range(a, b):
                    self.uy[i, j] = self.velocity(self.mbar(i, j), self.mbar_D(i, j))
        for i in range(1, nx):
            a, b = self.xrange(i)
            for j in range(a, b):
                Mo = self.M[i, j]
                Nb = self.nbar(i, j)
                n2f = 0.5 * (self.n2[i - 1, j] + self.n2[i, j])
                self.Mn[i, j] = self.face_flux(Mo, Nb, self.eta[i - 1, j], self.h[i - 1, j], self.D[i - 1, j],
                                               self.eta[i, j], self.h[i, j], self.D[i, j], n2f,
                                               self.conv_x(i, j, Mo, Nb), dt, rdx)
        for j in range(ny):                       # the left and right boundary faces
            a, b = self.xrange(0)
            if a <= j and j < b:
                self.Mn[0, j] = self.boundary_flux(kL, 1.0, bL, self.M[0, j], self.nbar(0, j), self.eta[0, j],
                                                   self.h[0, j], self.D[0, j], self.n2[0, j], dt, rdx)
            a, b = self.xrange(nx)
            if a <= j and j < b:
                self.Mn[nx, j] = self.boundary_flux(kR, -1.0, bR, self.M[nx, j], self.nbar(nx, j),
                                                    self.eta[nx - 1, j], self.h[nx - 1, j], self.D[nx - 1, j],
                                                    self.n2[nx - 1, j], dt, rdx)
        for i in range(nx):
            a, b = self.yrange(i)
            for j in range(ti.max(a, 1), ti.min(b, ny)):
                No = self.N[i, j]
                Mb = self.mbar(i, j)
                n2f = 0.5 * (self.n2[i, j - 1] + self.n2[i, j])
                self.Nn[i, j] = self.face_flux(No, Mb, self.eta[i, j - 1], self.h[i, j - 1], self.D[i, j - 1],
                                               self.eta[i, j], self.h[i, j], self.D[i, j], n2f,
                                               self.conv_y(i, j, No, Mb), dt, rdy)
            if a == 0 and b > 0:                  # the bottom and top boundary faces
                self.Nn[i, 0] = self.boundary_flux(kB, 1.0, bB, self.N[i, 0], self.mbar(i, 0), self.eta[i, 0],
                                                   self.h[i, 0], self.D[i, 0], self.n2[i, 0], dt, rdy)
            if b == ny + 1:
                self.Nn[i, ny] = self.boundary_flux(kT, -1.0, bT, self.N[i, ny], self.mbar(i, ny),
                                                    self.eta[i, ny - 1], self.h[i, ny - 1], self.D[i, ny - 1],
                                                    self.n2[i, ny - 1], dt, rdy)

    @ti.kernel
    def commit(self):
        for i in range(self.nx + 1):
            a, b = self.xrange(i)
            for j in range(a, b):
                self.Mp[i, j] = self.M[i, j]
                self.M[i, j] = self.Mn[i, j]
        for i in range(self.nx):
            a, b = self.yrange(i)
            for j in range(a, b):
                self.Np[i, j] = self.N[i, j]
                self.N[i, j] = self.Nn[i, j]

    @ti.kernel
    def _reduce(self, d_min: ti.f64):
        self.red[0] = 0.0
        self.red[1] = 0.0
        self.red[2] = 0.0
        for i, j in self.eta:
            d = self.D[i, j]
            if not (self.eta[i, j] == self.eta[i, j]):
                self.red[2] = 1.0
            if d > d_min:
                # the cell's velocity from its faces' velocities (a film between deeper faces would read
                # M / D_cell >> the flow's velocity)
                u = 0.5 * (self.M[i, j] / ti.max(self.xface_D(i, j), d)
                           + self.M[i + 1, j] / ti.max(self.xface_D(i + 1, j), d))
                v = 0.5 * (self.N[i, j] / ti.max(self.yface_D(i, j), d)
                           + self.N[i, j + 1] / ti.max(self.yface_D(i, j + 1), d))
                sp = ti.sqrt(u * u + v * v)
                if not (sp == sp):
                    self.red[2] = 1.0
                else:
                    ti.atomic_max(self.red[1], sp)
                    ti.atomic_max(self.red[0], ti.sqrt(self.g * d) + sp)

    # ------------------------------------------------------------------ driver
    def step(self, dt: float, t: float, levels=(0.0, 0.0, 0.0, 0.0), arrival: float = 1e30):
        """Advance from t to t + dt; ``levels`` are eta_in on (left, right, bottom, top) at t + dt."""
        kL, kR, kB, kT = self._kinds
        self.activity(kL, kR, kB, kT)
        self.continuity(dt, t + dt, arrival)
        self.momentum(dt, kL, kR, kB, kT, float(levels[0]), float(levels[1]), float(levels[2]),
                      float(levels[3]))
        self.commit()

    def diagnostics(self, d_min: float = 0.0):
        """(max sqrt(g D) + |u|, max |u| over cells deeper than d_min (default 100 eps_dry), any NaN).

        Thin films at the shoreline carry large M/D from tiny fluxes that the positivity limit keeps harmless;
        the stability guard therefore looks at cells deeper than d_min."""
        self._reduce(d_min if d_min > 0 else 100.0 * self.eps)
        r = self.red.to_numpy()
        return float(r[0]), float(r[1]), bool(r[2] > 0)

    def state(self) -> dict:
        """Host copies: eta, D, h (cells); M, N (latest level) and Mp, Np (previous level)."""
        return {"eta": self.eta.to_numpy(), "D": self.D.to_numpy(), "h": self.h.to_numpy(),
                "M": self.M.to_numpy(), "N": self.N.to_numpy(), "Mp": self.Mp.to_numpy(),
                "Np": self.Np.to_numpy()}

    def maps(self) -> dict:
        em = self.eta_max.to_numpy()
        ta = self.t_arr.to_numpy()
        return {"eta_max": np.where(em < -1e29, np.nan, em), "D_max": self.D_max.to_numpy(),
                "arrival_time": np.where(ta < 0, np.nan, ta)}
