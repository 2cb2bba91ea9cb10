"""The error types every layer may raise (this module imports nothing of tisph)."""


class CaseError(ValueError):
    """A user mistake in a case, its parameters or its data: run.py prints it and exits 2."""


class StepFailure(RuntimeError):
    """A step that cannot continue (solver divergence, NaN, Courant beyond the limit): the run stops, writes
    its summary with the reason and exits 1."""


class PrerequisiteFailed(RuntimeError):
    """A run a case needs first (its Level-0, a reference) ended without finishing: run.py says which and
    where its summary is, and exits 1."""
