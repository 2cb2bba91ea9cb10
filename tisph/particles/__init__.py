from .particle_set import ParticleSet

__all__ = ["ParticleSet"]
