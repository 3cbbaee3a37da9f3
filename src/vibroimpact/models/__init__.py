"""Models: physical parameters in, the paper's coefficients and a :class:`LinearSystem` out."""

from .onedof import OneDOF
from .protocol import Model
from .system import Friction, LinearSystem, Stop
from .twodof import TwoDOF

__all__ = ["Model", "OneDOF", "TwoDOF", "LinearSystem", "Stop", "Friction"]
