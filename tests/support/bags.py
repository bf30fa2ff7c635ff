"""Bags made by the tests with EBTS's real writer (ebts_ga.tools.synthetic_run), and rosbags' reading of them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader

from ebts_ga.recording.bag_writer import BagWriter
from ebts_ga.run.config import resolve_run_config
from ebts_ga.tools import synthetic_run


def write_run_bag(output_dir: Path, *, evaluate: bool = False, **options: Any) -> tuple[Path, BagWriter]:
    """A made-up run (see ``synthetic_run.write_run_bag``); with ``evaluate``, scored by the real evaluator."""
    if not evaluate:
        return synthetic_run.write_run_bag(output_dir, **options)
    from ebts_sim.evaluators import make_evaluator

    config = resolve_run_config(task=options.get('task', 'collective'), agents=options.get('agents', 2))
    evaluator = make_evaluator(config.task, config.agents, config.task_params)
    try:
        return synthetic_run.write_run_bag(output_dir, evaluator=evaluator, **options)
    finally:
        evaluator.close()


def rosbags_messages(path: Path) -> list[tuple[str, int, bytes]]:
    """(topic, log time, raw bytes) of every message of a bag, as rosbags, the independent reader, reads them."""
    with AnyReader([path]) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
