"""Deploying a behavior table: one world and one agent process per robot or fingertip, recorded and checked.

``deploy`` starts ``ebts_sim world`` and ``ebts_ga agent`` processes (each
dies with this one, whatever kills it), records every topic of the
deployment to a rosbag2 bag (metadata.yaml + MCAP, like a run's record), and
checks it against the evaluator: per frame, every agent's sensor bits (from
its trace) and every pose, and per episode E1 and E2, must equal what the
in-process evaluator computes for the same table (ebts_sim.live_arena). In
lockstep they are identical; the first difference is named.
"""

from __future__ import annotations

import json
import subprocess
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ebts_ga.child_processes import ExecutableNotFoundError, installed_executable, start_child, stop_children
from ebts_ga.core import BehaviorTable, TableRecord, get_task, load_table, save_table
from ebts_ga.core.tasks import BEHAVIOURS, Behaviour, CollectiveParams, TaskParams
from ebts_ga.recording.bag_files import BagError, UndecodableError, open_bag
from ebts_ga.recording.bag_writer import BagWriter
from ebts_ga.recording.cdr import CdrError
from ebts_ga.ros import interfaces as ifc
from ebts_ga.ros.convert import bits_from_msg, yaw_quaternion
from ebts_ga.ros.node_main import frame_executor
from ebts_ga.ros.sensor_codec import agent_namespace, codec_for
from ebts_ga.run.config import RunConfig
from ebts_msgs.msg import WorldEpisode

from .live_arena import LiveArena, SensedFrame
from .nodes.deploy_recorder import Recorded, Recorder
from .replay import ReplayError, recorded_model


class DeploymentError(RuntimeError):
    """A deployment cannot start or did not complete; the message says why."""


@dataclass(frozen=True)
class Target:
    """What to deploy: a table, its task and agents, and the task's parameters."""

    record: TableRecord
    agents: int
    params: TaskParams
    source: Path

    @property
    def task(self) -> str:
        """The task's name."""
        return self.record.spec.task


def resolve_target(path: str | Path, agents: int | None = None) -> Target:
    """A table file, a run directory (its best table, agents and task parameters), or a bag of a run.

    A bag (a directory without run.json, ``bag filter``'s output for one, or an .mcap file)
    gives the last best table it records, under the run's RunInfo.
    """
    path = Path(path)
    if path.suffix == '.mcap' or (path.is_dir() and not (path / 'run.json').exists()):
        return _target_of_bag(path, agents)
    if path.is_dir():
        try:
            config = RunConfig.from_dict(json.loads((path / 'run.json').read_text()))
        except (OSError, ValueError) as exc:
            raise DeploymentError(f'{path} is not a run directory: {exc}') from None
        record = load_table(path / 'best_table.json', expect=config.spec)
        params = config.params()
        mismatch = params.reading_mismatch(record.readings)
        if mismatch:
            raise DeploymentError(f'{path}: best_table.json was evolved under other readings than run.json: {mismatch}')
        return Target(record, agents or config.agents, params, path)
    record = load_table(path)
    task = get_task(record.spec.task)
    count = agents or int(record.provenance.get('agents', 2))
    # the table's own readings: a deployment reproduces the model it was evolved under
    return Target(
        record, count, task.checked_params(count, task.params_type.readings_from_record(record.readings)), path
    )


def _target_of_bag(path: Path, agents: int | None) -> Target:
    try:
        bag = open_bag(path)
        task_name, run_agents, params = recorded_model(bag, path)
        last = deque(bag.topic_messages(ifc.BEST_TABLE.name), maxlen=1)  # only the last one is decoded
        if not last:
            raise DeploymentError(f'{path} records no {ifc.BEST_TABLE.name}: no table to deploy')
        best = last[0].schema.decoder(last[0].data)
    except (BagError, ReplayError, CdrError, UndecodableError) as exc:
        raise DeploymentError(f'{path}: {exc}') from None
    try:
        readings = json.loads(best['readings_json']) if best['readings_json'] else None
        table = BehaviorTable(get_task(task_name).spec, bits_from_msg(best['genome']))
    except ValueError as exc:
        raise DeploymentError(f'{path}: its last {ifc.BEST_TABLE.name} is not a table of the run: {exc}') from None
    mismatch = params.reading_mismatch(readings)
    if mismatch:
        raise DeploymentError(f'{path}: its best table was evolved under other readings than its RunInfo: {mismatch}')
    provenance = {'run_id': best['run_id'], 'seed': int(best['seed']), 'generation': int(best['generation'])}
    record = TableRecord(table, float(best['fitness']), {**provenance, 'agents': run_agents}, None, readings)
    return Target(record, agents or run_agents, params, path)


