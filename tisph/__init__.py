"""tisph: multi-level tsunami run-up simulation (2D shallow water -> 3D stabilized ISPH).

Importing tisph never calls ``ti.init``; :mod:`tisph.backend` is the one place that does.
"""
__version__ = "0.1.0"
