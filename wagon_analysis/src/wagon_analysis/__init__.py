"""Analysis of the railway-wagon simulation's ROS 2 runs in Python.

* :func:`read_bag`: a rosbag2 MCAP bag (``wagon run``, ``wagon_bag record``, ``ros2 bag record``)
  as one pandas DataFrame per topic, indexed by sim time.
* :class:`wagon_analysis.live.Collector`: rclpy, collects the wagon topics while a run goes on
  (imported on demand, so that reading bags does not need rclpy).
* :mod:`wagon_analysis.plots`: the paper's figures from bags or a live collection.
* :mod:`wagon_analysis.compare`: peak/RMS per body and the comfort figures of ``wagon_bag analyze``.
"""

from .bag import BagError, BagInfo, bag_info, flatten, one_per_step, read_bag

__all__ = ["BagError", "BagInfo", "bag_info", "flatten", "one_per_step", "read_bag"]
__version__ = "0.1.0"
