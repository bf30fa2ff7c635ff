"""ROS 2 nodes of ebts_ga: one node class per module, named after its executable or verb."""
