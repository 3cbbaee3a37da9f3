"""Analyses of trajectories and periodic orbits."""

from .settling import SettlingTime, settling_time

__all__ = ["SettlingTime", "settling_time"]
