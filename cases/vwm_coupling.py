"""Level-1 region driven by the virtual wave maker from a 3D reference record (thesis 4.3.1.1-4.3.1.3): about
4 min at defaults (d0 = 0.1 m) on 2 cores, after ``wavemaker_reference`` at the same d0 (made first when absent).

The tank of ``wavemaker_reference`` from the wave-maker plane x = 4 m on (no plates): a matrix of cells on
that plane, driven by the reference's recorded velocity and water level, creates and removes particles.
``--set version=1`` imposes the recorded pressure in transition layers I (5) and II (15) (4.2)-(4.3);
version 2 (default) uses SGFGP level 0 on the cells with alpha = 0 in layer A (2) and a linear ramp in
layer B (3) (4.4)-(4.5); ``--set wm_case=2`` keeps layer A only and ``wm_case=3`` no layer (Fig. 4.17).
Compared with the reference in the measurement box x in [6, 8] m: the total water head (4.6) and the
particle count (``head_max_rel_dev``, ``count_max_rel_dev``: the largest relative difference over the
run; counts and heads scaled by (d0 / d0_ref)^3 when the resolutions differ), and the pressure jump
across the interface (``p_jump_rms``: RMS over time and the five plate lines of the difference
p(x_w + d0/2) - p(x_w - d0/2) between the coupled run and the reference, over rho0 g h).
The reference is read from ``runs/wavemaker_reference_<D>`` (``--set reference=DIR`` for another); without
``reference`` the run makes it there first, or reuses the one there when its parameters are the same
(:mod:`tisph.chain`).
The wave maker reads the record at
its first fluid layer (``level0_xi = auto``: +d0/2 in version 2, -d0/2 in version 1) and gives cells to the
part-wet top row (``top_row = fraction``); a record that holds only the -d0/2 column drives version 2 about
one d0 ahead of its reference: re-make it.
"""
from __future__ import annotations

import csv
import os
from dataclasses import dataclass

import numpy as np

from cases import _wavetank as wt
from tisph.case import Case, CaseError, ISPHParams
from tisph.chain import Prerequisite
from tisph.vwm import ISPHRecord, InflowPlane, WaveMakerSpec

WM_CASES = {1: (2, 3), 2: (2, 0), 3: (0, 0)}


@dataclass
class Params(ISPHParams):
    d0: float = 0.1
    dt: float = 0.0               # 0: 0.05 d0 s/m (as the reference)
    t_end: float = 0.0            # 0: the span of the record
    version: int = 2
    layers_i: int = 5             # version 1: transition layers I (Level-0 pressure) and II (blend)
    layers_ii: int = 15
    layer_shifting: float = 2.0   # version 1: shifting coefficient A in layers I and II (0 = off)
    layer_i: str = "dirichlet"    # version 1: layer I as known values in the PPE, or "overwrite" after the solve
    wm_case: int = 1              # version 2: 1 layers A + B, 2 layer A only, 3 none (Fig. 4.17)
    reference: str = ""           # run folder of wavemaker_reference ("": runs/wavemaker_reference_<D>)
    follow: float = 0.5           # the cells' normal-velocity term in the Neumann closure (0: thesis as written)
    remove_depth: float = 0.0     # fluid is removed behind the cells' front face minus this many d0
    travel: str = "row"           # cell travel per row (thesis 4.1) or per line position ("column")
    top_row: str = "fraction"     # cells also in the part-wet top row, releasing by its wet share ("centre":
    #                               rows whose centre is below the level, the thesis' 4.1 as written)
    level0_xi: str = "auto"       # where the record is read, in d0 ahead of the plane; auto: +0.5 (the first
    #                               fluid layer) in version 2, -0.5 (the front cells) in version 1
    zoom: int = 1                 # reference spacing = zoom * d0 (vwm_zoom: 2)
    probe_every: float = 0.02
    lost_particles: str = "remove"
    clip_negative_pressure: bool = True   # as the reference

    def auto_dt(self):
        return 0.05 * self.d0

    def reference_dir(self):
        if self.reference:
            return self.reference
        return os.path.join("runs", f"wavemaker_reference_{self.zoom * self.d0:g}")

    def record_path(self):
        return os.path.join(self.reference_dir(), "vwm_record_inflow.h5")

    def auto_t_end(self):
        rec = ISPHRecord(self.record_path())
        return float(rec.times[-1])

    def xi0(self):
        """``level0_xi`` as a number, None for auto."""
        v = str(self.level0_xi).strip().lower()
        return None if v == "auto" else float(v)

    def validate(self):
        errs = []
        try:
            self.xi0()
        except ValueError:
            errs.append(f"level0_xi must be auto or a number of d0 ahead of the plane (got {self.level0_xi!r})")
        if self.version not in (1, 2):
            errs.append(f"version must be 1 or 2 (got {self.version})")
        if self.wm_case not in WM_CASES:
            errs.append(f"wm_case must be 1, 2 or 3 (got {self.wm_case})")
        if self.zoom < 1:
            errs.append("zoom must be >= 1")
        path = self.record_path()
        if self.reference and not os.path.isfile(path):
            errs.append(f"reference record {path} not found (--set reference=DIR names a wavemaker_reference run "
                        f"folder; leave it out to have the reference at d0 = {self.zoom * self.d0:g} made first)")
            return errs
        errs += super().validate()
        return errs


