"""Recording runs as rosbag2 bags (MCAP storage), and reading them back."""
