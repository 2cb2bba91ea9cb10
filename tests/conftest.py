"""Test set-up: one Taichi init per test process on ONE thread (atomics reorder sums), PETSc with no options."""
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def pytest_configure(config):
    from tisph.ppe import init_petsc
    init_petsc([])
    from tisph import backend
    backend.init(arch="cpu", precision="f64", threads=1)


@pytest.fixture
def tmp_out(tmp_path):
    return str(tmp_path / "run")
