"""spacebot_ros: SIL bench for reactionless control of a free-floating space robot."""

__version__ = "0.1.0"
