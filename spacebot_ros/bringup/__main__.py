"""``python -m spacebot_ros.bringup`` is ``spacebot-bringup``."""

from spacebot_ros.bringup import entry

entry()
