"""A test's stand-in for a robot's drivers: publishes an agent's sensor topics and hears its commands."""

from __future__ import annotations

import threading
import time
from collections import defaultdict
from typing import Any

import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import Illuminance, JointState, Range
from std_msgs.msg import Float64MultiArray

from ebts_ga.ros import interfaces as ifc
from ebts_msgs.msg import AgentStep, BehaviorTable, Tactile

from .processes import wait_for

COLLECTIVE_INPUTS = {
    'ir/front': Range,
    'ir/left': Range,
    'ir/right': Range,
    'light/left': Illuminance,
    'light/right': Illuminance,
}
FINGERTIP_INPUTS = {'joint_states': JointState, 'tactile': Tactile}
COMMANDS = {'cmd_vel': TwistStamped, 'joint_velocity_controller/commands': Float64MultiArray}


class AgentProbe:
    """Publishes readings into namespace ``ns`` and records ``trace`` and the command topic."""

    def __init__(self, domain_id: int, ns: str, inputs: dict[str, type], command: str):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('ebts_test_agent_probe', context=self.context)
        self.ns = ns
        self.lock = threading.Lock()
        self.seen: dict[str, list[Any]] = defaultdict(list)
        self.pubs = {t: self.node.create_publisher(k, f'{ns}/{t}', ifc.SENSORS) for t, k in inputs.items()}
        self.table_pub = self.node.create_publisher(BehaviorTable, '/test/best_table', ifc.LATCHED)
        self.node.create_subscription(AgentStep, f'{ns}/trace', lambda m: self._keep('trace', m), ifc.COMMANDS)
        self.node.create_subscription(
            COMMANDS[command], f'{ns}/{command}', lambda m: self._keep('command', m), ifc.COMMANDS
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self._running and self.context.ok():
            self.executor.spin_once(timeout_sec=0.02)

    def _keep(self, kind: str, msg: Any) -> None:
        with self.lock:
            self.seen[kind].append(msg)

    def messages(self, kind: str) -> list[Any]:
        with self.lock:
            return list(self.seen[kind])

    def wait_connected(self, timeout: float = 30) -> None:
        """Until the agent subscribes to every input and publishes its trace and command."""
        wait_for(
            lambda: (
                all(p.get_subscription_count() > 0 for p in self.pubs.values())
                and self.node.count_publishers(f'{self.ns}/trace') > 0
            ),
            timeout,
            what='the agent to connect',
        )

    def publish(self, readings: dict[str, Any], sec: int) -> None:
        """Publish one set of readings, all stamped ``sec``."""
        for topic, msg in readings.items():
            msg.header.stamp = Time(sec=sec, nanosec=0)
            self.pubs[topic].publish(msg)

    def wait_messages(self, kind: str, count: int, timeout: float = 20) -> list[Any]:
        wait_for(lambda: len(self.messages(kind)) >= count, timeout, what=f'{count} {kind} messages')
        return self.messages(kind)

    def close(self) -> None:
        self._running = False
        self.thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def range_msg(value: float, max_range: float) -> Range:
    msg = Range()
    msg.radiation_type = Range.INFRARED
    msg.max_range = max_range
    msg.range = value
    return msg


def light_msg(lux: float) -> Illuminance:
    msg = Illuminance()
    msg.illuminance = lux
    return msg


def time_after(seconds: float) -> float:
    return time.monotonic() + seconds
