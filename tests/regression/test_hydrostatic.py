"""Hydrostatic tank at d0 = 0.02 for 0.2 s (200 steps): the fast-tier regression.

Bounds (physics, not printout): at d0 = 0.02 a free surface misplaced by one half spacing would cost
rho0 g d0/2 / (rho0 g H) = 5 % at the bottom and about 8.7 % in the profile L2; the scheme must do clearly
better than that, so both errors are held under 2 %. A fluid at rest must stay at rest: particles that drift
by 1 % of d0 per step would move at 0.2 m/s; we hold max_speed < 0.02 m/s (the acceptance bound).
"""
import json
import os

import numpy as np
import pytest

from cases.hydrostatic import Hydrostatic
from tests.helpers import make_sim

pytestmark = pytest.mark.regression


def test_hydrostatic_coarse(tmp_out):
    sim = make_sim(Hydrostatic, tmp_out, d0=0.02, t_end=0.2)
    res = sim.run()
    s = res.summary
    assert s["status"] == "ok", s.get("reason")
    m = s["metrics"]
    assert m["p_bottom_rel_error"] < 0.02
    assert m["p_profile_rel_l2"] < 0.02
    assert m["max_speed"] < 0.02
    assert m["n_lost"] == 0
    assert s["ksp"]["type"] == "cg" and s["ksp"]["iterations_max"] > 0
    with open(os.path.join(tmp_out, "summary.json")) as fh:
        on_disk = json.load(fh)
    for key in ("case", "status", "params", "n_fluid", "n_wall", "steps", "t_end", "dt", "max_courant",
                "wall_time_s", "time_per_phase_s", "ksp", "versions", "threads", "metrics"):
        assert key in on_disk
    assert set(on_disk["time_per_phase_s"]) == {"neighbors", "predictor", "assemble", "solve", "corrector",
                                                "bodies", "wavemaker", "other"}
    assert os.path.exists(os.path.join(tmp_out, "probes.csv"))
    assert os.path.exists(os.path.join(tmp_out, "plots", "pressure_vs_depth.png"))
    # energy diagnostic: at rest the kinetic energy is ~0 and the potential energy is M g z_mean of the
    # column (z_mean = H/2 = 0.1 m on the lattice), and a resting tank gains no energy
    ke, pe = res.probe_values["fluid_ke"], res.probe_values["fluid_pe"]
    mass = float(res.cols["m"][res.fluid_mask()].sum())
    assert pe[0] == pytest.approx(mass * 9.81 * 0.1, rel=1e-6)
    assert ke[0] == 0.0
    assert ke.max() < 0.5 * mass * 0.02 ** 2           # every particle slower than the max_speed bound
    assert (ke + pe).max() - (ke[0] + pe[0]) < 1e-3 * pe[0]


def test_perturbed_resting_tank_gains_no_energy(tmp_out):
    """A closed system with only viscous dissipation cannot gain energy: after random particle velocities of
    rms 0.02 m/s the total (kinetic + potential) energy must stay below its initial value plus 10 % of the
    initial kinetic energy (the margin covers the kinetic energy the first projection may move around), and
    the kinetic energy must have decayed after 1 s. Without the numerical viscosity (kappa = 0) the tank
    gains 6.5 times its initial kinetic energy by t = 2 s (docs/stability.md)."""
    sim = make_sim(Hydrostatic, tmp_out, d0=0.02, t_end=1.0, velocity_noise=0.02)
    res = sim.run()
    ke, pe = res.probe_values["fluid_ke"], res.probe_values["fluid_pe"]
    e = ke + pe
    assert res.summary["status"] == "ok", res.summary.get("reason")
    assert e.max() - e[0] < 0.1 * ke[0]
    assert ke[-1] < 0.1 * ke[0]
    # the momentum columns start at sum m v of the seeded velocities
    m = res.cols["m"][res.fluid_mask()]
    assert np.ptp(m) == 0.0
    mom0 = [res.probe_values[c][0] for c in ("fluid_px", "fluid_py", "fluid_pz")]
    assert np.allclose(mom0, m[0] * np.asarray(sim.scene.fluid_v).sum(axis=0), rtol=1e-9, atol=0.0)


def test_snapshots_open_and_match_particles(tmp_out):
    import meshio
    sim = make_sim(Hydrostatic, tmp_out, d0=0.05, t_end=0.02, output_every=0.01)
    res = sim.run()
    assert res.summary["status"] == "ok"
    snap = os.path.join(tmp_out, "snapshots")
    pvd = open(os.path.join(snap, "particles.pvd")).read()
    assert pvd.count("<DataSet") == 3          # t = 0, 0.01, 0.02
    mesh = meshio.read(os.path.join(snap, "particles_00002.vtu"))
    assert len(mesh.points) == res.n
    assert {"velocity", "pressure", "kind", "surface", "pid"} <= set(mesh.point_data)


