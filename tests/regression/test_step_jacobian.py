"""scripts/step_jacobian.py on the smallest tank the case accepts (4 x 4 x 4, d0 = 0.05; ~1 min): the step map of a resting tank is a small perturbation of
the identity (positions move by dt v, velocities change by O(dt) accelerations), so every eigenvalue lies
within a few per cent of the unit circle; the script must run and report such a spectrum."""
import math

import pytest

from scripts import step_jacobian

pytestmark = pytest.mark.regression


def test_step_jacobian_spectrum_of_a_tiny_tank(capsys):
    lam = step_jacobian.main(["--d0", "0.05", "--top", "2"])
    out = capsys.readouterr().out
    assert "64 fluid particles" in out and "max |eigenvalue|" in out
    assert math.isfinite(lam) and abs(lam - 1.0) < 0.05


def test_the_resting_tank_has_no_growing_mode_beyond_1e_minus_4_per_step(capsys):
    """The defaults at d0 = 0.04 (125 fluid particles, ~10 s): spectral radius of the step map <= 1.0001.
    Measured 1.00002 (alpha = 0.005); 1.00014 at alpha = 0.01, 1.00127 without the numerical viscosity,
    1.0023 with the thesis' walls (docs/stability.md)."""
    lam = step_jacobian.main(["--d0", "0.04", "--top", "1"])
    assert lam <= 1.0001


@pytest.mark.parametrize("args, words", [(["--set", "nope=1"], "unknown parameter"),
                                         (["--d0", "0.03"], "must be a multiple of d0"),
                                         (["--set", "alpha=x"], "expected a number")])
def test_step_jacobian_bad_input_exits_2(args, words):
    import os
    import subprocess
    import sys
    script = os.path.join(os.path.dirname(__file__), "..", "..", "scripts", "step_jacobian.py")
    r = subprocess.run([sys.executable, script, *args], capture_output=True, text=True)
    assert r.returncode == 2
    assert words in r.stderr and "Traceback" not in r.stderr
