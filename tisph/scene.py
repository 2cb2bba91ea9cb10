"""What a case hands to the simulation: the particles of its scene (:class:`Scene`) and its probes
(:class:`Probe`). Plain data, so that the geometry and the simulation layers import it without the case
contract."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Scene:
    fluid_x: np.ndarray
    wall_x: np.ndarray
    wall_d: np.ndarray
    wall_n: np.ndarray
    box_lo: np.ndarray                  # neighbour-grid box (must contain every particle)
    box_hi: np.ndarray
    fluid_region: callable = None       # x (N,3) -> bool mask of allowed fluid positions (lost check)
    wall_body: np.ndarray | None = None     # per wall particle: index into ``bodies`` or -1 (fixed)
    bodies: list = field(default_factory=list)   # tisph.motion.Body (prescribed translations)
    wavemaker: object = None            # tisph.vwm.WaveMakerSpec (or a list): virtual wave makers (chapter 4)
    fluid_v: np.ndarray | None = None   # initial fluid velocity (N, 3) or (3,); None: at rest
    surfaces: dict = field(default_factory=dict)  # name -> (V (n, 3), F (m, 3)): surface_NAME.vtu for ParaView
    notes: dict = field(default_factory=dict)


@dataclass
class Probe:
    """A probe written to probes.csv (see :mod:`tisph.simulation.probes` for what each kind measures).

    kind ``pressure`` (Pa): SPH interpolation of fluid and wall-mapped pressures at ``point``, or the mean
    over a disk of ``radius`` with unit ``normal`` (a flush-mounted sensor face);
    kind ``elevation`` (m): free-surface height at (point[0], point[1]), searched over ``z_range``: the highest
    surface (``layer = "top"``) or the top of the water standing on the bed (``layer = "bed"``);
    kind ``velocity`` (m/s): fluid velocity at ``point`` (columns NAME_u, NAME_v, NAME_w);
    kind ``box``: the fluid particles inside the box from ``point`` to ``box_hi``: their count (NAME_count) and
    total water head sum_i (p_i/(rho0 g) + |v_i|^2/(2 g) + z_i) (NAME_head, m) (thesis 4.6);
    kind ``runup`` (m): the highest ground under fluid in contact with it (less than 1.5 d0 above it) within
    horizontal ``radius`` of (point[0], point[1]), NaN while none is there; ``ground`` is the ground's
    elevation function (x, y) -> z (e.g. ``Terrain.elevation``); the run-up is the column's maximum over time;
    kind ``inundation``: a map on d0 cells of the box from ``point`` to ``box_hi`` (x, y) over ``ground``: the
    largest water depth and the first wet time of each cell, in ``inundation_NAME.npz``
    (:mod:`tisph.simulation.ground`);
    kind ``vwm_recorder``: a Level-0 record for a virtual wave maker on ``plane`` (a tisph.vwm.InflowPlane),
    written to ``vwm_record_NAME.h5`` at every probe time (velocity and water level at the cells; with
    ``layers`` > 0 also the pressure in the cells and ``layers`` transition layers, for version 1).
    """
    name: str
    point: tuple
    kind: str = "pressure"
    radius: float = 0.0
    normal: tuple | None = None
    z_range: tuple | None = None
    box_hi: tuple | None = None
    plane: object = None
    layers: int = 0
    layer: str = "top"
    ground: object = None
