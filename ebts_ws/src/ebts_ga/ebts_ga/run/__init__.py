"""One run: its configuration, directory, GA bookkeeping, work scheduling and answers (ROS-free)."""
