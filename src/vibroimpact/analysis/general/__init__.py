"""Periodic orbits, Floquet multipliers, continuation and delayed stability of general models."""

from .orbits import GeneralOrbit, find_general_orbit, general_monodromy

__all__ = ["GeneralOrbit", "find_general_orbit", "general_monodromy"]
