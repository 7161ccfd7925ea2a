"""flexbeam: flight dynamics of highly flexible aircraft.

The aircraft is a set of geometrically exact, fully intrinsic beams (Hodges 2003) joined at
common nodes, discretised by central differences as in Chang, Hodges & Patil (2008,
"Flight dynamics of highly flexible aircraft", J. Aircraft 45(2)).

Quick use::

    import flexbeam
    ac = flexbeam.load_aircraft("examples/hale_wing.toml")
    st = flexbeam.solve_static(ac)
    md = flexbeam.modes(ac, n=6)
    fw = flexbeam.load_aircraft("examples/flying_wing.toml")
    tr = flexbeam.trim(fw)
    sb = flexbeam.stability(fw, tr)
    ss = flexbeam.linearize(fw, tr).to_statespace()   # python-control, named signals
"""
from .model.config import load_aircraft, parse_aircraft, with_trim_controls
from .errors import ConfigError, ConvergenceError, FlexbeamError
from .model.aircraft import (Aircraft, Arc, Boundary, Joint, Member, NodalLoad, NodeRef, PointMass,
                             Polyline, Section)
from .analysis.modes import ModalResult, Mode, modes
from .analysis.static import MemberState, StaticResult, solve_static
from .analysis.flutter import FlutterResult, flutter
from .linear.linearize import LinearizationError, LinearModel, linearize
from .linear.fmu_linear import FMULinearModel, linearize_fmu
from .timedomain.simulate import DiscreteGust, TimeHistory, simulate
from .analysis.stability import StabilityMode, StabilityResult, stability
from .engine.system import System
from .analysis.trim import TrimResult, trim

__version__ = "0.1.0"

__all__ = [
    "Aircraft", "Arc", "Boundary", "ConfigError", "ConvergenceError", "FlexbeamError", "Joint",
    "Member", "MemberState", "ModalResult", "Mode", "NodalLoad", "NodeRef", "PointMass", "Polyline",
    "Section", "StaticResult", "System", "load_aircraft", "modes", "parse_aircraft", "solve_static",
    "with_trim_controls",
    "FlutterResult", "StabilityMode", "StabilityResult", "TrimResult", "flutter", "stability", "trim",
    "DiscreteGust", "TimeHistory", "simulate", "LinearizationError", "LinearModel", "linearize",
    "FMULinearModel", "linearize_fmu",
]
