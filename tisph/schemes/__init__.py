from .config import ISPHConfig
from .isph import ISPHScheme

__all__ = ["ISPHConfig", "ISPHScheme"]
