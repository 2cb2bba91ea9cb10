from .box import lattice_box, tank_walls

__all__ = ["lattice_box", "tank_walls"]
