"""``ros2 run ebts_ga bag VERB``: inspect, check, export, cut and play EBTS bags (rclpy only for play)."""
