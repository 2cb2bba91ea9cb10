from .simulation import Simulation, RunResult

__all__ = ["Simulation", "RunResult"]
