"""Walls: SGFGP boundary particles (thesis chapter 3), moving bodies, the non-penetration guard, wall friction."""
from .bodies import MAX_BODIES, Bodies
from .friction import WallFriction
from .guard import WallGuard
from .sgfgp import SGFGPWalls

__all__ = ["MAX_BODIES", "Bodies", "SGFGPWalls", "WallFriction", "WallGuard"]
