"""Pure algorithms (numpy, scipy, Pinocchio): no rclpy import may appear below this package."""