def executable(package: str, name: str) -> str:
    """An installed executable, found as ``ros2 run`` finds it."""
    try:
        return installed_executable(package, name)
    except ExecutableNotFoundError as exc:
        raise DeploymentError(str(exc)) from None


@dataclass
class Reference:
    """What the evaluator computes for one episode, frame by frame."""

    episode: int
    frames: list[SensedFrame]
    e1: float
    e2: float
    behaviour: Behaviour = Behaviour()


def reference_run(target: Target, episodes: list[int]) -> list[Reference]:
    """The in-process evaluation of the table, episode by episode, with every frame's sensing and poses."""
    arena = LiveArena(target.task, target.agents, target.params.to_dict())
    table: BehaviorTable = target.record.table
    out = []
    try:
        for e in episodes:
            arena.reset(e)
            frames = []
            while not arena.done:
                sensed = arena.sense()
                frames.append(sensed)
                arena.step(arena.table_commands(table.lookup(sensed.bits)))
            outcome = arena.outcome()
            out.append(Reference(e, frames, outcome.e1, outcome.e2, outcome.behaviour))
    finally:
        arena.close()
    return out


def first_difference(target: Target, names: list[str], reference: list[Reference], kept: Recorded) -> str | None:
    """The first frame, agent and bit (or pose, or score) where the deployment differs from the evaluator."""
    spec = target.record.spec
    s = float(target.params.metres_per_px)
    per_episode = len(reference[0].frames) if reference else 0
    for i, ref in enumerate(reference):
        for f, sensed in enumerate(ref.frames, start=1):
            g = i * per_episode + f
            where = f'episode {ref.episode} frame {f}'
            for j, name in enumerate(names):
                step = kept.traces.get((name, g))
                if step is None:
                    return f'{where}: no trace of {name}'
                bits = list(step.sensor_bits)
                want = [int(b) for b in sensed.bits[j]]
                if bits != want:
                    k = next(k for k in range(len(want)) if bits[k] != want[k])
                    return (
                        f'{where}: {name} sensor bit {spec.sensors.names[k]} is {bits[k]}, '
                        f'the evaluator\'s is {want[k]}'
                    )
                odom = kept.poses.get((name, g))
                if isinstance(target.params, CollectiveParams):
                    (x, y), yaw = sensed.state['robots'][j], float(sensed.state['heading'][j])
                else:
                    (x, y), yaw = sensed.state['tips'][j], float(sensed.state['distal'][j])
                if odom is None:
                    return f'{where}: no pose of {name}'
                p, q = odom.pose.pose.position, odom.pose.pose.orientation
                if (p.x, p.y) != (x * s, y * s) or (q.x, q.y, q.z, q.w) != yaw_quaternion(yaw):
                    return f'{where}: {name} is at ({p.x!r}, {p.y!r}), the evaluator has ({x * s!r}, {y * s!r})'
            obj = kept.poses.get(('object', g))
            ox, oy = sensed.state['object']
            if obj is None or (obj.pose.pose.position.x, obj.pose.pose.position.y) != (ox * s, oy * s):
                return f'{where}: the object\'s pose differs from the evaluator\'s'
        if i >= len(kept.episodes):
            return f'episode {ref.episode}: the world reported no result'
        got = kept.episodes[i]
        if (got.result.e1, got.result.e2) != (ref.e1, ref.e2):
            return (
                f'episode {ref.episode}: E1 {got.result.e1!r} E2 {got.result.e2!r}, the evaluator\'s '
                f'E1 {ref.e1!r} E2 {ref.e2!r}'
            )
        for name in BEHAVIOURS:
            if getattr(got.result, name) != getattr(ref.behaviour, name):
                return (
                    f'episode {ref.episode}: {name} {getattr(got.result, name)}, '
                    f"the evaluator's {getattr(ref.behaviour, name)}"
                )
        if got.stale_frames:
            return f'episode {ref.episode}: {got.stale_frames} stale frames'
    return None


@dataclass
class DeploymentResult:
    """What a deployment did."""

    bag_dir: Path
    episodes: list[WorldEpisode]
    reference: list[Reference]
    difference: str | None
    frames: int


