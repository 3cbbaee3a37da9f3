"""vibroimpact: vibro-impact dynamics under delayed-feedback control."""

from .errors import NoOrbitError, ParameterError, SimulationError, VibroimpactError
from .models import Friction, LinearSystem, OneDOF, Stop, TwoDOF

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "OneDOF",
    "TwoDOF",
    "LinearSystem",
    "Stop",
    "Friction",
    "VibroimpactError",
    "ParameterError",
    "NoOrbitError",
    "SimulationError",
]
