"""Console scripts of spacebot_ros (shared by setup.py and the install test)."""

# console script name -> module:function. Each also gets a `ros2 run spacebot_ros <exe>`
# launcher in launchers/ (installed to lib/spacebot_ros/), because pip ignores setup.cfg's
# install_scripts and so would not put the console scripts there itself.
CONSOLE = {
    "spacebot": "spacebot_ros.cli:spacebot_entry",
    "spacebot-sim": "spacebot_ros.cli:sim_entry",
    "spacebot-analyze": "spacebot_ros.cli:analyze_entry",
}
