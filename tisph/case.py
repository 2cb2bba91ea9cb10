"""The case contract: what a scene provides to the simulation.

A case is a small class (one module in ``cases/``, or a user's own file passed to ``scripts/run.py``):

* ``name`` (str) and a docstring whose first line gives the title, runtime at defaults and citation;
* ``Params``: a dataclass of every parameter, each with a default; ``--set NAME=VALUE``, ``--d0``,
  ``--dt`` and ``--t-end`` override its fields; ``validate()`` on it returns a list of error sentences;
* ``build(self) -> Scene``: particles (fluid and wall positions with wall distance and normal), the box
  that bounds everything (neighbour grid) and the region the fluid may occupy (lost-particle check);
* ``probes(self) -> list[Probe]``: what goes into probes.csv;
* ``metrics(self, run) -> dict`` and ``plots(self, run, plot_dir)`` after the run (``run`` gives the final
  particle arrays, the probe series and the summary so far);
* ``prerequisites(self) -> list[tisph.chain.Prerequisite]``: runs whose output this case reads (a Level-0
  record, a reference run), made first or reused when an identical one exists (:mod:`tisph.chain`).

The call order is: Params -> validate -> prerequisites -> build -> Simulation(scene) -> run -> metrics -> plots.
"""
from __future__ import annotations

from .errors import CaseError
from .params import ISPHParams, params_to_dict
from .scene import Probe, Scene

__all__ = ["Case", "CaseError", "ISPHParams", "Probe", "Scene", "params_to_dict"]


class Case:
    name = "case"
    Params = None

    def __init__(self, params):
        self.params = params

    # default no prerequisites / probes / metrics / plots
    def prerequisites(self):
        return []

    def probes(self):
        return []

    def metrics(self, run) -> dict:
        return {}

    def plots(self, run, plot_dir):
        return []
