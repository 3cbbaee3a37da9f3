"""Periodic orbits, Floquet multipliers, continuation and delayed stability of general models."""

from .orbits import GeneralOrbit, GeneralShooting, find_general_orbit, general_monodromy

__all__ = ["GeneralOrbit", "GeneralShooting", "find_general_orbit", "general_monodromy"]
