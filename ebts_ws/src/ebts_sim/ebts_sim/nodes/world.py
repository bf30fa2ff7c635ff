"""``ros2 run ebts_sim world``: a live arena of either task, for deployed agent nodes.

It simulates one arena with the evaluator's own physics (ebts_sim.live_arena)
and, for each robot (``/robot<i>``) or fingertip (``/finger<i>``), publishes
the sensor topics an agent reads, encoded by the agents' own codec
(ebts_ga.ros.sensor_codec), and takes the agent's command. It also publishes
``/clock`` (sim time: frame k is at k x frame_seconds), ground-truth
``odom`` per agent and ``/world/object`` (nav_msgs/Odometry in frame
``world``), ``/world/markers`` (visualization_msgs/MarkerArray) and, at the
end of each episode, ``/world/episode`` (ebts_msgs/WorldEpisode).

Lockstep (default): frame k's sensors carry stamp t_k; the world waits for
every agent's command of frame k (a TwistStamped stamped t_k; a fingertip's
Float64MultiArray has no stamp, so the first one after frame k's sensors);
after ``command_timeout`` it reuses the agent's previous command and counts a
stale frame. Realtime: it steps at ``rate`` Hz with the latest commands and
publishes sensors best effort (SensorDataQoS).

Services: ``~/pause``, ``~/resume``, ``~/reset`` (std_srvs/Trigger) and
``~/step`` (ebts_msgs/Step: n frames while paused).
"""

from __future__ import annotations

import functools
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.executors import Executor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from ebts_ga.core import get_task
from ebts_ga.core.tasks import HandParams
from ebts_ga.ros import interfaces as ifc
from ebts_ga.ros import topic_names
from ebts_ga.ros.convert import time_msg, world_episode_msg
from ebts_ga.ros.node_main import frame_executor, node_main, spin_until
from ebts_ga.ros.parameters import declare_and_read, usage_text
from ebts_ga.ros.sensor_codec import Codec, UnusableReadingError
from ebts_ga.run.config import SettingsError, parse_task_params
from ebts_msgs.msg import WorldEpisode
from ebts_msgs.srv import Step

from ..live_arena import LiveArena
from ..world_messages import AgentFrame, frame_messages

PARAMETERS: dict[str, tuple[object, str]] = {
    'task': ('collective', 'task: collective or hand'),
    'agents': (2, 'robots (collective) or fingertips (hand: 2 = one hand, 4 = two hands)'),
    'episode': (0, 'episode: the goal (collective) or the initial object position (hand), 0..7'),
    'episodes': ('', "comma-separated episodes run one after another ('' = episode)"),
    'task_params': ('', "JSON object overriding the task's parameters"),
    'mode': ('lockstep', 'lockstep (wait for every command) or realtime (step at rate)'),
    'rate': (10.0, 'frames per second in realtime mode'),
    'frames': (-1, 'frames to simulate (-1 = each episode once; 0 = until stopped)'),
    'command_timeout': (2.0, 'lockstep: seconds to wait for a command before reusing the previous one'),
    'agent_wait': (30.0, 'lockstep: seconds to wait for every agent to connect before the first frame'),
    'markers': (True, 'publish /world/markers'),
    'start_paused': (False, 'start paused (~/resume or ~/step to go on)'),
    'recorders': (0, 'lockstep: recorders (besides the agents) that must hear every topic before the first frame'),
}


class WorldError(ValueError):
    """The world cannot run with these parameters; the message says why."""


@dataclass
class AgentLink:
    """One agent as the world sees it: who it is, its sensor publishers and the commands it sent."""

    frame: AgentFrame
    sensor_pubs: list[Any]
    command: np.ndarray  # the command in force (task units)
    received: list[Any] = field(default_factory=list)  # commands not yet used
    command_sub: Any = None  # the subscription to its commands

    @property
    def name(self) -> str:
        """Its namespace, e.g. /robot1."""
        return self.frame.name

    @property
    def codec(self) -> Codec:
        """Its sensor and command codec."""
        return self.frame.codec


