"""Analysis of the railway-wagon simulation's ROS 2 runs in Python.

* :func:`read_bag`: a rosbag2 MCAP bag (``wagon run``, ``wagon_bag record``, ``ros2 bag record``)
  as one pandas DataFrame per topic, indexed by sim time.
* :class:`wagon_analysis.live.Collector`: rclpy, collects the wagon topics while a run goes on
  (imported on demand, so that reading bags does not need rclpy).
* :mod:`wagon_analysis.plots`: the paper's figures from bags or a live collection.
* :mod:`wagon_analysis.compare`: peak/RMS per body and the comfort figures of ``wagon_bag analyze``.
* :mod:`wagon_analysis.names`: the topic, body, wheel and node names and the paper's gains.

The names above and the submodules are loaded on first use, so that ``wagon_analysis.names``
imports neither pandas nor rclpy (test peers and benchmark scripts use it).
"""

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .bag import BagError, BagInfo, bag_info, flatten, one_per_step, read_bag

__all__ = ["BagError", "BagInfo", "bag_info", "flatten", "one_per_step", "read_bag"]
__version__ = "0.1.0"

_SUBMODULES = ("bag", "cli", "compare", "live", "names", "plots")


def __getattr__(name):
    if name in __all__:
        from . import bag

        return getattr(bag, name)
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted({*globals(), *__all__, *_SUBMODULES})
