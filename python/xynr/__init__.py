"""xynr from Python: planning and exponentially stable tracking for planar XYnR robots.

The classes are the Rust runtime's (the extension module ``xynr._xynr``): numpy arrays in and
out, the numerics in Rust. ``flatsys`` wraps a robot's flat maps as a python-control
``FlatSystem`` (python-control is optional and imported only there).
"""

from ._xynr import (
    SHIPPED,
    Check,
    FileError,
    InputError,
    SimulationError,
    InternalError,
    LimitError,
    NumericalError,
    Plan,
    Robot,
    Robust,
    Run,
    Scenario,
    SingularityError,
    Tracker,
    WholeRobot,
    XynrError,
)
from ._flatsys import flatsys
from ._sweep import SweepTable, sweep, sweep_csv

__all__ = [
    "SHIPPED",
    "Check",
    "FileError",
    "InputError",
    "SimulationError",
    "InternalError",
    "LimitError",
    "NumericalError",
    "Plan",
    "Robot",
    "Robust",
    "Run",
    "Scenario",
    "SingularityError",
    "SweepTable",
    "Tracker",
    "WholeRobot",
    "XynrError",
    "flatsys",
    "sweep",
    "sweep_csv",
]
