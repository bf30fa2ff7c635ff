"""The name of every absolute topic EBTS publishes or reads: one place, free of rclpy.

The bag tools, which run without ROS, read bags by these names; the nodes
publish on them (:mod:`.interfaces` pairs each evolution topic with its type
and QoS). An agent's own topics are relative to its namespace and belong to
its codec (:mod:`.sensor_codec`).
"""

from __future__ import annotations

# the evolution: coordinator and workers
RUN_INFO = '/ebts/run_info'
REQUESTS = '/ebts/requests'
RESULTS = '/ebts/results'
WORKERS = '/ebts/workers'
GENERATION_STATS = '/ebts/generation_stats'
BEST_TABLE = '/ebts/best_table'
INDIVIDUALS = '/ebts/individuals'
WORKER_EVENTS = '/ebts/worker_events'

# the live world, its recording and a replay
CLOCK = '/clock'
WORLD_OBJECT = '/world/object'
WORLD_MARKERS = '/world/markers'
WORLD_EPISODE = '/world/episode'
ROBOT_DESCRIPTION = '/robot_description'
