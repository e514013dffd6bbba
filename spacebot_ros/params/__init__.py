"""One configuration path: ROS 2 parameter YAML files, validated once against one schema."""

from spacebot_ros.params.loader import ConfigError, Params, load_params
from spacebot_ros.params.schema import SCHEMA, SECTIONS, ParamSpec

__all__ = ["SCHEMA", "SECTIONS", "ConfigError", "ParamSpec", "Params", "load_params"]