class World(Node):
    """A live arena: sensors out, commands in, frame by frame."""

    def __init__(self) -> None:
        super().__init__('ebts_world')
        v = declare_and_read(self, PARAMETERS)
        self.values = v
        self.task = get_task(str(v['task']))
        self.mode = str(v['mode'])
        if self.mode not in ('lockstep', 'realtime'):
            raise WorldError(f"mode must be lockstep or realtime, got {self.mode!r}")
        for name in ('rate', 'command_timeout', 'agent_wait'):
            if not float(v[name]) > 0:
                raise WorldError(f'{name} must be > 0, got {v[name]}')
        agents = int(v['agents'])
        try:
            params = self.task.checked_params(agents, parse_task_params(str(v['task_params'])))
        except ValueError as exc:
            raise WorldError(str(exc)) from None
        self.params = params
        self.arena = LiveArena(self.task.name, agents, params.to_dict())
        text = str(v['episodes']).strip()
        try:
            self.episodes = [int(e) for e in text.split(',')] if text else [int(v['episode'])]
        except ValueError:
            raise WorldError(f'episodes must be comma-separated integers, got {text!r}') from None
        for e in self.episodes:
            if not 0 <= e < self.arena.episodes:
                raise WorldError(f'episode must be 0..{self.arena.episodes - 1}, got {e}')
        frames = int(v['frames'])
        self.frame_budget = self.arena.frames * len(self.episodes) if frames < 0 else frames  # 0 = forever
        self.frame_seconds = float(params.frame_seconds)
        sensor_qos = ifc.SENSORS if self.mode == 'lockstep' else ifc.SENSOR_DATA
        self.frame_pubs: dict[str, Any] = {
            topic_names.CLOCK: self.create_publisher(Clock, topic_names.CLOCK, ifc.SENSORS),
            topic_names.WORLD_OBJECT: self.create_publisher(Odometry, topic_names.WORLD_OBJECT, ifc.SENSORS),
            topic_names.WORLD_MARKERS: self.create_publisher(MarkerArray, topic_names.WORLD_MARKERS, ifc.SENSORS),
        }
        self.links = [self._link(i, params, sensor_qos) for i in range(agents)]
        self.pub_episode = self.create_publisher(WorldEpisode, topic_names.WORLD_EPISODE, ifc.LATCHED)
        if isinstance(params, HandParams):
            description = self.create_publisher(String, topic_names.ROBOT_DESCRIPTION, ifc.LATCHED)
            description.publish(String(data=self.arena.evaluator.world.urdf_text()))  # type: ignore[attr-defined]
        self.create_service(Trigger, '~/pause', self._pause)
        self.create_service(Trigger, '~/resume', self._resume)
        self.create_service(Trigger, '~/reset', self._reset)
        self.create_service(Step, '~/step', self._step_frames)
        self.paused = bool(v['start_paused'])
        self.steps_allowed = 0
        self.frames_done = 0  # over all episodes: sim time is frames_done x frame_seconds
        self.first_frame_at: float | None = None  # wall time of the first frame (for the frame rate)
        self.stale = 0
        self.inexact = 0
        self.episode_stale = 0
        self.episode_inexact = 0
        self.episode_index = 0
        self.results: list[WorldEpisode] = []
        self._start_episode()

    def _link(self, i: int, params: Any, sensor_qos: Any) -> AgentLink:
        frame = AgentFrame.of(params, i)
        name, codec = frame.name, frame.codec
        for t, k in codec.inputs.items():
            self.frame_pubs[f'{name}/{t}'] = self.create_publisher(k, f'{name}/{t}', sensor_qos)
        self.frame_pubs[f'{name}/odom'] = self.create_publisher(Odometry, f'{name}/odom', ifc.SENSORS)
        link = AgentLink(frame, [self.frame_pubs[f'{name}/{t}'] for t in codec.inputs], np.zeros(2))
        link.command_sub = self.create_subscription(
            codec.COMMAND_TYPE, f'{name}/{codec.COMMAND_TOPIC}', link.received.append, ifc.COMMANDS
        )
        return link

    # -- services --------------------------------------------------------------------------
    def _pause(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.paused, response.success, response.message = True, True, f'paused at frame {self.frames_done}'
        return response

    def _resume(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.paused, response.success, response.message = False, True, f'resumed at frame {self.frames_done}'
        return response

    def _reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._start_episode()
        response.success, response.message = True, f'episode {self.arena.episode} restarted'
        return response

    def _step_frames(self, request: Step.Request, response: Step.Response) -> Step.Response:
        response.frame = self.frames_done
        if request.frames < 1 or not self.paused:
            response.success = False
            response.message = 'pause the world first' if not self.paused else 'frames must be >= 1'
            return response
        self.steps_allowed += int(request.frames)
        response.success, response.message = True, f'{request.frames} frames to go'
        return response

    # -- frames ------------------------------------------------------------------------------
    def _start_episode(self) -> None:
        self.arena.reset(self.episodes[self.episode_index % len(self.episodes)])
        self.episode_stale = self.episode_inexact = 0
        for link in self.links:
            link.command = np.zeros(2)
            link.received.clear()

    @property
    def finished(self) -> bool:
        """Whether the frame budget is spent."""
        return self.frame_budget > 0 and self.frames_done >= self.frame_budget

    def may_step(self) -> bool:
        """Not paused, or paused with frames requested through ~/step."""
        return not self.paused or self.steps_allowed > 0

    def publish_frame(self) -> Any:
        """Sense, and publish the clock, every agent's sensors, the poses and the markers of the next frame.

        Returns the frame's stamp.
        """
        stamp = time_msg((self.frames_done + 1) * self.frame_seconds)
        if self.first_frame_at is None:
            self.first_frame_at = time.monotonic()
        sensed = self.arena.sense()
        for link in self.links:
            link.received.clear()  # what came before this frame's sensors is not this frame's answer
        frames = [link.frame for link in self.links]
        for topic, msg in frame_messages(
            self.task.name, self.params, frames, sensed, stamp, bool(self.values['markers'])
        ):
            self.frame_pubs[topic].publish(msg)
        return stamp

    def answer(self, link: AgentLink, stamp: Any) -> Any | None:
        """The command of ``link`` for the frame stamped ``stamp``, if it has come."""
        for msg in link.received:
            header = getattr(msg, 'header', None)
            if header is None or (header.stamp.sec, header.stamp.nanosec) == (stamp.sec, stamp.nanosec):
                return msg
        return None

    def answered(self, stamp: Any) -> bool:
        """Whether every agent's command for the frame stamped ``stamp`` has come."""
        return all(self.answer(link, stamp) is not None for link in self.links)

    def apply_commands(self, answers: list[Any | None]) -> None:
        """Decode each agent's command (or keep its previous one) and simulate the frame."""
        stale = False
        for link, msg in zip(self.links, answers, strict=True):
            if msg is None:
                stale = True
                continue
            try:
                command, exact = link.codec.decode_command(msg)
            except UnusableReadingError as exc:
                self.get_logger().warning(f'{link.name}: {exc}; its previous command stays', throttle_duration_sec=5.0)
                stale = True
                continue
            link.command = command
            if not exact:
                self.inexact += 1
                self.episode_inexact += 1
        if stale:
            self.stale += 1
            self.episode_stale += 1
        self.arena.step(np.stack([link.command for link in self.links]))
        self.frames_done += 1
        if self.paused and self.steps_allowed > 0:
            self.steps_allowed -= 1
        if self.arena.done:
            self._end_episode()

    def _end_episode(self) -> None:
        outcome = self.arena.outcome()
        msg = world_episode_msg(
            time_msg(self.frames_done * self.frame_seconds),
            self.task.name,
            len(self.links),
            outcome,
            self.arena.frames,
            self.episode_stale,
            self.episode_inexact,
        )
        self.pub_episode.publish(msg)
        self.results.append(msg)
        self.get_logger().info(
            f'episode {outcome.episode}: E1 {outcome.e1:.3f}, E2 {outcome.e2:.3f}, '
            f'fitness {outcome.fitness:.6f}, {self.episode_stale} stale frames'
        )
        self.episode_index += 1
        if not self.finished:
            self._start_episode()

    # -- waiting for agents --------------------------------------------------------------
    def agents_connected(self) -> bool:
        """Every agent reads its sensors and publishes its command (and every recorder hears them all)."""
        extra = int(self.values['recorders'])
        for link in self.links:
            if any(p.get_subscription_count() < 1 + extra for p in link.sensor_pubs):
                return False
            command = f'{link.name}/{link.codec.COMMAND_TOPIC}'
            # matched, not merely in the graph: a command sent before the match is lost
            if link.command_sub.get_publisher_count() == 0 or self.count_subscribers(command) < 1 + extra:
                return False
            if (
                self.count_subscribers(f'{link.name}/trace') < extra
                or self.frame_pubs[f'{link.name}/odom'].get_subscription_count() < extra
            ):
                return False
        return self.frame_pubs[topic_names.CLOCK].get_subscription_count() >= extra


def run_lockstep(world: World, executor: Executor, stop: threading.Event) -> None:
    """Frame by frame, each waiting for every agent's answer."""
    if not spin_until(executor, world.agents_connected, float(world.values['agent_wait']), stop):
        if stop.is_set():
            return
        world.get_logger().warning('not every agent is connected; starting anyway')
    timeout = float(world.values['command_timeout'])
    while not stop.is_set() and not world.finished:
        if not world.may_step():
            executor.spin_once(timeout_sec=0.05)
            continue
        stamp = world.publish_frame()
        spin_until(executor, functools.partial(world.answered, stamp), timeout, stop)
        world.apply_commands([world.answer(link, stamp) for link in world.links])


def run_realtime(world: World, executor: Executor, stop: threading.Event) -> None:
    """At ``rate`` frames per second, with whatever commands have come."""
    period = 1.0 / float(world.values['rate'])
    world.publish_frame()
    next_frame = time.monotonic() + period
    while not stop.is_set() and not world.finished:
        executor.spin_once(timeout_sec=max(0.0, min(0.01, next_frame - time.monotonic())))
        if time.monotonic() < next_frame:
            continue
        next_frame += period
        if not world.may_step():
            continue
        world.apply_commands([link.received[-1] if link.received else None for link in world.links])
        if not world.finished:
            world.publish_frame()


def _run(stop: threading.Event) -> int:
    node = World()
    executor = frame_executor()
    executor.add_node(node)
    try:
        (run_lockstep if node.mode == 'lockstep' else run_realtime)(node, executor, stop)
        fitness = sum(r.result.e1 + r.result.e2 for r in node.results)
        seconds = time.monotonic() - (node.first_frame_at or time.monotonic())
        node.get_logger().info(
            f'{node.frames_done} frames in {seconds:.3f} s ({node.frames_done / max(seconds, 1e-9):.1f} frames/s)'
        )
        node.get_logger().info(
            f'{node.frames_done} frames, {len(node.results)} episodes, fitness {fitness:.6f}, '
            f'{node.stale} stale frames, {node.inexact} inexact commands'
        )
        for _ in range(20):  # let the last messages leave
            executor.spin_once(timeout_sec=0.01)
        return 0
    finally:
        executor.remove_node(node)
        node.arena.close()
        node.destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run ebts_sim world``."""
    usage = usage_text(
        'ebts_sim world',
        'A live arena of an EBTS task: publishes each agent\'s sensors and '
        'applies its commands, in lockstep or in real time.',
        PARAMETERS,
    )
    return node_main('world', usage, args, _run, (WorldError, SettingsError, ValueError))


if __name__ == '__main__':
    sys.exit(main())
