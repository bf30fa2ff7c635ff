"""The ``bag play`` node: publishers for a bag's topics, rosbag2's player services and /clock."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

from builtin_interfaces.msg import Time
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from ebts_msgs.srv import SetRate

from ..recording.bag_files import Bag, BagMessage
from ..recording.bag_writer import QosInfo
from ..ros import topic_names
from ..ros.recorded_qos import recorded_publisher

if TYPE_CHECKING:
    from ..bag_tools.play import Playback


class Player(Node):
    """Publishers for a bag's topics, rosbag2's player services and /clock."""

    def __init__(self, bag: Bag, topics: list[str], remap: dict[str, str], overrides: dict[str, QosInfo]):
        super().__init__('rosbag2_player')
        self.playback: Playback | None = None
        self.publishers_: dict[str, Any] = {}
        for topic in topics:
            publisher = recorded_publisher(self, remap.get(topic, topic), bag.topics[topic], overrides.get(topic))
            if publisher is None:
                self.get_logger().warning(
                    f'{topic}: type {bag.topics[topic].type_name!r} is not installed here; not played'
                )
                continue
            self.publishers_[topic] = publisher
        for name, handler in [
            ('pause', self._pause),
            ('resume', self._resume),
            ('toggle_paused', self._toggle),
            ('is_paused', self._is_paused),
            ('play_next', self._play_next),
        ]:
            self.create_service(Trigger, f'~/{name}', handler)
        self.create_service(SetRate, '~/set_rate', self._set_rate)
        self.clock_pub = self.create_publisher(Clock, topic_names.CLOCK, 10)

    def _answer(self, response: Any, success: bool, message: str) -> Any:
        response.success, response.message = success, message
        return response

    def _pause(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        assert self.playback is not None
        self.playback.set_paused(True, time.monotonic())
        return self._answer(response, True, 'paused')

    def _resume(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        assert self.playback is not None
        self.playback.set_paused(False, time.monotonic())
        return self._answer(response, True, 'resumed')

    def _toggle(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        assert self.playback is not None
        self.playback.set_paused(not self.playback.paused, time.monotonic())
        return self._answer(response, True, 'paused' if self.playback.paused else 'resumed')

    def _is_paused(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        assert self.playback is not None
        paused = self.playback.paused
        return self._answer(response, paused, 'paused' if paused else 'playing')

    def _play_next(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        assert self.playback is not None
        played = self.playback.paused and self.playback.play_next(self, time.monotonic())
        return self._answer(response, played, 'played the next message' if played else 'not paused, or at the end')

    def _set_rate(self, request: SetRate.Request, response: SetRate.Response) -> SetRate.Response:
        assert self.playback is not None
        response.success = bool(request.rate > 0)
        if response.success:
            self.playback.set_rate(float(request.rate), time.monotonic())
            self.get_logger().info(f'Set rate to {request.rate:g}')
        return response

    def publish_clock(self, bag_time_ns: int) -> None:
        """Publish /clock at ``bag_time_ns``."""
        msg = Clock()
        msg.clock = Time(sec=bag_time_ns // 1_000_000_000, nanosec=bag_time_ns % 1_000_000_000)
        self.clock_pub.publish(msg)

    def publish(self, message: BagMessage) -> None:
        """Publish one recorded message's bytes on its topic."""
        self.publishers_[message.topic].publish(message.data)
