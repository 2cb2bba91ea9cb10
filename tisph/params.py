"""The parameters of an ISPH run: one class, one default for each with its reason.

A case's ``Params`` subclasses :class:`ISPHParams` and adds its scene parameters; every ISPH case runs the
same wall treatment. ``--set NAME=VALUE``, ``--d0``, ``--dt`` and ``--t-end`` override the fields. The scheme
reads the same object (with ``dt`` and ``t_end`` resolved by :meth:`ISPHParams.resolved`), so no parameter is
checked in one place and missed in another. docs/method.md explains each numerical choice.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .kernels import lattice_neighbor_count


def params_to_dict(p) -> dict:
    return {f.name: getattr(p, f.name) for f in dataclasses.fields(p)}


def fingerprint(case_name: str, params) -> str:
    """A hash of the case name and all its parameters: two runs with the same fingerprint are the same run
    (summary.json carries it; :mod:`tisph.chain` reuses such a run)."""
    import hashlib
    import json
    text = json.dumps({"case": case_name, "params": params_to_dict(params)}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass
class ISPHParams:
    """Parameters every ISPH case shares (physics, numerics a user tunes, run control)."""
    d0: float = 0.01              # m, particle spacing
    dt: float = 1.0e-3            # s; a case may default to 0 = derived from d0 by its ``auto_dt()``
    t_end: float = 1.0            # s; a case may default to 0 = derived by its ``auto_t_end()``
    rho0: float = 1000.0          # kg/m^3, water
    nu: float = 1.0e-6            # m^2/s, water at 20 C
    numerical_viscosity: float = 0.002  # kappa: nu_num = kappa h^2/dt damps particle-scale motion (0 = none)
    g: float = 9.81               # m/s^2, acting along -z
    h_factor: float = 1.2         # h = h_factor d0: 3 lattice layers in the support 2h
    max_neighbors: int = 0        # list slots per particle; 0: 1.6 x a lattice's count (92 at h = 1.2 d0; 76 the most seen)
    alpha: float = 0.005          # relaxation of the density-invariance source (2.47): the resting tank's step map is neutral there
    epsilon: float = 0.0          # the thesis' level-0 safety term eps A_ij on the diagonal: a leak toward p = 0
    sgfgp_level: int = 0          # 0: p_J = p_i + marker offset (symmetric matrix), 1: shared-support mean, 2: Shepard
    wall_velocity: str = "slip"   # slip (3.10) | no_slip (3.11)
    wall_friction: str = "none"   # "werner_wengle": turbulent wall shear on slip walls (an LES wall model)
    surface_offset: float = 0.5   # d0 from a surface particle to the free surface: p there = rho0 |g.n| delta
    pressure_gradient: str = "corrected"  # corrected (renormalised difference) | symmetric (2.33)
    n_fs: int = 0                 # free-surface threshold (neighbours incl. self); 0: 48/57 of the lattice count
    clip_negative_pressure: bool = False  # p = max(p, 0) after the solve: no tension in splashes
    wall_divergence: str = "body"  # walls in div(v*) with their own motion, the adjoint pair (level 0): the
    #                                projection creates no kinetic energy at walls; "none": Neumann term only
    collision_distance: float = 0.8   # pair collisions of fluid closer than this (d0), 0 = off: stops pairing
    les: bool = False             # Smagorinsky LES (2.39)-(2.43)
    cs: float = 0.2               # Smagorinsky constant (used when les is on)
    shifting: float = 0.0         # particle shifting coefficient A (Skillen et al. 2013) for all fluid; 0 = off
    shifting_max: float = 0.2     # cap of the shift per step, in d0
    lost_particles: str = "stop"  # a fluid particle leaving the domain box: "stop" the run or "remove" it
    lost_fraction_max: float = 0.01   # with "remove": stop once more than this share of the fluid has left
    courant_max: float = 0.5      # stop beyond this Courant number |v|max dt / h
    courant_target: float = 0.0   # adaptive dt: min(dt, courant_target h / |v|max) per step; 0: fixed dt
    dt_growth: float = 1.1        # adaptive dt grows by at most this factor per step
    dt_min_factor: float = 0.01   # adaptive dt: stop below this share of dt
    output_every: float = 0.0     # snapshot interval (s); 0: none
    probe_every: float = 0.0      # probe interval (s); 0: every step

    # ------------------------------------------------------------------ derived quantities
    @property
    def gravity(self) -> tuple:
        return (0.0, 0.0, -float(self.g))

    @property
    def h(self) -> float:
        return self.h_factor * self.d0

    @property
    def support(self) -> float:
        return 2.0 * self.h

    def n_fs_value(self) -> int:
        if self.n_fs:
            return int(self.n_fs)
        return int(round(48.0 / 57.0 * lattice_neighbor_count(self.h_factor)))

    def adjoint_walls(self) -> bool:
        """The adjoint wall pair is on: walls in div(v*) and the level-0 pair closure in the gradient."""
        return self.wall_divergence == "body" and self.sgfgp_level == 0

    def lattice_errors(self, names, min_cells: int = 4) -> list:
        """Sentences for the named lengths that are not whole multiples of d0 of at least min_cells."""
        errs = []
        for name in names:
            v = getattr(self, name)
            if not v > 0:
                errs.append(f"{name} must be positive (got {v})")
            elif abs(v / self.d0 - round(v / self.d0)) > 1e-6 or round(v / self.d0) < min_cells:
                errs.append(f"{name} = {v} must be a multiple of d0 = {self.d0} and at least {min_cells} d0")
        return errs

    def auto_dt(self) -> float:
        """The time step a case derives from d0 when ``dt = 0`` (cases that allow it override this)."""
        raise NotImplementedError

    def effective_dt(self) -> float:
        return float(self.dt) if self.dt > 0 else float(self.auto_dt())

    def auto_t_end(self) -> float:
        """The end time a case derives when ``t_end = 0`` (cases that allow it override this)."""
        raise NotImplementedError

    def effective_t_end(self) -> float:
        return float(self.t_end) if self.t_end > 0 else float(self.auto_t_end())

    def resolved(self):
        """A copy with dt and t_end resolved (a case's automatic values): what the scheme runs with."""
        return dataclasses.replace(self, dt=self.effective_dt(), t_end=self.effective_t_end())

    # ------------------------------------------------------------------ checks
    def validate(self) -> list:
        errs = []
        if self.dt < 0:
            errs.append(f"dt must be positive (or 0 for the case's automatic step; got {self.dt})")
        if self.dt == 0 and type(self).auto_dt is ISPHParams.auto_dt:
            errs.append("dt must be positive (this case has no automatic time step)")
            return errs
        if not self.d0 > 0:
            errs.append(f"d0 must be positive (got {self.d0})")
            return errs
        if self.t_end < 0 or self.t_end == 0 and type(self).auto_t_end is ISPHParams.auto_t_end:
            errs.append(f"t_end must be positive (got {self.t_end})")
        if self.n_fs < 0:
            errs.append(f"n_fs must be >= 0 (got {self.n_fs})")
        if self.output_every < 0 or self.probe_every < 0:
            errs.append("output_every and probe_every must be >= 0")
        if self.max_neighbors != 0 and self.max_neighbors < lattice_neighbor_count(self.h_factor):
            errs.append(f"max_neighbors must be 0 (automatic) or at least a lattice's "
                        f"{lattice_neighbor_count(self.h_factor)} neighbours (got {self.max_neighbors})")
        if not 1.0 <= self.h_factor <= 2.0:
            errs.append(f"h_factor must lie in [1, 2] (got {self.h_factor})")
        if not 0.0 <= self.alpha <= 1.0:
            errs.append(f"alpha must lie in [0, 1] (got {self.alpha})")
        if not self.epsilon >= 0.0:
            errs.append(f"epsilon must be >= 0 (got {self.epsilon})")
        if self.sgfgp_level not in (0, 1, 2):
            errs.append(f"sgfgp_level must be 0, 1 or 2 (got {self.sgfgp_level})")
        if self.wall_velocity not in ("slip", "no_slip"):
            errs.append(f"wall_velocity must be slip or no_slip (got {self.wall_velocity!r})")
        if self.wall_friction not in ("none", "werner_wengle"):
            errs.append(f"wall_friction must be none or werner_wengle (got {self.wall_friction!r})")
        elif self.wall_friction != "none" and self.wall_velocity != "slip":
            errs.append("wall_friction needs wall_velocity = slip (the wall model replaces the no-slip shear)")
        if not 0.0 <= self.surface_offset <= 1.0:
            errs.append(f"surface_offset must lie in [0, 1] d0 (got {self.surface_offset})")
        if self.pressure_gradient not in ("symmetric", "corrected"):
            errs.append(f"pressure_gradient must be symmetric or corrected (got {self.pressure_gradient!r})")
        if self.wall_divergence not in ("none", "body"):
            errs.append(f"wall_divergence must be none or body (got {self.wall_divergence!r})")
        if not 0.0 <= self.collision_distance < 1.0:
            errs.append(f"collision_distance must lie in [0, 1) d0 (got {self.collision_distance})")
        if not 0.0 <= self.shifting <= 10.0:
            errs.append(f"shifting (the shifting coefficient A) must lie in [0, 10] (got {self.shifting})")
        if not 0.0 < self.shifting_max <= 0.5:
            errs.append(f"shifting_max must lie in (0, 0.5] d0 (got {self.shifting_max})")
        if self.lost_particles not in ("stop", "remove"):
            errs.append(f"lost_particles must be stop or remove (got {self.lost_particles!r})")
        if not 0.0 <= self.lost_fraction_max <= 1.0:
            errs.append("lost_fraction_max must lie in [0, 1]")
        if not 0.0 < self.cs <= 1.0:
            errs.append(f"cs (Smagorinsky constant) must lie in (0, 1] (got {self.cs})")
        if not self.courant_max > 0.0:
            errs.append(f"courant_max must be positive (got {self.courant_max})")
        if not 0.0 <= self.courant_target < self.courant_max:
            errs.append(f"courant_target must lie in [0, courant_max = {self.courant_max:g}) (0: fixed dt; "
                        f"got {self.courant_target})")
        if not self.dt_growth > 1.0 or not 0.0 < self.dt_min_factor < 1.0:
            errs.append(f"dt_growth must exceed 1 and dt_min_factor lie in (0, 1) (got {self.dt_growth}, "
                        f"{self.dt_min_factor})")
        if not 0.0 <= self.numerical_viscosity <= 0.05:
            errs.append(f"numerical_viscosity must lie in [0, 0.05] (got {self.numerical_viscosity})")
        if self.rho0 <= 0 or self.nu < 0:
            errs.append("rho0 must be positive and nu non-negative")
        return errs
