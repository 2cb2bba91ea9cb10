"""The Level-0 case contract: a :class:`SWECase` builds an :class:`SWEScene` instead of particles.

A Level-0 case subclasses :class:`SWECase` (itself a :class:`tisph.case.Case`), gives a ``Params`` dataclass
derived from :class:`SWEParams` and implements ``build() -> SWEScene``; ``probes()`` returns gauges
(``Probe(name, (x, y), kind="elevation")``, metres), ``metrics(run)`` and ``plots(run, plot_dir)`` work on the
:class:`tisph.swe.simulation.SWERunResult`. ``scripts/run.py`` sees ``make_simulation`` on the class and runs
the case with :class:`tisph.swe.simulation.SWESimulation` (same output folder contract as the SPH cases).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..case import Case, CaseError
from .model import BC_KINDS, SIDES


@dataclass
class SWEParams:
    """Parameters every Level-0 case shares."""
    t_end: float = 10.0
    dt: float = 0.0               # 0: from the CFL limit, dt = cfl min(dx, dy) / sqrt(2 g h_max)
    cfl: float = 0.5
    g: float = 9.81
    manning: float = 0.0          # Manning n (s m^-1/3)
    eps_dry: float = 1.0e-5       # a cell with total depth below this (m) is dry
    u_max: float = 0.0            # velocity cap in the momentum update (m/s; 0: none)
    arrival_threshold: float = 0.0  # eta (m) that marks arrival; 0: 1 % of the largest initial |eta| or 1e-3 m
    output_every: float = 0.0     # snapshot interval (s); 0: none
    probe_every: float = 0.0      # gauge interval (s); 0: every step
    record_every: float = 0.0     # inflow-line record interval (s); 0: the gauge interval
    courant_max: float = 1.0      # stability guard on (sqrt(g D) + |u|) dt / dx
    convection: bool = True       # False: linear long waves (no advection terms)
    convection_depth: str = "downstream"  # upwinded face u^2 times the downstream cell depth; "face": M^2/D
    conv_depth: float = 0.0       # advection only where both cells are deeper (m); 0: eps_dry

    def validate(self) -> list:
        errs = []
        if not self.t_end > 0:
            errs.append(f"t_end must be positive (got {self.t_end})")
        if self.dt < 0:
            errs.append(f"dt must be >= 0 (0: from the CFL limit; got {self.dt})")
        if not 0 < self.cfl <= 1:
            errs.append(f"cfl must be in (0, 1] (got {self.cfl})")
        if self.manning < 0 or self.eps_dry <= 0:
            errs.append("manning must be >= 0 and eps_dry > 0")
        if self.convection_depth not in ("downstream", "face"):
            errs.append(f"convection_depth must be downstream or face (got {self.convection_depth!r})")
        if min(self.output_every, self.probe_every, self.record_every) < 0:
            errs.append("output_every, probe_every and record_every must be >= 0")
        return errs


@dataclass
class InflowLine:
    """A polyline (m) whose eta, depth and u, v go to ``inflow_<name>.h5`` at points spaced <= d0."""
    name: str
    vertices: list
    d0: float


@dataclass
class SWEScene:
    """Grid, still depth (positive down), initial state, boundaries and outputs of a Level-0 run.

    Cell centres are x0 + i dx, y0 + j dy (i < nx, j < ny); ``depth`` and ``eta`` are (nx, ny), the initial
    fluxes M (nx+1, ny) and N (nx, ny+1) (default 0). ``bc`` maps left/right/bottom/top to wall, open,
    inflow or level; ``series`` maps a side to eta_in(t) (callable) for inflow/level sides; ``bc_switch`` maps a
    side to (t, kind): from time t on the side becomes ``kind`` (Monai: the input level, then open)."""
    x0: float
    y0: float
    dx: float
    dy: float
    depth: np.ndarray
    eta: np.ndarray | None = None
    M: np.ndarray | None = None
    N: np.ndarray | None = None
    bc: dict = field(default_factory=dict)
    series: dict = field(default_factory=dict)
    manning: float | np.ndarray | None = None
    inflow_lines: list = field(default_factory=list)
    bc_switch: dict = field(default_factory=dict)   # side -> (t_switch, kind): the side changes kind after t
    notes: dict = field(default_factory=dict)

    @property
    def nx(self):
        return self.depth.shape[0]

    @property
    def ny(self):
        return self.depth.shape[1]

    @property
    def x(self):
        return self.x0 + self.dx * np.arange(self.nx)

    @property
    def y(self):
        return self.y0 + self.dy * np.arange(self.ny)

    def check(self):
        d = np.asarray(self.depth)
        if d.ndim != 2 or min(d.shape) < 1 or d.shape[0] < 2:
            raise CaseError(f"the depth grid must be 2D with at least 2 x 1 cells (got shape {d.shape})")
        if not np.all(np.isfinite(d)):
            raise CaseError("the depth grid has NaN/inf values")
        if not (self.dx > 0 and self.dy > 0):
            raise CaseError(f"grid spacing must be positive (dx = {self.dx}, dy = {self.dy})")
        for side, kind in self.bc.items():
            if side not in SIDES:
                raise CaseError(f"unknown boundary side {side!r}; valid: {', '.join(SIDES)}")
            if kind not in BC_KINDS:
                raise CaseError(f"boundary {side} = {kind!r}; valid: {', '.join(BC_KINDS)}")
            if kind in ("inflow", "level") and side not in self.series:
                raise CaseError(f"boundary {side} is {kind} but the scene gives no series for it")
        for side, (_, kind) in self.bc_switch.items():
            if side not in SIDES or kind not in BC_KINDS:
                raise CaseError(f"bc_switch {side} -> {kind!r}: unknown side or boundary kind")
        if self.eta is not None and np.shape(self.eta) != d.shape:
            raise CaseError(f"initial eta has shape {np.shape(self.eta)}, the grid {d.shape}")


class SWECase(Case):
    # Base of Level-0 cases: ``scripts/run.py`` runs them with SWESimulation (``make_simulation``). No class
    # docstring on purpose: run.py --list shows the first line of the case module's docstring.
    name = "swe_case"
    Params = SWEParams

    @classmethod
    def make_simulation(cls, case, out_dir, quiet=False, threads=None):
        from .simulation import SWESimulation
        return SWESimulation(case, out_dir, quiet=quiet, threads=threads)

    def build(self) -> SWEScene:  # pragma: no cover - abstract
        raise NotImplementedError
