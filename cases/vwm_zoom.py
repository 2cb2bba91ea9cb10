"""Zooming with the virtual wave maker (thesis 4.3.2): the Level-1 region at d0 = 0.1 m driven by a reference run
at 2 d0 = 0.2 m (version 2, layers A + B); about 4 min on 2 cores after the reference at d0 = 0.2 (made first into
runs/wavemaker_reference_0.2 when absent).

Particle counts and total water head of the Level-1 run are divided by 8 = 2^3 before the comparison with the
reference (the thesis' scaling); acceptance: the 0.2 s-averaged head deviation ``head_max_rel_dev_smoothed``
<= 0.05. Otherwise as ``vwm_coupling``.
"""
from __future__ import annotations

from dataclasses import dataclass

from cases.vwm_coupling import Params as CouplingParams
from cases.vwm_coupling import VWMCoupling


@dataclass
class Params(CouplingParams):
    zoom: int = 2


class VWMZoom(VWMCoupling):
    name = "vwm_zoom"
    Params = Params


CASE = VWMZoom
