"""Re-simulating a recorded individual of a run, checked bit for bit against its record.

The run's bag holds everything: RunInfo (task, agents, every task parameter)
and each Individual (genome, fitness, per-episode results, row usage). The
individual is evaluated again in-process; its fitness, each episode's E1, E2,
delivery frame and final distance, and its row usage must equal the
recorded values exactly (the evaluator is deterministic), or the first
difference is named. The chosen episodes are then drawn (PNG strip and GIF)
and recorded as a world bag (the topics a live world publishes: clock,
sensors, odometry, markers, agents' commands and traces, episode results),
so that any individual of any generation can be watched in Foxglove.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ebts_ga.core import BehaviorTable, get_task
from ebts_ga.core.tasks import BEHAVIOURS, TaskParams
from ebts_ga.recording.bag_files import Bag, BagError, UndecodableError, open_bag
from ebts_ga.recording.bag_writer import BagWriter
from ebts_ga.recording.cdr import CdrError
from ebts_ga.ros import interfaces as ifc
from ebts_ga.ros import topic_names
from ebts_ga.ros.convert import agent_step_msg, episode_msgs, time_msg, world_episode_msg
from ebts_ga.ros.recorded_qos import recorded_qos

from .evaluators import make_evaluator
from .live_arena import LiveArena
from .render import render_gif, render_strip
from .world_messages import AgentFrame, frame_messages


class ReplayError(RuntimeError):
    """The run or the individual cannot be replayed; the message says why."""


@dataclass(frozen=True)
class RecordedRun:
    """What the bag says about the run, and its individuals."""

    task: str
    agents: int
    params: TaskParams
    individuals: list[dict[str, Any]]


def _decoded(bag: Bag, topic: str) -> list[dict[str, Any]]:
    out = []
    for m in bag.topic_messages(topic):
        try:
            out.append(m.schema.decoder(m.data))
        except (CdrError, UndecodableError) as exc:
            raise ReplayError(f'a message on {topic} does not decode: {exc}') from None
    return out


def recorded_model(bag: Bag, path: str | Path) -> tuple[str, int, TaskParams]:
    """The run's task, agents and task parameters, from the RunInfo its bag records."""
    infos = _decoded(bag, ifc.RUN_INFO.name)
    if not infos:
        raise ReplayError(f'{path} records no {ifc.RUN_INFO.name}: not the bag of an EBTS run')
    info = infos[0]
    try:
        task = get_task(info['task'])
        params = task.recorded_params(int(info['agents']), json.loads(info['task_params_json'] or '{}'))
    except ValueError as exc:
        raise ReplayError(f'the run cannot be simulated here: {exc}') from None
    return task.name, int(info['agents']), params


def read_run(path: str | Path) -> RecordedRun:
    """The run's task, agents, parameters and individuals, from its bag alone."""
    try:
        bag = open_bag(path)
        task, agents, params = recorded_model(bag, path)
        individuals = _decoded(bag, ifc.INDIVIDUALS.name)
    except BagError as exc:
        raise ReplayError(str(exc)) from None
    return RecordedRun(task, agents, params, individuals)


def choose(run: RecordedRun, generation: int | None, index: int | None) -> dict[str, Any]:
    """The individual (generation, index), or the best one (the first of the highest fitness)."""
    if not run.individuals:
        raise ReplayError('the bag records no individuals')
    if generation is None:
        usable = [i for i in run.individuals if np.isfinite(i['fitness'])]
        if not usable:
            raise ReplayError('no recorded individual has a usable fitness')
        return max(usable, key=lambda i: (i['fitness'], -i['generation'], -i['index']))
    for i in run.individuals:
        if (i['generation'], i['index']) == (generation, index):
            return i
    generations = sorted({i['generation'] for i in run.individuals})
    raise ReplayError(
        f'the bag has no individual {index} of generation {generation} '
        f'(generations {generations[0]}..{generations[-1]} are recorded)'
    )


def _bits(value: float) -> str:
    return struct.pack('<d', value).hex()


def first_difference(recorded: dict[str, Any], fitness: float, episodes: list[Any], usage: list[int]) -> str | None:
    """Where the re-simulation differs from the record (floats compared by their bits), or None."""
    if _bits(recorded['fitness']) != _bits(fitness):
        return f'fitness: recorded {recorded["fitness"]!r}, replayed {fitness!r}'
    if len(recorded['episodes']) != len(episodes):
        return f'episodes: {len(recorded["episodes"])} recorded, {len(episodes)} replayed'
    for rec, got in zip(recorded['episodes'], episodes, strict=True):
        for name in ('episode', 'e1', 'e2', 'delivery_frame', 'final_distance', *BEHAVIOURS):
            if name not in rec:  # a bag recorded before its episodes counted behaviour
                continue
            want, have = rec[name], getattr(got, name) if hasattr(got, name) else getattr(got.behaviour, name)
            same = _bits(want) == _bits(have) if isinstance(want, float) else want == have
            if not same:
                return f'episode {rec["episode"]} {name}: recorded {want!r}, replayed {have!r}'
    if list(recorded['row_usage']) != list(usage):
        row = next(r for r, (a, b) in enumerate(zip(recorded['row_usage'], usage, strict=False)) if a != b)
        return f'row usage of row {row}: recorded {recorded["row_usage"][row]}, replayed {usage[row]}'
    return None


@dataclass
class ReplayResult:
    """What a replay found and wrote."""

    individual: dict[str, Any]
    fitness: float
    difference: str | None
    written: list[Path]


