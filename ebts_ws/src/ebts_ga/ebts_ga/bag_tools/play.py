"""``bag play``: publish a bag's messages at their recorded timing, and ``--verify-agent``.

Play publishes every message (the recorded CDR bytes) on its recorded topic
and type, with the QoS it was recorded with (latched topics transient
local), in log-time order, ``--rate`` times as fast; ``--clock HZ`` publishes
``/clock`` with the bag's time. As in Jazzy's ``ros2 bag play`` the node is
``rosbag2_player`` and offers ``~/pause``, ``~/resume``, ``~/toggle_paused``,
``~/is_paused``, ``~/play_next`` and ``~/set_rate``. rosbag2_interfaces is not
in the package index, so these are std_srvs/Trigger (``is_paused``: success
is whether playback is paused; ``play_next``: success is whether a message
was played) and ebts_msgs/SetRate. On a terminal, the keys are rosbag2's:
space pauses and resumes, the right arrow plays the next message, up and
down change the rate by 10 %. A topic whose type is not installed is left
out, with one warning.

``--verify-agent`` works on a deployment bag: for each agent (a namespace
with a ``trace`` topic) it publishes the recorded sensor messages of one
frame, waits for every running agent's trace and command of that frame, and
compares them with the recorded ones (sensor bits, row, actuator bits, and
the command's fields). It reports the first difference (exit 4), or that
every frame agreed (exit 0).
"""

from __future__ import annotations

import argparse
import os
import re
import select
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from rclpy.executors import SingleThreadedExecutor

from ..cli import fail, progress_bar
from ..nodes.agent_verifier import AgentVerifier
from ..nodes.bag_player import Player
from ..recording.bag_files import Bag, BagError, BagMessage
from ..recording.bag_writer import QosInfo
from ..ros.node_main import node_main, spin_until
from .deployment_bag import RecordedAgent, difference, recorded_agents

PROG = 'bag play'
MISMATCH = 4
KEYS = {b' ': 'toggle', b'\x1b[C': 'next', b'\x1b[A': 'faster', b'\x1b[B': 'slower'}  # rosbag2's keys
KEY_HINTS = (
    'SPACE for Pause/Resume',
    'CURSOR_RIGHT for Play Next Message',
    'CURSOR_UP for Increase Rate 10%',
    'CURSOR_DOWN for Decrease Rate 10%',
)


def qos_overrides(path: str | None) -> dict[str, QosInfo]:
    """``--qos-profile-overrides-path``: topic -> {history, depth, reliability, durability}, as rosbag2 reads it."""
    if not path:
        return {}
    try:
        entries = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise BagError(f'{path}: cannot read QoS overrides: {exc}') from None
    if not isinstance(entries, dict) or not all(isinstance(v, dict) for v in entries.values()):
        raise BagError(f'{path}: QoS overrides must map each topic to its policies')
    return {str(topic): QosInfo.from_metadata(policies) for topic, policies in entries.items()}


def remappings(rules: list[str] | None) -> dict[str, str]:
    """``--remap old:=new`` rules, topic to topic."""
    out = {}
    for rule in rules or []:
        old, sep, new = rule.partition(':=')
        if not sep or not old or not new:
            raise BagError(f'--remap takes old_topic:=new_topic, got {rule!r}')
        out[old] = new
    return out


def selected_topics(bag: Bag, args: argparse.Namespace) -> list[str]:
    """The topics to play: ``--topics`` and ``-e``, less ``--exclude-topics`` and ``-x`` (rosbag2's rule)."""
    for topic in args.topics or []:
        if topic not in bag.topics:
            raise BagError(f'the bag has no topic {topic}')
    try:
        include = re.compile(args.regex) if args.regex else None
        exclude = re.compile(args.exclude_regex) if args.exclude_regex else None
    except re.error as exc:
        raise BagError(f'not a regular expression: {exc}') from None
    chosen = [
        t
        for t in bag.topics
        if (not args.topics and include is None) or t in (args.topics or []) or (include and include.search(t))
    ]
    return [t for t in chosen if t not in (args.exclude_topics or []) and not (exclude and exclude.search(t))]


