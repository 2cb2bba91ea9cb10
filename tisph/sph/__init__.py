"""SPH operators of the ISPH step: density and free surface, LES, predictor and divergence, corrector,
pair collisions and particle shifting."""
from .collisions import PairCollisions
from .corrector import Corrector
from .density import DensityAndSurface
from .les import Smagorinsky
from .predictor import Predictor
from .shifting import Shifting

__all__ = ["Corrector", "DensityAndSurface", "PairCollisions", "Predictor", "Shifting", "Smagorinsky"]