def _world_bag(run: RecordedRun, genome: np.ndarray, episodes: list[int], out: Path) -> tuple[Path, list[Any]]:
    """Record the individual's episodes as a live world publishes them; returns the bag and the outcomes."""
    spec = get_task(run.task).spec
    arena = LiveArena(run.task, run.agents, run.params.to_dict())
    agents = [AgentFrame.of(run.params, i) for i in range(run.agents)]
    table = BehaviorTable(spec, genome)
    bag = BagWriter(out, 'world', custom_data={'ebts_deployment': run.task, 'ebts_replay': 'evaluator'})
    frame_seconds = float(run.params.frame_seconds)
    declared: set[str] = set()
    outcomes = []

    def write(topic: str, msg: Any, stamp_ns: int, qos: Any) -> None:
        if topic not in declared:
            t = type(msg)
            bag.add_topic(topic, f'{t.__module__.split(".")[0]}/msg/{t.__name__}', recorded_qos(qos))
            declared.add(topic)
        bag.write(topic, msg, stamp_ns)

    try:
        frame = 0
        for e in episodes:
            arena.reset(e)
            while not arena.done:
                frame += 1
                stamp = time_msg(frame * frame_seconds)
                stamp_ns = frame * round(frame_seconds * 1e9)
                sensed = arena.sense()
                messages = frame_messages(run.task, run.params, agents, sensed, stamp)
                for topic, msg in messages:
                    write(topic, msg, stamp_ns, ifc.SENSORS)
                by_topic = dict(messages)
                actuators = table.lookup(sensed.bits)
                for agent in agents:
                    # what the agent node would command: from its decoded sensor messages, as it decodes them
                    decoded = agent.codec.decode({t: by_topic[f'{agent.name}/{t}'] for t in agent.codec.inputs})
                    row, bits = table.lookup_one(decoded.bits)
                    command = agent.codec.command(bits, decoded, stamp, agent.frame_id)
                    write(f'{agent.name}/{agent.codec.COMMAND_TOPIC}', command, stamp_ns, ifc.COMMANDS)
                    step = agent_step_msg(stamp, agent.frame_id, agent.name, spec, decoded.bits, row, bits, False)
                    write(f'{agent.name}/trace', step, stamp_ns, ifc.COMMANDS)
                arena.step(arena.table_commands(actuators))
            outcome = arena.outcome()
            outcomes.append(outcome)
            msg = world_episode_msg(time_msg(frame * frame_seconds), run.task, run.agents, outcome, arena.frames, 0, 0)
            write(topic_names.WORLD_EPISODE, msg, frame * round(frame_seconds * 1e9), ifc.LATCHED)
    finally:
        arena.close()
        bag.close()
    return out, outcomes


def replay(
    path: str | Path,
    generation: int | None,
    index: int | None,
    episodes: list[int] | None,
    output_dir: str | Path,
    *,
    gifs: bool = True,
    world: bool = True,
) -> ReplayResult:
    """Re-simulate one recorded individual, compare it with its record, and draw and record its episodes.

    Without ``gifs`` only the strips are drawn; without ``world`` no world bag
    is recorded (and its episodes are not scored a second time).
    """
    run = read_run(path)
    chosen = choose(run, generation, index)
    genome = np.frombuffer(bytes(chosen['bits']), dtype=np.uint8).copy()
    evaluator = make_evaluator(run.task, run.agents, run.params.to_dict())
    try:
        try:
            result = evaluator.evaluate([genome], record=True)
        except ValueError as exc:
            raise ReplayError(f'the recorded genome cannot be evaluated: {exc}') from None
        evaluation = result.evaluations[0]
        replayed = episode_msgs(evaluation.episodes)  # the form a worker answers with (no delivery: -1)
        difference = first_difference(chosen, evaluation.fitness, replayed, result.row_usage[0].tolist())
        if episodes is None:
            episodes = [max(evaluation.episodes, key=lambda o: o.fitness).episode]
        out = Path(output_dir)
        out.mkdir(parents=True, exist_ok=True)
        draw, view = evaluator.picture()
        written = []
        stem = f'g{chosen["generation"]}_i{chosen["index"]}'
        for trace in result.traces:
            if trace.episode not in episodes:
                continue
            outcome = evaluation.episodes[trace.episode]
            title = (
                f'{run.task}, {run.agents} agents, generation {chosen["generation"]} individual {chosen["index"]}, '
                f'episode {trace.episode}: E1 {outcome.e1:.1f}, E2 {outcome.e2:.1f}'
            )
            written.append(render_strip(trace, draw, view, out / f'{stem}_episode{trace.episode}.png', title=title))
            if gifs:
                written.append(render_gif(trace, draw, view, out / f'{stem}_episode{trace.episode}.gif'))
    finally:
        evaluator.close()
    if not world:
        return ReplayResult(chosen, evaluation.fitness, difference, written)
    world_dir = out / f'{stem}_world'
    if world_dir.exists():
        raise ReplayError(f'{world_dir} exists already; choose another --output-dir')
    bag_dir, outcomes = _world_bag(run, genome, episodes, world_dir)
    written.append(bag_dir)
    if difference is None:
        for outcome in outcomes:
            want = evaluation.episodes[outcome.episode]
            if (_bits(outcome.e1), _bits(outcome.e2)) != (_bits(want.e1), _bits(want.e2)):
                difference = f'episode {outcome.episode}: the world bag scores E1 {outcome.e1!r} E2 {outcome.e2!r}'
    return ReplayResult(chosen, evaluation.fitness, difference, written)
