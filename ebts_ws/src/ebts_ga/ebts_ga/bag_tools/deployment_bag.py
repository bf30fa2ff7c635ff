"""What a deployment bag holds of each agent: its inputs, traces and commands by stamp (``--verify-agent``)."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

from ..recording.bag_files import Bag, BagError, BagMessage, UndecodableError
from ..recording.cdr import CdrError

COMMAND_TYPES = ('geometry_msgs/msg/TwistStamped', 'std_msgs/msg/Float64MultiArray')
NOT_INPUTS = ('ebts_msgs/msg/AgentStep', 'nav_msgs/msg/Odometry', *COMMAND_TYPES)


def stamp_of(decoded: dict[str, Any]) -> tuple[int, int] | None:
    """The (sec, nanosec) of a decoded message's header, or None if it has none."""
    header = decoded.get('header')
    if not isinstance(header, dict):
        return None
    return int(header['stamp']['sec']), int(header['stamp']['nanosec'])


@dataclass
class RecordedAgent:
    """What a deployment bag holds of one agent."""

    namespace: str
    inputs: dict[tuple[int, int], list[BagMessage]] = field(default_factory=lambda: defaultdict(list))
    traces: dict[tuple[int, int], dict[str, Any]] = field(default_factory=dict)
    command_topic: str = ''
    commands: list[dict[str, Any]] = field(default_factory=list)  # in order, one per non-stop trace

    def command_at(self) -> dict[tuple[int, int], dict[str, Any]]:
        """The recorded command of each traced stamp (the k-th command answers the k-th step)."""
        return dict(zip(sorted(self.traces), self.commands, strict=False))


def recorded_agents(bag: Bag) -> list[RecordedAgent]:
    """Every agent of a deployment bag, with its inputs and traces by stamp; BagError if there is none."""
    agents = []
    for topic, schema in bag.topics.items():
        if schema.type_name != 'ebts_msgs/msg/AgentStep' or not topic.endswith('/trace'):
            continue
        agent = RecordedAgent(topic[: -len('/trace')])
        for t, s in bag.topics.items():
            if t.startswith(agent.namespace + '/') and s.type_name in COMMAND_TYPES:
                agent.command_topic = t
        agents.append(agent)
    if not agents:
        raise BagError(f'{bag.path} records no agent traces (<ns>/trace): --verify-agent needs a deployment bag')
    by_ns = {a.namespace: a for a in agents}
    for m in bag.messages():
        ns = next((n for n in by_ns if m.topic.startswith(n + '/')), None)
        if ns is None:
            continue
        agent = by_ns[ns]
        try:
            decoded = m.schema.decoder(m.data)
        except (CdrError, UndecodableError) as exc:
            raise BagError(f'a message on {m.topic} does not decode: {exc}') from None
        if m.topic == f'{ns}/trace':
            stamp = stamp_of(decoded)
            if stamp is not None and not decoded['stopped']:
                agent.traces[stamp] = decoded
        elif m.topic == agent.command_topic:
            agent.commands.append(decoded)
        elif m.type_name not in NOT_INPUTS:
            stamp = stamp_of(decoded)
            if stamp is not None:
                agent.inputs[stamp].append(m)
    return agents


def difference(recorded: Any, live: Any, path: str = '') -> str | None:
    """The first field where ``live`` differs from ``recorded`` (headers aside), as one line, or None."""
    if isinstance(recorded, dict) and isinstance(live, dict):
        for key in recorded:
            if key == 'header':
                continue  # frame ids and stamps of commands are the agent's own
            found = difference(recorded[key], live.get(key), f'{path}{key}.')
            if found:
                return found
        return None
    if recorded != live:
        return f'{path.rstrip(".")}: recorded {recorded!r}, now {live!r}'
    return None
