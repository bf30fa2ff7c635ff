"""A test's stand-in for a robot's drivers: publishes an agent's sensor topics and hears its commands."""

from __future__ import annotations

import time
from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Illuminance, JointState, Range
from std_msgs.msg import Float64MultiArray

from ebts_ga.ros import interfaces as ifc
from ebts_msgs.msg import AgentStep, BehaviorTable, Tactile

from .probe_node import ProbeNode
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


class AgentProbe(ProbeNode):
    """Publishes readings into namespace ``ns`` and records ``trace`` and the command topic."""

    def __init__(self, domain_id: int, ns: str, inputs: dict[str, type], command: str):
        super().__init__(domain_id, 'ebts_test_agent_probe')
        self.ns = ns
        self.pubs = {t: self.node.create_publisher(k, f'{ns}/{t}', ifc.SENSORS) for t, k in inputs.items()}
        self.table_pub = self.node.create_publisher(BehaviorTable, '/test/best_table', ifc.LATCHED)
        self.node.create_subscription(AgentStep, f'{ns}/trace', self.keeper('trace'), ifc.COMMANDS)
        self.node.create_subscription(COMMANDS[command], f'{ns}/{command}', self.keeper('command'), ifc.COMMANDS)
        self.start()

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