class VWMCoupling(Case):
    name = "vwm_coupling"
    Params = Params

    def prerequisites(self):
        """Without ``reference``: the wavemaker_reference run at zoom x d0 (its defaults otherwise, longer when
        this run is), made into runs/wavemaker_reference_<D> unless an identical one is there."""
        p = self.params
        if p.reference:
            return []
        from cases.wavemaker_reference import Params as ReferenceParams
        ref = {"d0": p.zoom * p.d0}
        if p.t_end > ReferenceParams().t_end:
            ref["t_end"] = p.t_end
        return [Prerequisite("wavemaker_reference", p.reference_dir(), ref)]

    def build(self):
        p = self.params
        try:
            rec = ISPHRecord(p.record_path())
        except (OSError, ValueError) as exc:
            raise CaseError(f"cannot read the reference record: {exc}") from exc
        if abs(rec.d0 - p.zoom * p.d0) > 1e-9:
            raise CaseError(f"the reference record has d0 = {rec.d0:g}, but zoom x d0 = {p.zoom * p.d0:g}")
        if p.version == 1 and not rec.has_pressure:
            raise CaseError("version 1 needs the recorded pressure: rerun the reference with record_layers >= 20")
        self.rec = rec
        if p.version == 2 and len(rec.u_xi) == 1:
            import sys
            print(f"[{self.name}] note: {p.record_path()} holds the velocity at xi = -d0/2 only (a record of "
                  f"the one-column format), so the wave maker reads it there, which puts the wave about one d0 ahead "
                  f"of the reference; re-make the reference for the +d0/2 column", file=sys.stderr)
        sc, self.band = wt.build(p.d0, p.h_factor, wt.X_WM, plates=False)
        plane = InflowPlane((wt.X_WM, 0.0, 0.0), (1.0, 0.0, 0.0), wt.W, wt.H_WM, p.d0)
        la, lb = WM_CASES[p.wm_case]
        sc.wavemaker = WaveMakerSpec(plane, ISPHRecord(p.record_path(), plane), version=p.version,
                                     layers_a=la, layers_b=lb, layers_i=p.layers_i, layers_ii=p.layers_ii, layer_i=p.layer_i, travel=p.travel,
                                     remove_depth=p.remove_depth,
                                     follow=p.follow, shifting=p.layer_shifting, level0_xi=p.xi0(),
                                     top_row=p.top_row)
        return sc

    def probes(self):
        return wt.interface_probes(self.params.d0)

    # ---------------------------------------------------------------- comparison with the reference
    def _reference_series(self):
        path = os.path.join(self.params.reference_dir(), "probes.csv")
        if not os.path.isfile(path):
            raise CaseError(f"{path} not found (the reference run folder must hold its probes.csv)")
        with open(path) as f:
            rows = list(csv.reader(f))
        head = rows[0]
        data = np.array([[float(v) for v in r] for r in rows[1:]])
        return {k: data[:, i] for i, k in enumerate(head)}

    def metrics(self, run):
        return self.compare(run.probe_t, run.probe_values)

    def compare(self, t, pv):
        """The metrics from the probe series (also usable on a finished run's probes.csv)."""
        p = self.params
        ref = self._reference_series()
        scale = (1.0 / p.zoom) ** 3          # a particle of the Level-1 run is 1/zoom^3 of a reference one
        sel = (t > 0) & (t <= ref["t"][-1] + 1e-9)
        tt = t[sel]
        out = {}
        # the reference's pressure carries a noise of +-15 % after t = 3 s (see wavemaker_reference): the
        # deviations are also given for both series averaged over 0.2 s
        k = max(1, int(round(0.2 / max(p.probe_every, 1e-12))))
        # the box measures: the share of each particle's d0 cube inside the box (``box_volume``, ``box_head_v``;
        # continuous in the positions) and, as "_sharp", the thesis' count of particle centres (it jumps by a
        # whole lattice column, 10 % of the box at the zoom reference's 0.2 m, when a column crosses a face)
        smooth = "box_volume" in ref and "box_volume" in pv
        keys = [("head", "box_head_v"), ("count", "box_volume"), ("head_sharp", "box_head"),
                ("count_sharp", "box_count")] if smooth else [("head", "box_head"), ("count", "box_count")]
        out["box_measure"] = "cube share" if smooth else "sharp count (reference made before box_volume existed)"
        for name, key in keys:
            r = np.interp(tt, ref["t"], ref[key])
            s = pv[key][sel] * scale
            dev = np.abs(s - r) / np.maximum(np.abs(r), 1e-12)
            out[f"{name}_max_rel_dev"] = float(dev.max()) if len(dev) else None
            out[f"{name}_mean_rel_dev"] = float(dev.mean()) if len(dev) else None
            if len(tt) > k:
                ker = np.ones(k) / k
                rs, ss = np.convolve(r, ker, "valid"), np.convolve(s, ker, "valid")
                out[f"{name}_max_rel_dev_smoothed"] = float(np.max(np.abs(ss - rs) / np.abs(rs)))
        rg = p.rho0 * p.g * wt.DEPTH
        diffs = []
        for k in range(wt.N_PLATES):
            j1 = pv[f"p_out{k + 1}"][sel] - pv[f"p_in{k + 1}"][sel]
            j0 = np.interp(tt, ref["t"], ref[f"p_out{k + 1}"] - ref[f"p_in{k + 1}"])
            diffs.append((j1 - j0) / rg)
        out["p_jump_rms"] = float(np.sqrt(np.mean(np.square(diffs)))) if len(tt) else None
        out["created"] = int(pv["vwm_created"][-1])
        out["removed"] = int(pv["vwm_removed"][-1])
        out["version"] = p.version
        out["layers"] = {"A": WM_CASES[p.wm_case][0], "B": WM_CASES[p.wm_case][1]} if p.version == 2 else \
            {"I": p.layers_i, "II": p.layers_ii}
        out["reference"] = self.params.reference_dir()
        return out

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        p = self.params
        ref = self._reference_series()
        t = run.probe_t
        pv = run.probe_values
        scale = (1.0 / p.zoom) ** 3
        lab = f"Level-1, version {p.version}" + (f", case {p.wm_case}" if p.version == 2 else "")
        fig, ax = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
        ax[0].plot(ref["t"], ref["box_head"], "k-", lw=1.2, label="reference (Level-0)")
        ax[0].plot(t[t > 0], pv["box_head"][t > 0] * scale, "r-", lw=0.9, label=lab)
        ax[0].set_ylabel("total water head in box (m)")
        ax[0].legend(fontsize=8)
        ax[1].plot(ref["t"], ref["box_count"], "k-", lw=1.2)
        ax[1].plot(t, pv["box_count"] * scale, "r-", lw=0.9)
        ax[1].set_ylabel("particles in box" + (f" / {p.zoom ** 3}" if p.zoom > 1 else ""))
        for k in range(wt.N_PLATES):
            ax[2].plot(t, pv[f"eta{k + 1}"] - wt.DEPTH, "-", lw=0.9, color=f"C{k}")
            ax[2].plot(ref["t"], ref[f"eta{k + 1}"] - wt.DEPTH, ":", lw=0.9, color=f"C{k}")
        ax[2].set_ylabel("eta at x = 5 m (m)\n(dotted: reference)")
        ax[2].set_xlabel("t (s)")
        fig.tight_layout()
        path = f"{plot_dir}/head_count_vs_reference.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return [path]


CASE = VWMCoupling
