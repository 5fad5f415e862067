"""ftsc: fixed-time-synchronized control (Jiang, Ge, Ji, Li).

Public API (everything else is private).
"""

from .bounds import (
    ClassicalControllerBound,
    ControllerBound,
    ObserverBound,
    classical_controller_bound,
    controller_bound,
    gamma,
    observer_bound,
    polyakov_bound,
)
from .params import (
    TABLE2_SIGMA,
    DisturbanceBounds,
    FTSCParams,
    ObserverGains,
    ReachingLaw,
    SlidingManifold,
    table2,
)
from .signs import sig_c, sig_n, sign_c, sign_n

__version__ = "0.1.0"

__all__ = [
    "sign_c", "sig_c", "sign_n", "sig_n",
    "gamma", "polyakov_bound", "observer_bound", "controller_bound", "classical_controller_bound",
    "ObserverBound", "ControllerBound", "ClassicalControllerBound",
    "ObserverGains", "SlidingManifold", "ReachingLaw", "DisturbanceBounds", "FTSCParams",
    "table2", "TABLE2_SIGMA",
    "__version__",
]
