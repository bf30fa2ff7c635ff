#!/usr/bin/env python3
"""Benchmark tool: where a generation's time goes over ROS.

A real coordinator with local workers runs on its own ROS domain (loopback
only); a probe node on the same domain notes when each request and each
answer passed, and each answer's ``eval_seconds`` (the worker's own time in
the evaluator). Per generation (requests grouped by the generation of their
genomes; generations 0 and 1 left out, start-up):

* period: first request of the generation to the first of the next;
* slowest / fastest simulation: the largest and smallest ``eval_seconds``;
* wait for the slower worker: slowest minus fastest;
* transport: request to answer, less ``eval_seconds`` (median over answers);
* coordinator: last answer of the generation to the first request of the next.

Usage: bench/timeline.py [--task collective] [--agents 2] [--generations 60] [--workers 2] [--population 10]
                         [--skip] [--seed 11]
Skipping is off unless ``--skip``. Prints the medians (ms) and ends with one
JSON line (also bench/results/timeline[_<task>].json).
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import threading
import time
from collections import defaultdict

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from bench_results import write_result
from bench_runs import add_run_options, coordinator_argv
from ebts_ga.child_processes import run_child
from ebts_ga.ros import interfaces as ifc
from ebts_ga.ros.domains import reserved_domain_id
from ebts_msgs.msg import EvaluationRequest, EvaluationResult


class Watcher:
    """A node of its own that keeps (arrival time, message) of every request and answer."""

    def __init__(self, domain: int):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node('ebts_bench_timeline', context=self.context)
        self.requests: list[tuple[float, EvaluationRequest]] = []
        self.results: list[tuple[float, EvaluationResult]] = []
        self.node.create_subscription(
            EvaluationRequest,
            ifc.REQUESTS.name,
            lambda m: self.requests.append((time.monotonic(), m)),
            ifc.REQUESTS.qos,
        )
        self.node.create_subscription(
            EvaluationResult,
            ifc.RESULTS.name,
            lambda m: self.results.append((time.monotonic(), m)),
            ifc.RESULTS.qos,
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self.running and self.context.ok():
            # messages wake it at once; a short timeout would take CPU from the run it measures
            self.executor.spin_once(timeout_sec=0.25)

    def close(self) -> None:
        """Stop spinning and release the node."""
        self.running = False
        self.thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def breakdown(watcher: Watcher) -> dict[str, float]:
    """Medians (ms) over generations 2 on of the period and its parts."""
    sent_at = {m.request_id: t for t, m in watcher.requests}
    by_generation: dict[int, list[tuple[float, float, float]]] = defaultdict(list)  # (sent, answered, eval_s)
    for t, m in watcher.results:
        if m.request_id in sent_at and m.results:
            by_generation[int(m.results[0].generation)].append((sent_at[m.request_id], t, m.eval_seconds))
    generations = sorted(g for g in by_generation if g >= 2 and g + 1 in by_generation)
    parts: dict[str, list[float]] = defaultdict(list)
    for g in generations:
        answers = by_generation[g]
        first_next = min(s for s, _, _ in by_generation[g + 1])
        parts['period'].append(first_next - min(s for s, _, _ in answers))
        parts['slowest simulation'].append(max(e for _, _, e in answers))
        parts['fastest simulation'].append(min(e for _, _, e in answers))
        parts['wait for the slower worker'].append(max(e for _, _, e in answers) - min(e for _, _, e in answers))
        parts['transport'].append(statistics.median(a - s - e for s, a, e in answers))
        parts['coordinator'].append(first_next - max(a for _, a, _ in answers))
    return {k: round(1000 * statistics.median(v), 2) for k, v in parts.items()} | {'generations': len(generations)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_run_options(parser)
    args = parser.parse_args()
    argv = coordinator_argv(args)
    with tempfile.TemporaryDirectory(prefix='ebts-bench-timeline-') as out, reserved_domain_id() as domain:
        argv += ['-p', f'output_dir:={out}']
        watcher = Watcher(domain)
        try:
            done = run_child(argv, env=dict(os.environ, ROS_DOMAIN_ID=str(domain)), timeout=3600)
        finally:
            watcher.close()
    if done.returncode != 0:
        raise SystemExit(f'coordinator failed:\n{done.stderr[-3000:]}')
    result = breakdown(watcher)
    print(
        f'{args.task}, {args.agents} agents, N = {args.population}, {args.workers} workers, '
        f'skipping {"on" if args.skip else "off"}: medians over {result["generations"]} generations (ms)'
    )
    for key, value in result.items():
        if key != 'generations':
            print(f'  {key:28s} {value:8.2f}')
    write_result(f'timeline_{args.task}', result | {'skip': args.skip, 'agents': args.agents, 'workers': args.workers})


if __name__ == '__main__':
    main()
