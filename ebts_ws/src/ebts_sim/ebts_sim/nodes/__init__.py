"""ROS 2 nodes of ebts_sim: one node class per module, named after its executable or verb."""
