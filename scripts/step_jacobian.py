"""Linear stability of one ISPH step about a resting tank: the finite-difference Jacobian of the step map.

    python scripts/step_jacobian.py [--d0 0.04] [--size 0.2] [--set NAME=VALUE ...] [--top 8]

Builds the ``hydrostatic`` case (a cube of water of side ``size`` at rest), takes three steps so that the
state is the discrete rest state, then perturbs every fluid position and velocity component in turn by
``eps`` and takes one step from each perturbed state (warm start, PPE solved to rtol 1e-13). The columns
of (state after - unperturbed state after) / eps form the Jacobian J of the step map (x, v) -> (x', v')
(6 N_fluid unknowns; the last acceleration, used by the free-surface value, is held at its rest value).
A mode with |eigenvalue| > 1 grows by that factor every step: this is what makes a resting tank with a
small random velocity blow up (docs/stability.md). For each of the largest eigenvalues the
script prints where the mode lives: the share of its amplitude in the layer next to the floor, the top
layer (free surface) and the layers next to the side walls, and its peak particle.

A tank of 5 x 5 x 5 particles (d0 = 0.04, the default) needs 751 steps: about a minute on one core.
"""
import argparse
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--d0", type=float, default=0.04)
    ap.add_argument("--size", type=float, default=0.2, help="side of the water cube (m)")
    ap.add_argument("--eps", type=float, default=1e-7, help="perturbation (m and m/s)")
    ap.add_argument("--top", type=int, default=8, help="how many eigenvalues to print")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    a = ap.parse_args(argv)

    from cases.hydrostatic import Hydrostatic
    from tisph.cli import UsageError, build_params
    size = f"{a.size!r}"
    try:
        # the same --set parsing and validation as scripts/run.py (a user mistake is one line, exit status 2)
        p = build_params(Hydrostatic, [f"L={size}", f"W={size}", f"H={size}"] + a.set, d0=a.d0, t_end=1.0)
    except UsageError as exc:
        ap.error(str(exc))
    from tisph import backend
    backend.init(threads=1)
    from tisph.kinds import FLUID
    from tisph.simulation import Simulation
    out = tempfile.mkdtemp(prefix="tisph_jac_")
    sim = Simulation(Hydrostatic(p), out, quiet=True, solver_defaults=dict(rtol=1e-13, atol=1e-30))
    sch, ps = sim.scheme, sim.ps
    sch.prepare()
    sch.wall_pressure(ps.n)
    for _ in range(3):
        sch.step()
    n = ps.n
    fl = np.nonzero(ps.kind.to_numpy()[:n] == FLUID)[0]
    X0, V0, A0, P0 = (getattr(ps, f).to_numpy() for f in ("x", "v", "a", "p"))
    pid0 = ps.pid.to_numpy()[:n].copy()
    nf = len(fl)

    def step_from(dx, dv):
        x, v = X0.copy(), V0.copy()
        x[fl] += dx
        v[fl] += dv
        ps.x.from_numpy(x)
        ps.v.from_numpy(v)
        ps.a.from_numpy(A0)
        ps.p.from_numpy(P0)
        sch.step()
        if not np.array_equal(ps.pid.to_numpy()[:n], pid0):
            ap.exit(2, "step_jacobian.py: the neighbour sort reordered the particles; use a smaller --eps\n")
        return np.concatenate([(ps.x.to_numpy()[fl] - X0[fl]).ravel(), ps.v.to_numpy()[fl].ravel()])

    zero = np.zeros((nf, 3))
    base = step_from(zero, zero)
    J = np.zeros((6 * nf, 6 * nf))
    for k in range(6 * nf):
        d = np.zeros(6 * nf)
        d[k] = a.eps
        J[:, k] = (step_from(d[:3 * nf].reshape(nf, 3), d[3 * nf:].reshape(nf, 3)) - base) / a.eps
    w, vec = np.linalg.eig(J)
    xf = X0[fl]
    near_side = ((xf[:, 0] < p.d0) | (xf[:, 0] > p.L - p.d0) | (xf[:, 1] < p.d0) | (xf[:, 1] > p.W - p.d0))
    print(f"hydrostatic {nf} fluid particles (d0 = {p.d0:g}, dt = {p.dt:g}, "
          f"{', '.join(a.set) or 'defaults'}): largest |eigenvalue| of the step map")
    for i in np.argsort(-np.abs(w))[:a.top]:
        e = vec[:, i]
        amp = np.abs(e[:3 * nf]).reshape(nf, 3).sum(1) + p.dt * np.abs(e[3 * nf:]).reshape(nf, 3).sum(1)
        amp /= amp.sum()
        print(f"  |l| = {abs(w[i]):.5f} (l = {w[i].real:+.5f}{w[i].imag:+.5f}i)  floor layer {amp[xf[:, 2] < p.d0].sum():.2f}"
              f"  top layer {amp[xf[:, 2] > p.H - p.d0].sum():.2f}  side layers {amp[near_side].sum():.2f}"
              f"  peak at {np.round(xf[int(np.argmax(amp))], 3).tolist()}")
    print(f"max |eigenvalue| = {np.abs(w).max():.5f} ({'growing modes' if np.abs(w).max() > 1 + 1e-6 else 'no growing mode'})")
    return float(np.abs(w).max())


if __name__ == "__main__":
    main()
