from .isph import ISPHScheme

__all__ = ["ISPHScheme"]
