"""The recorder node of ``deploy``: every topic of a deployment to a bag, and what the check needs."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from nav_msgs.msg import Odometry
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from ebts_ga.recording.bag_writer import BagWriter
from ebts_ga.ros import interfaces as ifc
from ebts_ga.ros import topic_names
from ebts_ga.ros.recorded_qos import recorded_qos
from ebts_ga.ros.sensor_codec import Codec
from ebts_msgs.msg import AgentStep, WorldEpisode


def _type_name(msg_type: type) -> str:
    return f'{msg_type.__module__.split(".")[0]}/msg/{msg_type.__name__}'


@dataclass
class Recorded:
    """What the recorder kept for the check, by global frame (1-based)."""

    traces: dict[tuple[str, int], AgentStep] = field(default_factory=dict)
    poses: dict[tuple[str, int], Odometry] = field(default_factory=dict)
    episodes: list[WorldEpisode] = field(default_factory=list)
    frames: int = 0


class Recorder(Node):
    """Records every topic of a deployment to a bag and keeps what the check needs."""

    def __init__(self, bag: BagWriter, names: list[str], codecs: list[Codec], frame_seconds: float):
        super().__init__('ebts_deploy_recorder')
        self.bag = bag
        self.frame_seconds = frame_seconds
        self.kept = Recorded()
        self.messages = 0  # recorded so far
        topics: list[tuple[str, type, Any]] = [
            (topic_names.CLOCK, Clock, ifc.SENSORS),
            (topic_names.WORLD_OBJECT, Odometry, ifc.SENSORS),
            (topic_names.WORLD_MARKERS, MarkerArray, ifc.SENSORS),
            (topic_names.WORLD_EPISODE, WorldEpisode, ifc.LATCHED),
            (topic_names.ROBOT_DESCRIPTION, String, ifc.LATCHED),
        ]
        for name, codec in zip(names, codecs, strict=True):
            topics += [(f'{name}/{t}', k, ifc.SENSORS) for t, k in codec.inputs.items()]
            topics += [
                (f'{name}/{codec.COMMAND_TOPIC}', codec.COMMAND_TYPE, ifc.COMMANDS),
                (f'{name}/trace', AgentStep, ifc.COMMANDS),
                (f'{name}/odom', Odometry, ifc.SENSORS),
            ]
        self.subscriptions_expecting_publishers: list[Any] = []
        for topic, msg_type, qos in topics:
            bag.add_topic(topic, _type_name(msg_type), recorded_qos(qos))
            sub = self.create_subscription(msg_type, topic, self._keeper(topic, msg_type), qos, raw=True)
            if topic != topic_names.ROBOT_DESCRIPTION:
                self.subscriptions_expecting_publishers.append(sub)
        self.resume = self.create_client(Trigger, '/ebts_world/resume')
        self.started = False

    def start_when_heard(self) -> None:
        """Resume the (paused) world once every topic's publisher is matched: nothing goes unrecorded."""
        if self.started or not all(s.get_publisher_count() > 0 for s in self.subscriptions_expecting_publishers):
            return
        if self.resume.service_is_ready():
            self.resume.call_async(Trigger.Request())
            self.started = True

    def drain(self, executor: Executor, episodes: int, quiet: float = 0.5, limit: float = 30.0) -> None:
        """Take what the subscriptions still hold once the world has ended.

        It spins until ``episodes`` episodes are in and nothing has come for ``quiet`` seconds, or for at most
        ``limit`` seconds. The recorder may lag a lockstep world by many frames on a loaded machine, and what
        it has received but not yet written waits in its subscriptions' queues.
        """
        end, quiet_since, heard = time.monotonic() + limit, time.monotonic(), self.messages
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
            if self.messages != heard:
                heard, quiet_since = self.messages, time.monotonic()
            elif time.monotonic() - quiet_since > quiet and len(self.kept.episodes) >= episodes:
                return

    def _frame(self, msg: Any) -> int:
        return round((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9) / self.frame_seconds)

    def _keeper(self, topic: str, msg_type: type) -> Callable[[bytes], None]:
        agent = topic.rsplit('/', 1)[0]

        def keep(data: bytes) -> None:
            self.bag.write_serialized(topic, data)
            self.messages += 1
            if msg_type is Clock and topic == topic_names.CLOCK:
                self.kept.frames += 1
            elif msg_type is AgentStep:
                step = deserialize_message(data, AgentStep)
                if not step.stopped:
                    self.kept.traces[(agent, self._frame(step))] = step
            elif msg_type is Odometry:
                odom = deserialize_message(data, Odometry)
                self.kept.poses[(agent if topic.endswith('/odom') else 'object', self._frame(odom))] = odom
            elif msg_type is WorldEpisode:
                self.kept.episodes.append(deserialize_message(data, WorldEpisode))

        return keep
