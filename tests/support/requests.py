"""Evaluation requests and run parameters as a coordinator would publish them, for tests that talk to a worker."""

from __future__ import annotations

import json

from ebts_ga.core.tasks import TASKS
from ebts_msgs.msg import EvaluationRequest, Genome, RunInfo


def request(run_id, request_id, genomes, episodes=()):
    msg = EvaluationRequest()
    msg.run_id = run_id
    msg.worker_id = 'target'
    msg.request_id = request_id
    for i, bits in enumerate(genomes):
        g = Genome()
        g.run_id, g.generation, g.index, g.bits = run_id, 0, i, [int(b) for b in bits]
        g.episodes = list(episodes)
        msg.genomes.append(g)
    return msg


def run_info(run_id, task='collective', genome_length=128, params=None):
    """A run's RunInfo; ``params`` (JSON text) default: every parameter of the task, as a coordinator sends them."""
    if params is None:
        params = json.dumps(TASKS[task].params().to_dict()) if task in TASKS else '{}'
    msg = RunInfo()
    msg.run_id, msg.task, msg.agents, msg.genome_length = run_id, task, 2, genome_length
    msg.task_params_json, msg.ga_params_json = params, '{}'
    return msg
