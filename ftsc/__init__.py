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
from .observer import observer_rhs
from .controllers import ElementwiseController, SynchronizedController, ZeroInput
from .plants import AffinePlant, SinusoidalDisturbance, linear_plant, table2_disturbance, table2_plant
from .simulate import SimulationResult, simulate
from . import metrics

__version__ = "0.1.0"

__all__ = [
    "sign_c", "sig_c", "sign_n", "sig_n",
    "gamma", "polyakov_bound", "observer_bound", "controller_bound", "classical_controller_bound",
    "ObserverBound", "ControllerBound", "ClassicalControllerBound",
    "ObserverGains", "SlidingManifold", "ReachingLaw", "DisturbanceBounds", "FTSCParams",
    "table2", "TABLE2_SIGMA",
    "observer_rhs", "SynchronizedController", "ElementwiseController", "ZeroInput",
    "AffinePlant", "SinusoidalDisturbance", "linear_plant", "table2_plant", "table2_disturbance",
    "simulate", "SimulationResult", "metrics",
    "__version__",
]
