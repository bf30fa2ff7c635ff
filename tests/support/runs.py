"""Starting coordinators and workers as real processes, and reading their run directories."""

from __future__ import annotations

import csv
from pathlib import Path

from rosbags.highlevel import AnyReader

from ebts_ga.child_processes import on_core

from .processes import ProcessGroup, wait_for
from .references import reference_history as reference_history  # the reference runs live there
from .references import reference_simulations as reference_simulations

FAST_FAILURE = {'heartbeat_timeout': 1.5}
STARTUP_S = 60.0  # processes start, DDS discovery, workers build their worlds (on a loaded 2-core machine)
SECONDS_PER_AGENT_EVALUATION = 0.1  # about 3x what one evaluation takes here per agent (0.03 s)


def run_budget(generations: int, *, agents: int = 2, population: int = 10) -> float:
    """How long a run of this size may take over ROS on one worker: the bound of every wait for it.

    Generous for a loaded machine, yet a hang shows within a minute or two
    rather than after the many minutes a fixed bound would allow.
    """
    return STARTUP_S + generations * population * agents * SECONDS_PER_AGENT_EVALUATION


def ros_args(params: dict) -> list[str]:
    out = ['--ros-args']
    for key, value in params.items():
        if isinstance(value, bool):
            value = 'true' if value else 'false'
        out += ['-p', f'{key}:={value}']
    return out


def start_coordinator(procs: ProcessGroup, name: str, **params):
    """A coordinator process; returns (process, its run directory)."""
    params = {'progress': False, **FAST_FAILURE, **params}
    proc = procs.start(['ros2', 'run', 'ebts_ga', 'coordinator', *ros_args(params)], name)
    run_dir = Path(params['output_dir']) / params['run_id'] if 'run_id' in params else None
    return proc, run_dir


def start_worker(procs: ProcessGroup, worker_id: str, core: int | None = None, **params):
    """A worker process (on ``core`` only, if given) with these parameters."""
    argv = ['ros2', 'run', 'ebts_sim', 'worker', *ros_args({'worker_id': worker_id, **params})]
    return procs.start(argv, worker_id, **({} if core is None else {'preexec_fn': on_core(core)}))


def wait_done(procs: ProcessGroup, proc, timeout: float) -> str:
    """Wait for a coordinator to exit 0; returns its output."""
    wait_for(lambda: proc.poll() is not None, timeout, what=f'{proc.args[3]} to finish')
    out = procs.output(proc)
    assert proc.returncode == 0, out[-3000:]
    return out


def history(run_dir: Path) -> list[tuple]:
    """history.csv as exact tuples (generation, best, mean, worst, std, evaluations)."""
    with open(run_dir / 'history.csv') as f:
        return [
            (
                int(r['generation']),
                float(r['best']),
                float(r['mean']),
                float(r['worst']),
                float(r['std']),
                int(r['evaluations']),
            )
            for r in csv.DictReader(f)
        ]


def checkpoint_generation(run_dir: Path) -> int:
    import json

    try:
        return int(json.loads((run_dir / 'checkpoint.json').read_text())['ga']['generation'])
    except (OSError, ValueError, KeyError):
        return -1


def simulated_by(individuals: list) -> set[str]:
    """Every worker that simulated an episode of these recorded individuals.

    An individual whose episodes several workers shared names them all, comma-separated (``w1,w2``).
    """
    return {w for i in individuals for w in i.worker_id.split(',')}


def read_bag(run_dir: Path) -> dict[str, list]:
    """Every message of a run's bag, by topic, decoded by rosbags (not by EBTS)."""
    out: dict[str, list] = {}
    with AnyReader([run_dir]) as reader:
        for connection, _, raw in reader.messages():
            out.setdefault(connection.topic, []).append(reader.deserialize(raw, connection.msgtype))
    return out
