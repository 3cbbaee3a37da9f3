"""vibroimpact: vibro-impact dynamics under delayed-feedback control.

>>> import vibroimpact as vi
>>> model = vi.preset("paper-1dof", q=-0.01)
>>> round(model.T, 6)
2.24388
"""

from ._version import __version__
from .analysis.settling import SettlingTime, settling_time
from .engine.longrun import KeepEvents
from .engine.options import Kick, SolverOptions, Supervisor
from .errors import NoOrbitError, ParameterError, SimulationError, VibroimpactError
from .io import load, save, save_csv
from .models import Friction, LinearSystem, OneDOF, Stop, TwoDOF
from .paper import PRESETS, PUBLISHED, preset
from .report import reproduce
from .simulation import simulate
from .sweep import sweep, sweep2d
from .trajectory import DecimatedTrajectory, Event, ImpactTable, Status, Trajectory

__all__ = [
    "__version__",
    "OneDOF",
    "TwoDOF",
    "LinearSystem",
    "Stop",
    "Friction",
    "preset",
    "PRESETS",
    "PUBLISHED",
    "simulate",
    "SolverOptions",
    "Supervisor",
    "Kick",
    "Trajectory",
    "DecimatedTrajectory",
    "KeepEvents",
    "ImpactTable",
    "Event",
    "Status",
    "settling_time",
    "SettlingTime",
    "VibroimpactError",
    "ParameterError",
    "NoOrbitError",
    "SimulationError",
    "save",
    "load",
    "save_csv",
    "sweep",
    "sweep2d",
    "reproduce",
]
