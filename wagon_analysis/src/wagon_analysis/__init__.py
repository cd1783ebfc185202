"""The railway-wagon simulation and the analysis of its ROS 2 runs, in Python.

* :func:`simulate`, :func:`sweep`, :func:`modes`, :func:`frequency_response`: the simulation itself, the
  ``wagon`` command's Rust library through the binding, same figures as the command
  (:mod:`wagon_analysis.simulation`).
* :func:`read_bag`: a rosbag2 MCAP bag (``wagon run``, ``wagon_bag record``, ``ros2 bag record``)
  as one pandas DataFrame per topic, indexed by sim time.
* :class:`wagon_analysis.live.Collector`: rclpy, collects the wagon topics while a run goes on
  (imported on demand, so that reading bags does not need rclpy).
* :mod:`wagon_analysis.plots`: the paper's figures from bags or a live collection.
* :mod:`wagon_analysis.compare`: peak/RMS per body and the comfort figures of ``wagon_bag analyze``.
* :mod:`wagon_analysis.names`: the topic, body, wheel and node names and the paper's gains.
* :func:`comfort`: the comfort figures of any acceleration record (a Series, an array, a DataFrame of
  a_x/a_y/a_z), computed by ``wagon comfort`` (:mod:`wagon_analysis.record_comfort`).
* :func:`frf_frame`, :func:`frf_profile_frame`, :func:`frf_stochastic_frame`: the JSON of
  ``wagon frf`` as long DataFrames (:mod:`wagon_analysis.frf`).

The names above and the submodules are loaded on first use, so that ``wagon_analysis.names``
imports neither pandas nor rclpy (test peers and benchmark scripts use it).
"""

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the names below, for type checkers (`X as X`: re-exported)
    from .bag import BagError as BagError
    from .bag import BagInfo as BagInfo
    from .bag import bag_info as bag_info
    from .bag import flatten as flatten
    from .bag import one_per_step as one_per_step
    from .bag import read_bag as read_bag
    from .frf import FrfJsonError as FrfJsonError
    from .frf import frf_frame as frf_frame
    from .frf import frf_profile_frame as frf_profile_frame
    from .frf import frf_stochastic_frame as frf_stochastic_frame
    from .record_comfort import ComfortFigures as ComfortFigures
    from .record_comfort import comfort as comfort
    from .simulation import Simulation as Simulation
    from .simulation import WagonError as WagonError
    from .simulation import built_in_scenarios as built_in_scenarios
    from .simulation import frequency_response as frequency_response
    from .simulation import modes as modes
    from .simulation import simulate as simulate
    from .simulation import sweep as sweep

# Each name and the submodule it lives in.
_NAMES = {
    **dict.fromkeys(("BagError", "BagInfo", "bag_info", "flatten", "one_per_step", "read_bag"), "bag"),
    **dict.fromkeys(("ComfortFigures", "comfort"), "record_comfort"),
    **dict.fromkeys(("FrfJsonError", "frf_frame", "frf_profile_frame", "frf_stochastic_frame"), "frf"),
    **dict.fromkeys(
        ("Simulation", "WagonError", "built_in_scenarios", "frequency_response", "modes", "simulate", "sweep"),
        "simulation",
    ),
}
__all__ = sorted(_NAMES)
__version__ = "0.1.0"

_SUBMODULES = ("bag", "cli", "compare", "frf", "live", "names", "plots", "record_comfort", "simulation")


def __getattr__(name):
    if name in _NAMES:
        return getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted({*globals(), *__all__, *_SUBMODULES})
