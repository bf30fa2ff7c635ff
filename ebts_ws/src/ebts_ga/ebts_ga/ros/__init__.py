"""The ROS 2 side of EBTS: topics, QoS, conversions, node plumbing (thin adapters)."""