@dataclass
class Playback:
    """Where playback is: the next message, the rate, and which bag time a wall-clock instant maps to."""

    messages: list[BagMessage]
    rate: float
    paused: bool
    clock_topics: frozenset[str] = frozenset()
    index: int = 0
    bag_anchor: int = 0  # bag time [ns] at wall_anchor
    wall_anchor: float = 0.0

    def restart(self, now: float) -> None:
        """From the first message again."""
        self.index, self.bag_anchor, self.wall_anchor = 0, self.messages[0].log_time, now

    def bag_time(self, now: float) -> int:
        """The bag time that wall-clock instant ``now`` stands for."""
        if self.paused:
            return self.bag_anchor
        return self.bag_anchor + round((now - self.wall_anchor) * self.rate * 1e9)

    def set_paused(self, paused: bool, now: float) -> None:
        """Pause (bag time stops) or resume (it goes on from where it stopped)."""
        self.bag_anchor, self.wall_anchor, self.paused = self.bag_time(now), now, paused

    def set_rate(self, rate: float, now: float) -> None:
        """Go on at ``rate`` from the present bag time."""
        self.bag_anchor, self.wall_anchor, self.rate = self.bag_time(now), now, rate

    @property
    def done(self) -> bool:
        """Every message played."""
        return self.index >= len(self.messages)

    def play_next(self, player: Player, now: float) -> bool:
        """Publish the next message now, and move bag time to it; False at the end."""
        if self.done:
            return False
        message = self.messages[self.index]
        self.bag_anchor, self.wall_anchor = message.log_time, now
        self._publish(player, message)
        return True

    def play_due(self, player: Player, now: float) -> bool:
        """Publish the next message if its time has come; whether one was published."""
        if self.done or self.paused or self.messages[self.index].log_time > self.bag_time(now):
            return False
        self._publish(player, self.messages[self.index])
        return True

    def seconds_to_next(self, now: float) -> float:
        """Wall seconds until the next message is due (inf when paused or done)."""
        if self.done or self.paused:
            return float('inf')
        return (self.messages[self.index].log_time - self.bag_time(now)) / 1e9 / self.rate

    def _publish(self, player: Player, message: BagMessage) -> None:
        player.publish(message)
        if message.topic in self.clock_topics:
            player.publish_clock(message.log_time)
        self.index += 1


def _played(bag: Bag, topics: list[str], args: argparse.Namespace) -> list[BagMessage]:
    chosen = set(topics)
    messages = [m for m in bag.messages() if m.topic in chosen]
    messages.sort(key=lambda m: m.log_time)  # stable: recorded order among equal times
    first = bag.start_ns + round(float(args.start_offset) * 1e9)
    last = float('inf')
    if args.playback_duration is not None:
        last = first + round(float(args.playback_duration) * 1e9)
    if args.playback_until_sec is not None:
        last = min(last, round(float(args.playback_until_sec) * 1e9))
    if args.playback_until_nsec is not None:
        last = min(last, int(args.playback_until_nsec))
    return [m for m in messages if first <= m.log_time <= last]


@contextmanager
def keyboard(enabled: bool) -> Iterator[Any]:
    """On a terminal (and unless disabled): a function returning the control keys pressed, the terminal in cbreak."""
    if not enabled or not sys.stdin.isatty():
        yield lambda: []
        return
    import termios
    import tty

    fd = sys.stdin.fileno()
    saved = termios.tcgetattr(fd)
    tty.setcbreak(fd)

    def pressed() -> list[str]:
        keys: list[str] = []
        while select.select([fd], [], [], 0)[0]:
            data = os.read(fd, 16)
            while data:
                key = next((k for k in KEYS if data.startswith(k)), data[:1])
                if key in KEYS:
                    keys.append(KEYS[key])
                data = data[len(key) :]
        return keys

    try:
        yield pressed
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)


