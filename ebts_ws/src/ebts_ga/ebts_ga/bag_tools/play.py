"""``bag play``: publish a bag's messages at their recorded timing, and ``--verify-agent``.

Play publishes every message (the recorded CDR bytes) on its recorded topic
and type, with the QoS it was recorded with (latched topics transient
local), in log-time order, ``--rate`` times as fast; ``--clock HZ`` publishes
``/clock`` with the bag's time. The node ``ebts_bag_player`` offers
``~/pause`` and ``~/resume`` (std_srvs/Trigger). A topic whose type is not
installed is left out, with one warning.

``--verify-agent`` works on a deployment bag: for each agent (a namespace
with a ``trace`` topic) it publishes the recorded sensor messages of one
frame, waits for every running agent's trace and command of that frame, and
compares them with the recorded ones (sensor bits, row, actuator bits, and
the command's fields). It reports the first difference (exit 4), or that
every frame agreed (exit 0).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import threading
import time
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

from builtin_interfaces.msg import Time
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger
from tqdm import tqdm

from ..cli import fail
from ..recording.bag_files import Bag, BagError, BagMessage, TopicSchema, UndecodableError, codec_for
from ..recording.bag_writer import QosInfo
from ..recording.cdr import CdrError
from ..ros.node_main import node_main, spin_until
from ..ros.recorded_qos import profile_of

PROG = 'bag play'
MISMATCH = 4
COMMAND_TYPES = ('geometry_msgs/msg/TwistStamped', 'std_msgs/msg/Float64MultiArray')
NOT_INPUTS = ('ebts_msgs/msg/AgentStep', 'nav_msgs/msg/Odometry', *COMMAND_TYPES)


def message_class(type_name: str) -> type | None:
    """The installed Python class of 'pkg/msg/Type', or None."""
    try:
        package, kind, name = type_name.split('/')
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ValueError, ImportError, AttributeError):
        return None


def recorded_publisher(node: Node, topic: str, schema: TopicSchema) -> Any | None:
    """A publisher of ``topic`` on its recorded type and QoS (None when that type is not installed here)."""
    msg_type = message_class(schema.type_name)
    if msg_type is None or schema.message_encoding != 'cdr':
        return None
    qos = QosInfo.from_channel(schema.metadata.get('offered_qos_profiles', ''))
    return node.create_publisher(msg_type, topic, profile_of(qos))


class Player(Node):
    """Publishers for a bag's topics, the pause/resume services and /clock."""

    def __init__(self, bag: Bag, topics: list[str]):
        super().__init__('ebts_bag_player')
        self.paused = False
        self.publishers_: dict[str, Any] = {}
        for topic in topics:
            publisher = recorded_publisher(self, topic, bag.topics[topic])
            if publisher is None:
                self.get_logger().warning(
                    f'{topic}: type {bag.topics[topic].type_name!r} is not installed here; not played'
                )
                continue
            self.publishers_[topic] = publisher
        self.create_service(Trigger, '~/pause', self._pause)
        self.create_service(Trigger, '~/resume', self._resume)
        self.clock_pub = self.create_publisher(Clock, '/clock', 10)

    def _pause(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.paused = True
        response.success, response.message = True, 'paused'
        return response

    def _resume(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.paused = False
        response.success, response.message = True, 'resumed'
        return response

    def publish_clock(self, bag_time_ns: int) -> None:
        """Publish /clock at ``bag_time_ns``."""
        msg = Clock()
        msg.clock = Time(sec=bag_time_ns // 1_000_000_000, nanosec=bag_time_ns % 1_000_000_000)
        self.clock_pub.publish(msg)


def _played(bag: Bag, topics: list[str], start_offset: float) -> list[BagMessage]:
    chosen = set(topics)
    messages = [m for m in bag.messages() if m.topic in chosen]
    messages.sort(key=lambda m: m.log_time)  # stable: recorded order among equal times
    first = bag.start_ns + round(start_offset * 1e9)
    return [m for m in messages if m.log_time >= first]


def play(
    player: Player, messages: list[BagMessage], args: argparse.Namespace, stop: threading.Event, idle: Any
) -> None:
    """Publish ``messages`` at their recorded spacing divided by ``rate`` (forever with ``loop``).

    ``idle(seconds)`` waits while serving the node's services.
    """
    if not messages:
        return
    rate = float(args.rate)
    clock_period = 1.0 / float(args.clock) if args.clock else None
    while not stop.is_set():
        origin = messages[0].log_time
        wall_start = time.monotonic()
        paused_for = 0.0
        next_clock = 0.0
        bar = tqdm(total=len(messages), desc='playing', unit='msg', disable=None, leave=False, file=sys.stderr)
        for m in messages:
            due = (m.log_time - origin) / 1e9 / rate
            while not stop.is_set():
                if player.paused:
                    began = time.monotonic()
                    while player.paused and not stop.is_set():
                        idle(0.05)
                    paused_for += time.monotonic() - began
                    continue
                now = time.monotonic() - wall_start - paused_for
                if clock_period is not None and now >= next_clock:
                    player.publish_clock(origin + round(now * rate * 1e9))
                    next_clock = now + clock_period
                wait = due - now
                if wait <= 0:
                    break
                idle(min(wait, clock_period or wait, 0.05))
            if stop.is_set():
                break
            player.publishers_[m.topic].publish(m.data)
            if clock_period is not None and due >= next_clock:
                player.publish_clock(m.log_time)
            bar.update(1)
        bar.close()
        if not args.loop:
            return


# -- verify-agent -------------------------------------------------------------------------
def _stamp(decoded: dict[str, Any]) -> tuple[int, int] | None:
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
            decoded = codec_for(m.schema)(m.data)
        except (CdrError, UndecodableError) as exc:
            raise BagError(f'a message on {m.topic} does not decode: {exc}') from None
        if m.topic == f'{ns}/trace':
            stamp = _stamp(decoded)
            if stamp is not None and not decoded['stopped']:
                agent.traces[stamp] = decoded
        elif m.topic == agent.command_topic:
            agent.commands.append(decoded)
        elif m.type_name not in NOT_INPUTS:
            stamp = _stamp(decoded)
            if stamp is not None:
                agent.inputs[stamp].append(m)
    return agents


def _difference(recorded: Any, live: Any, path: str = '') -> str | None:
    if isinstance(recorded, dict) and isinstance(live, dict):
        for key in recorded:
            if key == 'header':
                continue  # frame ids and stamps of commands are the agent's own
            found = _difference(recorded[key], live.get(key), f'{path}{key}.')
            if found:
                return found
        return None
    if recorded != live:
        return f'{path.rstrip(".")}: recorded {recorded!r}, now {live!r}'
    return None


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
        decode = codec_for(schema)
        qos = profile_of(QosInfo(depth=1000))
        on_data: Any = lambda data: callback(ns, decode(data))  # noqa: E731 - raw=True hands over the CDR bytes
        self.create_subscription(msg_type, topic, on_data, qos, raw=True)

    def _on_trace(self, ns: str, decoded: dict[str, Any]) -> None:
        stamp = _stamp(decoded)
        if stamp is not None and not decoded['stopped']:
            self.traces[ns][stamp] = decoded

    def _on_command(self, ns: str, decoded: dict[str, Any]) -> None:
        self.commands[ns].append(decoded)

    def ready(self) -> bool:
        """Every input has a subscriber and every trace a publisher."""
        if any(p.get_subscription_count() == 0 for p in self.input_pubs.values()):
            return False
        return all(self.count_publishers(f'{a.namespace}/trace') > 0 for a in self.agents)


def verify_agents(bag: Bag, timeout: float, stop: threading.Event) -> int:
    """Run --verify-agent against the live agents; the exit status."""
    agents = recorded_agents(bag)
    verifier = AgentVerifier(bag, agents)
    executor = SingleThreadedExecutor()
    executor.add_node(verifier)
    try:
        if not spin_until(executor, verifier.ready, timeout, stop):
            names = ', '.join(a.namespace for a in agents)
            return fail(PROG, f'no running agent for every one of {names} within {timeout:g} s', 1)
        frames = sorted(set().union(*(a.traces for a in agents)))
        commands = {a.namespace: a.command_at() for a in agents}
        bar = tqdm(total=len(frames), desc='verifying', unit='frame', disable=None, leave=False, file=sys.stderr)
        for number, stamp in enumerate(frames, 1):
            before = {a.namespace: len(verifier.commands[a.namespace]) for a in agents}
            for agent in agents:
                for m in agent.inputs.get(stamp, []):
                    verifier.input_pubs[m.topic].publish(m.data)
            waiting = [a for a in agents if stamp in a.traces]

            def answered(
                waiting: list[RecordedAgent] = waiting, before: dict[str, int] = before, stamp: tuple[int, int] = stamp
            ) -> bool:
                return all(
                    stamp in verifier.traces[a.namespace]
                    and (not a.command_topic or len(verifier.commands[a.namespace]) > before[a.namespace])
                    for a in waiting
                )

            if not spin_until(executor, answered, timeout, stop):
                if stop.is_set():
                    return 130
                late = [a.namespace for a in waiting if stamp not in verifier.traces[a.namespace]]
                return fail(PROG, f'frame {number} (stamp {stamp[0]}.{stamp[1]:09d}): no answer from {late}', MISMATCH)
            for agent in waiting:
                where = f'frame {number} (stamp {stamp[0]}.{stamp[1]:09d}), {agent.namespace}'
                found = _difference(agent.traces[stamp], verifier.traces[agent.namespace][stamp], 'trace.')
                if found is None and agent.command_topic:
                    recorded = commands[agent.namespace].get(stamp)
                    live = verifier.commands[agent.namespace][before[agent.namespace]]
                    found = _difference(recorded, live, 'command.')
                if found:
                    print(f'{PROG}: first difference: {where}: {found}', file=sys.stderr)
                    return MISMATCH
            bar.update(1)
        bar.close()
        print(
            f'{len(frames)} frames of {len(agents)} agents ({", ".join(a.namespace for a in agents)}) act as recorded'
        )
        return 0
    finally:
        executor.remove_node(verifier)
        verifier.destroy_node()


def play_main(args: argparse.Namespace, bag: Bag) -> int:
    """``bag play`` with parsed arguments (rclpy is initialised and shut down here)."""
    if args.rate <= 0:
        return fail(PROG, f'--rate must be > 0, got {args.rate}', 2)
    if args.clock is not None and args.clock <= 0:
        return fail(PROG, f'--clock must be > 0 Hz, got {args.clock}', 2)
    topics = list(args.topics or bag.topics)
    for topic in topics:
        if topic not in bag.topics:
            raise BagError(f'the bag has no topic {topic}')

    def run(stop: threading.Event) -> int:
        if args.verify_agent:
            return verify_agents(bag, float(args.agent_timeout), stop)
        player = Player(bag, topics)
        executor = SingleThreadedExecutor()
        executor.add_node(player)

        def idle(seconds: float) -> None:
            deadline = time.monotonic() + seconds
            while not stop.is_set() and (left := deadline - time.monotonic()) > 0:
                executor.spin_once(timeout_sec=min(left, 0.05))

        try:
            player.paused = bool(args.start_paused)
            idle(max(0.0, float(args.delay)))
            play(player, _played(bag, list(player.publishers_), float(args.start_offset)), args, stop, idle)
            idle(0.2)  # let reliable subscribers take the last messages before the publishers go
            return 0
        finally:
            executor.remove_node(player)
            player.destroy_node()

    return node_main(PROG, '', ['bag'], run, ())  # a BagError reaches the bag command: one line, status 1
