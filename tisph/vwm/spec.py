"""What a virtual wave maker is asked to do: its plane, its Level-0 source and its options (thesis chapter 4;
:mod:`tisph.vwm.wavemaker` does it)."""

from dataclasses import dataclass, field

import numpy as np

from .plane import InflowPlane


@dataclass
class WaveMakerSpec:
    """What a case hands the simulation (``Scene.wavemaker``)."""
    plane: InflowPlane
    source: object                      # a tisph.vwm.records.Level0Source
    version: int = 2
    layers_a: int = 2
    layers_b: int = 3
    layers_i: int = 5
    layers_ii: int = 15
    layer_i: str = "dirichlet"          # version 1: "dirichlet" (layer I enters the PPE as known Level-0 values)
    #                                     or "overwrite" (solved like the rest, then overwritten: the thesis' order)
    travel: str = "row"                 # "row": each row moves with its own velocity (4.1); "column": one
    #                                     travel per line position (the wet rows' mean), a flat cell front
    follow: float = 0.5                 # share of the fluid's normal velocity relative to the cells removed per
    #                                     step through the Neumann closure (1: the projection's exact BC;
    #                                     0: the thesis as written)
    shifting: float = 2.0               # version 1: particle shifting coefficient A in layers I and II (their
    #                                     prescribed pressure has no restoring force against clustering); 0 = off
    remove_depth: float = 0.0           # fluid at xi < L_r - remove_depth d0 (inside the front cell) is removed
    top_row: str = "fraction"           # "fraction": a row has cells when its bottom is below the Level-0 level,
    #                                     and a part-wet top row releases in proportion to its wet fraction (the
    #                                     cells hold the whole water column; the flux is continuous in the
    #                                     level); "centre": when its centre is, each release a full cell (4.1)
    level0_xi: float | None = None      # where the Level-0 velocity and level are taken, in d0 ahead of the
    #                                     plane; None: +1/2 (the first fluid layer) in version 2, -1/2 (the
    #                                     front cells, where the recorded pressure also sits) in version 1
    notes: dict = field(default_factory=dict)

    def validate(self):
        errs = []
        if self.version not in (1, 2):
            errs.append(f"wave maker version must be 1 or 2 (got {self.version})")
        if not 0.0 <= self.follow <= 1.0:
            errs.append(f"follow must lie in [0, 1] (got {self.follow})")
        if not 0.0 <= self.shifting <= 10.0:
            errs.append(f"the wave maker's shifting coefficient (case parameter layer_shifting) must lie in "
                        f"[0, 10] (got {self.shifting})")
        if self.level0_xi is not None and not -3.0 <= self.level0_xi <= 3.0:
            errs.append(f"level0_xi (where the Level-0 state is taken, in d0 ahead of the plane) must lie in "
                        f"[-3, 3] (got {self.level0_xi})")
        if self.layer_i not in ("dirichlet", "overwrite"):
            errs.append(f"layer_i must be dirichlet or overwrite (got {self.layer_i!r})")
        if self.top_row not in ("centre", "fraction"):
            errs.append(f"top_row must be centre or fraction (got {self.top_row!r})")
        if self.travel not in ("row", "column"):
            errs.append(f"travel must be row or column (got {self.travel!r})")
        for nm in ("layers_a", "layers_b", "layers_i", "layers_ii"):
            if getattr(self, nm) < 0:
                errs.append(f"{nm} must be >= 0")
        if self.version == 1 and not getattr(self.source, "has_pressure", False):
            errs.append("version 1 needs Level-0 pressure; the record has none (record with pressure, or use "
                        "version 2)")
        return errs

    def wet_fraction(self, zl, lev) -> np.ndarray:
        """Per row (centre height zl, (n_s, n_z)) and Level-0 level per line position (n_s,): the row's wet
        fraction; a row is active where it is > 0. ``fraction``: (level - bottom)/d0 clipped to [0, 1] (a level
        on a row boundary, to rounding, does not wet the row above); ``centre``: 1 below the centre, else 0."""
        d0 = self.plane.d0
        if self.top_row == "fraction":
            phi = np.clip((lev[:, None] - (zl - 0.5 * d0)) / d0, 0.0, 1.0).ravel()
            phi[phi < 1e-9] = 0.0
            return phi
        return (zl < lev[:, None]).ravel().astype(float)

    @property
    def xi0(self) -> float:
        """Where the Level-0 state is read, in d0 ahead of the plane (see ``level0_xi``)."""
        if self.level0_xi is not None:
            return float(self.level0_xi)
        return 0.5 if self.version == 2 else -0.5

    def describe(self):
        return {"version": self.version, "plane": self.plane.describe(), "source": self.source.describe(),
                "layers_a": self.layers_a, "layers_b": self.layers_b, "layers_i": self.layers_i,
                "layers_ii": self.layers_ii, "travel": self.travel, "follow": self.follow,
                "level0_xi": self.xi0, "top_row": self.top_row,
                "shifting": self.shifting if self.version == 1 else 0.0}
