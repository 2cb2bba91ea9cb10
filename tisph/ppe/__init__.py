"""Pressure Poisson equation: PETSc KSP solve of the CSR system assembled by the ISPH scheme."""
from .petsc_options import init_petsc, petsc
from .pressure_solver import PressureSolver, SolveResult

__all__ = ["init_petsc", "petsc", "PressureSolver", "SolveResult"]
