"""Drawing the robot: geometry from the model (Table 1) and the markers of one state.

Pure (no rclpy): the viewer node, the simulator and ``spacebot animate`` share it.
"""
