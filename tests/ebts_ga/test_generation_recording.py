"""Recording a generation without ROS: its messages in the order a resume reads, in steps, the checkpoint last."""

from __future__ import annotations

import json

import numpy as np

from ebts_ga.ros import topic_names
from ebts_ga.run.answer_intake import Evaluated
from ebts_ga.run.config import resolve_run_config
from ebts_ga.run.evolution import Evolution
from ebts_ga.run.generation_recording import RECORD_STEP_INDIVIDUALS, GenerationRecorder
from ebts_ga.run.store import RunStore
from ebts_msgs.msg import EpisodeResult

POPULATION = 12


def completed_generation(evolution: Evolution):
    plan = evolution.start_batch()
    assert plan is not None and evolution.batch is not None
    done = None
    for index in range(POPULATION):
        episodes = [EpisodeResult(episode=e, e1=float(index), row_usage=[1] * 32) for e in range(8)]
        evaluated = Evaluated(evolution.next_generation, index, evolution.batch[index], episodes, 'w1')
        done = evolution.report(index, 8.0 * index, [8] * 32, evaluated) or done
    assert done is not None
    return done


def test_a_generation_is_recorded_in_steps_individuals_then_statistics_and_table_then_flush_then_checkpoint(tmp_path):
    config = resolve_run_config(task='collective', agents=2, generations=3, population=POPULATION, seed=2)
    store = RunStore.create(tmp_path, config)
    evolution = Evolution(store)
    log: list[tuple[str, object]] = []
    signed = []

    def sign(msg):
        signed.append(msg)
        return msg

    recorder = GenerationRecorder(
        config, evolution, lambda topic, msg: log.append((topic, msg)), lambda: log.append(('flush', None)), sign=sign
    )
    assert not recorder.waiting and not recorder.may_record(0)
    done = completed_generation(evolution)
    recorder.add([done])
    assert recorder.may_record(1) and not recorder.may_record(2)  # two workers simulating: it waits
    steps = []
    checkpointed = []  # after each step, whether the checkpoint holds the generation
    checkpoint = store.directory / 'checkpoint.json'
    while recorder.waiting:
        recorder.step()
        steps.append([topic for topic, _ in log[sum(map(len, steps)) :]])
        checkpointed.append(checkpoint.exists() and json.loads(checkpoint.read_text())['ga']['generation'] == 0)
    individuals = [msg for topic, msg in log if topic == topic_names.INDIVIDUALS]
    assert [m.index for m in individuals] == list(range(POPULATION))
    assert [len(s) for s in steps[:2]] == [RECORD_STEP_INDIVIDUALS] * 2  # each step a few messages at most
    assert steps[2] == [topic_names.INDIVIDUALS] * 2 + [topic_names.GENERATION_STATS, topic_names.BEST_TABLE]
    assert steps[3:] == [['flush'], []]  # the flush, then the checkpoint
    table = log[-2][1]
    assert signed == [table] and table.fitness == done.best_fitness == 8.0 * (POPULATION - 1)
    assert np.array_equal(np.asarray(table.genome), done.best) and table.generation == 0
    assert checkpointed == [False] * (len(steps) - 1) + [True]  # saved last, after the flush