def deploy(
    target: Target,
    episodes: list[int],
    mode: str,
    output_dir: Path,
    rate: float = 10.0,
    progress: Callable[[int], None] | None = None,
    timeout: float = 600.0,
    stop: threading.Event | None = None,
) -> DeploymentResult:
    """Run the deployment to its end (the world's last frame) and check it."""
    task = target.task
    output_dir.mkdir(parents=True, exist_ok=True)
    params = target.params
    names = [agent_namespace(params, i) for i in range(target.agents)]
    codecs = [codec_for(params, i) for i in range(target.agents)]
    table_path = save_table(output_dir / 'table.json', target.record)
    bag = BagWriter(output_dir, 'deployment', custom_data={'ebts_deployment': task})
    recorder = Recorder(bag, names, codecs, float(params.frame_seconds))
    executor = frame_executor()
    executor.add_node(recorder)
    task_params = json.dumps(params.to_dict())
    common = ['-p', f'task_params:={json.dumps(task_params)}', '-p', 'use_sim_time:=true']
    procs: list[tuple[str, subprocess.Popen[bytes]]] = []
    try:
        for i, name in enumerate(names):
            argv = [
                executable('ebts_ga', 'agent'),
                '--ros-args',
                '-r',
                f'__ns:={name}',
                '-p',
                f'table:={table_path}',
                *common,
            ]
            if task == 'hand':
                argv += ['-p', f'finger:={i + 1}']
            if mode == 'realtime':
                argv += ['-p', 'sensor_qos:=sensor_data']
            procs.append((name, start_child(argv, output_dir / f'agent_{name.strip("/")}.log')))
        world_argv = [
            executable('ebts_sim', 'world'),
            '--ros-args',
            '-p',
            f'task:={task}',
            '-p',
            f'agents:={target.agents}',
            '-p',
            f"episodes:='{','.join(map(str, episodes))}'",  # quoted: YAML would read '3' as an integer
            '-p',
            f'mode:={mode}',
            '-p',
            f'rate:={rate}',
            '-p',
            'recorders:=1',
            '-p',
            'start_paused:=true',  # the recorder resumes it once it hears every topic
            *common,
        ]
        world = start_child(world_argv, output_dir / 'world.log')
        procs.append(('world', world))
        deadline = time.monotonic() + timeout
        seen = 0
        while world.poll() is None:
            if stop is not None and stop.is_set():
                raise DeploymentError('interrupted')
            executor.spin_once(timeout_sec=0.05)
            recorder.start_when_heard()
            if progress is not None and recorder.kept.frames != seen:
                progress(recorder.kept.frames - seen)
                seen = recorder.kept.frames
            for name, proc in procs[:-1]:
                if proc.poll() is not None:
                    raise DeploymentError(
                        f'agent {name} exited with status {proc.returncode} '
                        f'(see {output_dir}/agent_{name.strip("/")}.log)'
                    )
            if time.monotonic() > deadline:
                raise DeploymentError(f'the deployment did not finish in {timeout:.0f} s')
        if world.returncode != 0:
            raise DeploymentError(f'the world exited with status {world.returncode} (see {output_dir}/world.log)')
        recorder.drain(executor, len(episodes))
    finally:
        stop_children(proc for _, proc in procs)
        executor.remove_node(recorder)
        recorder.destroy_node()
        bag.close()
    reference = reference_run(target, episodes)
    difference = first_difference(target, names, reference, recorder.kept)
    return DeploymentResult(output_dir, recorder.kept.episodes, reference, difference, recorder.kept.frames)


def fitness_line(episode: WorldEpisode | None, reference: Reference) -> str:
    """One line per episode: the deployed fitness beside the evaluator's."""
    ref = reference.e1 + reference.e2
    if episode is None:
        return f'episode {reference.episode}: no result from the world; evaluator {ref:.6f}'
    got = episode.result.e1 + episode.result.e2
    same = 'identical' if (episode.result.e1, episode.result.e2) == (reference.e1, reference.e2) else 'DIFFERENT'
    return (
        f'episode {reference.episode}: deployed {got:.6f}, evaluator {ref:.6f} ({same}; '
        f'{episode.stale_frames} stale frames)'
    )


def best_episode(target: Target) -> int:
    """The episode in which the evaluator scores the table highest."""
    from .evaluators import make_evaluator

    evaluator = make_evaluator(target.task, target.agents, target.params.to_dict())
    try:
        episodes = evaluator.evaluate([target.record.table.genome]).evaluations[0].episodes
    finally:
        evaluator.close()
    return max(episodes, key=lambda e: e.fitness).episode


def episode_gifs(target: Target, result: DeploymentResult) -> list[Path]:
    """An animated GIF of each deployed episode (drawn from the poses the check found identical)."""
    from .batch_evaluator import EpisodeTrace
    from .evaluators import make_evaluator
    from .render import render_gif

    evaluator = make_evaluator(target.task, target.agents, target.params.to_dict())
    draw, view = evaluator.picture()
    evaluator.close()
    paths = []
    for ref in result.reference:
        trace = EpisodeTrace(0, ref.episode, [f.state for f in ref.frames])
        paths.append(render_gif(trace, draw, view, result.bag_dir / f'episode{ref.episode}.gif'))
    return paths
