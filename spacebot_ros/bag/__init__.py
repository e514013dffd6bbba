"""Recording: rosbag2 run directories (metadata.yaml + MCAP) written through rosbags."""
