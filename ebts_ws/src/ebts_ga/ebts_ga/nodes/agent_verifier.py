"""The ``bag play --verify-agent`` node: recorded frames to live agents, their traces and commands back."""

from __future__ import annotations

from typing import Any

from rclpy.node import Node

from ..bag_tools.deployment_bag import RecordedAgent, stamp_of
from ..recording.bag_files import Bag, BagError
from ..recording.bag_writer import QosInfo
from ..ros.recorded_qos import message_class, profile_of, recorded_publisher


class AgentVerifier(Node):
    """Feeds recorded frames to live agents and compares what they do with the recording."""

    def __init__(self, bag: Bag, agents: list[RecordedAgent]):
        super().__init__('ebts_bag_verifier')
        self.agents = agents
        self.input_pubs: dict[str, Any] = {}
        self.traces: dict[str, dict[tuple[int, int], dict[str, Any]]] = {a.namespace: {} for a in agents}
        self.commands: dict[str, list[dict[str, Any]]] = {a.namespace: [] for a in agents}
        for agent in agents:
            for messages in agent.inputs.values():
                for m in messages:
                    if m.topic not in self.input_pubs:
                        publisher = recorded_publisher(self, m.topic, m.schema)
                        if publisher is None:
                            raise BagError(f'{m.topic}: type {m.type_name} is not installed here')
                        self.input_pubs[m.topic] = publisher
            trace_schema = bag.topics[f'{agent.namespace}/trace']
            self._listen(agent.namespace, f'{agent.namespace}/trace', trace_schema, self._on_trace)
            if agent.command_topic:
                self._listen(agent.namespace, agent.command_topic, bag.topics[agent.command_topic], self._on_command)

    def _listen(self, ns: str, topic: str, schema: Any, callback: Any) -> None:
        msg_type = message_class(schema.type_name)
        if msg_type is None:
            raise BagError(f'{topic}: type {schema.type_name} is not installed here')
        decode = schema.decoder
        qos = profile_of(QosInfo(depth=1000))
        on_data: Any = lambda data: callback(ns, decode(data))  # noqa: E731 - raw=True hands over the CDR bytes
        self.create_subscription(msg_type, topic, on_data, qos, raw=True)

    def _on_trace(self, ns: str, decoded: dict[str, Any]) -> None:
        stamp = stamp_of(decoded)
        if stamp is not None and not decoded['stopped']:
            self.traces[ns][stamp] = decoded

    def _on_command(self, ns: str, decoded: dict[str, Any]) -> None:
        self.commands[ns].append(decoded)

    def ready(self) -> bool:
        """Every input has a subscriber and every trace a publisher."""
        if any(p.get_subscription_count() == 0 for p in self.input_pubs.values()):
            return False
        return all(self.count_publishers(f'{a.namespace}/trace') > 0 for a in self.agents)
