"""Offline analysis of recorded runs through rosbags: the paper's Tables 3-6 and Figs. 6-9.

Works in a plain environment with rosbags, numpy and matplotlib (no rclpy, no ROS install):
``spacebot analyze BAG [BAG ...]`` (``spacebot_ros.analysis.cli.main``), or from Python
``read_run(bag)`` then ``build_tables`` / ``write_figures``.
"""

from spacebot_ros.analysis.bagread import AnalysisError, RunData, read_run
from spacebot_ros.analysis.tables import build_tables

__all__ = ["AnalysisError", "RunData", "build_tables", "read_run"]