def play(player: Player, playback: Playback, args: argparse.Namespace, stop: threading.Event, idle: Any) -> None:
    """Publish the messages at their recorded spacing divided by the rate (forever with ``loop``).

    ``idle(seconds)`` waits while serving the node's services.
    """
    if not playback.messages:
        return
    clock_period = 1.0 / float(args.clock) if args.clock else None
    log = player.get_logger()
    with keyboard(not args.disable_keyboard_controls) as pressed:
        if sys.stdin.isatty() and not args.disable_keyboard_controls:
            for text in KEY_HINTS:
                log.info(f'Press {text}')
        while not stop.is_set():
            playback.restart(time.monotonic())
            if playback.paused:
                playback.set_paused(True, time.monotonic())
            bar = progress_bar(len(playback.messages), 'playing', 'msg', terminal_only=True)
            next_clock = 0.0
            while not stop.is_set() and not playback.done:
                now = time.monotonic()
                for key in pressed():
                    if key == 'toggle':
                        playback.set_paused(not playback.paused, now)
                    elif key == 'next' and playback.paused:
                        bar.update(playback.play_next(player, now))
                    elif key in ('faster', 'slower'):
                        playback.set_rate(playback.rate * (1.1 if key == 'faster' else 0.9), now)
                        log.info(f'Set rate to {playback.rate:g}')
                if clock_period is not None and now >= next_clock:
                    player.publish_clock(playback.bag_time(now))
                    next_clock = now + clock_period
                if playback.play_due(player, now):
                    bar.update(1)
                    continue
                wait = min(playback.seconds_to_next(now), 0.05)
                if clock_period is not None:
                    wait = min(wait, max(0.0, next_clock - now))
                idle(wait)
            bar.n = playback.index
            bar.close()
            if not args.loop:
                return


# -- verify-agent -------------------------------------------------------------------------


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
        bar = progress_bar(len(frames), 'verifying', 'frame', terminal_only=True)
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
                found = difference(agent.traces[stamp], verifier.traces[agent.namespace][stamp], 'trace.')
                if found is None and agent.command_topic:
                    recorded = commands[agent.namespace].get(stamp)
                    live = verifier.commands[agent.namespace][before[agent.namespace]]
                    found = difference(recorded, live, 'command.')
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
    topics = selected_topics(bag, args)
    remap, overrides = remappings(args.remap), qos_overrides(args.qos_profile_overrides_path)

    def run(stop: threading.Event) -> int:
        if args.verify_agent:
            return verify_agents(bag, float(args.agent_timeout), stop)
        player = Player(bag, topics, remap, overrides)
        executor = SingleThreadedExecutor()
        executor.add_node(player)

        def idle(seconds: float) -> None:
            deadline = time.monotonic() + seconds
            while not stop.is_set() and (left := deadline - time.monotonic()) > 0:
                executor.spin_once(timeout_sec=min(left, 0.05))

        try:
            messages = _played(bag, list(player.publishers_), args)
            clock_topics = frozenset(args.clock_topics or ())
            playback = Playback(messages, float(args.rate), bool(args.start_paused), clock_topics)
            player.playback = playback
            span = (messages[-1].log_time - messages[0].log_time) / 1e9 if messages else 0.0
            player.get_logger().info(
                f'Playing {bag.path}: {len(messages)} messages on {len(player.publishers_)} topics, '
                f'{span:.3f} s of the bag at rate {args.rate:g}' + (' (paused)' if args.start_paused else '')
            )
            idle(max(0.0, float(args.delay)))
            play(player, playback, args, stop, idle)
            idle(0.2)  # let reliable subscribers take the last messages before the publishers go
            return 0
        finally:
            executor.remove_node(player)
            player.destroy_node()

    return node_main(PROG, '', ['bag'], run, ())  # a BagError reaches the bag command: one line, status 1