def test_unconverged_solver_stops_the_run_with_petsc_reason(tmp_out):
    sim = make_sim(Hydrostatic, tmp_out, d0=0.05, t_end=0.01,
                   solver_defaults=dict(ksp_type="cg", pc_type="none", max_it=1, rtol=1e-12))
    res = sim.run()
    with open(os.path.join(tmp_out, "summary.json")) as fh:
        s = json.load(fh)
    assert s["status"] == "failed"
    assert "DIVERGED_MAX_IT" in s["reason"] and "step 1" in s["reason"]
    assert res.summary["steps"] == 0


def test_sgfgp_levels_agree_on_a_small_tank(tmp_path):
    l2 = {}
    for level in (0, 1, 2):
        sim = make_sim(Hydrostatic, str(tmp_path / f"l{level}"), d0=0.02, t_end=0.05, sgfgp_level=level)
        res = sim.run()
        assert res.summary["status"] == "ok", res.summary.get("reason")
        assert res.summary["ppe"]["symmetric"] == (level == 0)
        l2[level] = res.summary["metrics"]["p_profile_rel_l2"]
    assert max(l2.values()) < 0.01
    assert max(l2.values()) - min(l2.values()) < 0.02


def test_unstable_run_stops_with_reason_and_summary(tmp_out):
    """A time step 50 times the case's (dt = 0.05 s at d0 = 0.02) is beyond the stable range: the resting
    tank's particle-scale modes grow from step to step (measured: |v|max 0.44 m/s, Courant 0.91 at t = 0.3 s,
    step 6 of 20). The Courant guard must stop the run with its reason and a saved summary, and no NaN may
    reach probes.csv."""
    sim = make_sim(Hydrostatic, tmp_out, d0=0.02, dt=0.05, t_end=1.0)
    res = sim.run()
    with open(os.path.join(tmp_out, "summary.json")) as fh:
        s = json.load(fh)
    assert s["status"] == "failed"
    assert s["reason"].startswith("time step too large (Courant"), s["reason"]
    assert res.summary["steps"] < 20
    with open(os.path.join(tmp_out, "probes.csv")) as fh:
        assert "nan" not in fh.read().lower()


def test_adjoint_wall_pairs_keep_the_resting_column(tmp_out):
    """The adjoint wall pairs (walls in div(v*), pair-closure pressure in the gradient) keep the lattice at rest
    as an exact discrete state: the wall terms of both operators vanish on the resting column, so the bounds
    are those of the default walls (docs/stability.md), at d0 = 0.04 over 0.1 s."""
    sim = make_sim(Hydrostatic, tmp_out, d0=0.04, t_end=0.1, wall_divergence="body")
    res = sim.run()
    m = res.summary["metrics"]
    assert res.summary["status"] == "ok", res.summary.get("reason")
    assert m["max_speed"] < 1e-3
    assert m["p_bottom_rel_error"] < 0.01


def test_pair_collisions_do_not_touch_the_lattice(tmp_path):
    """collision_distance = 0.8 d0 acts only on pairs closer than 0.8 d0: on the resting lattice (nearest
    neighbour d0) the run must be the one without collisions, bit for bit in the pressures."""
    out = {}
    for c in (0.0, 0.8):
        sim = make_sim(Hydrostatic, str(tmp_path / f"c{c}"), d0=0.04, t_end=0.02, collision_distance=c)
        res = sim.run()
        assert res.summary["status"] == "ok"
        out[c] = res.cols["p"]
    assert (out[0.0] == out[0.8]).all()


def test_adaptive_run_ends_without_a_short_last_step(tmp_out):
    """The adaptive loop reaches t_end with steps of 0.8-1.2 dt: here t_end = 0.0504 s is 50.4 steps of
    1e-3 s, so the old rule (take what is left) ended on a 0.4 dt step. The projection's noise pressure
    grows as 1/dt (divergence term) and 1/dt^2 (density term), so on the perturbed tank such a step read
    the bottom pressure 36 % of rho0 g H too high. The last sample must follow the ones before it: within 2 %
    of rho0 g H (the coarse-tank bound above) of their median."""
    sim = make_sim(Hydrostatic, tmp_out, d0=0.02, t_end=0.0504, courant_target=0.25, velocity_noise=0.02)
    res = sim.run()
    s = res.summary
    assert s["status"] == "ok", s.get("reason")
    assert s["t_end"] == pytest.approx(0.0504, abs=1e-12)
    t = np.asarray(res.probe_t)
    steps = np.diff(t)
    assert steps.min() >= 0.8e-3 - 1e-12 and steps.max() <= 1.2e-3 + 1e-12
    pb = np.asarray(res.probe_values["p_bottom"])
    hp = Hydrostatic.Params()
    pth = hp.rho0 * hp.g * hp.H
    # measured: the old rule's 0.4 dt last step read 2626 Pa after 1922 Pa (+36 % of rho0 g H); now 1914 after 1902
    assert abs(pb[-1] - np.median(pb[-6:-1])) < 0.02 * pth
