"""Particle kinds (no magic integers)."""
from enum import IntEnum


class Kind(IntEnum):
    FLUID = 0   # water particle, unknown of the PPE
    WALL = 1    # fixed or moving SGFGP wall particle on the regular grid inside a solid (distance d, normal n)
    VWM = 2     # virtual-wave-maker cell particle (boundary particle with prescribed velocity)
    OUT = 3     # fluid particle that left the domain box (``lost_particles="remove"``): frozen, in no sum
    GONE = 4    # removed by the virtual wave maker: the next neighbour sort moves it past the live count


FLUID = int(Kind.FLUID)
WALL = int(Kind.WALL)
VWM = int(Kind.VWM)
OUT = int(Kind.OUT)
GONE = int(Kind.GONE)
