"""Geometry: lattice particles, analytic solids, triangle meshes, terrain from elevation grids, wall bands (signed distance + normal)."""
from .band import WallBand, fluid_lattice, wall_band
from .box import lattice_box
from .mesh import Mesh, boundary_edges, fill_holes_fan
from .solids import (Box, Cone, Container, Cylinder, GeometryError, HalfSpace, Hemisphere, Plane, Pyramid,
                     Revolved, Solid, Sphere)
from .terrain import Terrain

__all__ = ["WallBand", "fluid_lattice", "wall_band", "lattice_box", "Mesh", "boundary_edges",
           "fill_holes_fan", "Box", "Cone", "Container", "Cylinder", "GeometryError", "HalfSpace", "Hemisphere",
           "Plane", "Pyramid", "Revolved", "Solid", "Sphere", "Terrain"]
