"""Helpers shared by the EBTS test suite: processes, ROS domains, sockets."""
