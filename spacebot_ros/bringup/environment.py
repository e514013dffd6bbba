"""The environment every node process gets: loopback discovery, our Fast DDS profile."""

from __future__ import annotations

import os
from pathlib import Path

import spacebot_ros

FASTDDS_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="spacebot_bringup" is_default_profile="true">
    <rtps><builtin><discovery_config>
      <initialAnnouncements><count>40</count><period><nanosec>100000000</nanosec></period>
      </initialAnnouncements>
    </discovery_config></builtin></rtps>
  </participant>
  <data_writer profile_name="spacebot_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
"""
_PROFILE_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def child_env(workdir: Path | None = None) -> dict[str, str]:
    """The nodes' environment: this one, DDS on this host unless the user chose otherwise,
    this checkout first on the path so every node runs the code bringup runs, and (unless
    the user has a Fast DDS profile of their own) quicker participant discovery."""
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    root = str(Path(spacebot_ros.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join(
        [root, *[p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]]
    )
    env["PYTHONUNBUFFERED"] = "1"
    fast = env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") == "rmw_fastrtps_cpp"
    if workdir is not None and fast and not any(env.get(v) for v in _PROFILE_VARS):
        profile = workdir / "fastdds_profile.xml"
        profile.write_text(FASTDDS_PROFILE, encoding="utf-8")
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    return env
