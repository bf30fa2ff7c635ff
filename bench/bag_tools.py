#!/usr/bin/env python3
"""Benchmark: ``bag info``, ``bag check`` and ``bag export`` on a paper-scale run bag.

The bag is synthesised with EBTS's real writer and message converters
(ebts_ga.tools.synthetic_run): a collective run with 4 agents, 2,000 generations of
10 individuals (made-up fitness values: running the evolution would take
about 14 minutes and adds nothing to what is measured). Each round times, in
one process, the work of each verb from opening the bag to its output:
``info`` (scan + summary), ``check`` (scan + decoding every message +
metadata comparison) and ``export`` to CSV (rows per second) of
``/ebts/individuals`` (the heaviest rows: genome, 8 episodes, row usage) and
of ``/ebts/generation_stats``; the ``bag info`` command line (process start
included) is timed too. For scale on a shared machine, each round also
times rosbags reading and deserializing the same individuals (no output):
``export_vs_rosbags_decode`` is the median ratio of the two rates.
Every round is printed; the medians are reported.

Usage: bench/bag_tools.py [--rounds 3] [--generations 2000]
The last line is one JSON object with info_s, check_s, export_rows_per_s
(individuals), export_stats_rows_per_s, info_cli_s and bag_mb (medians); a copy goes to bench/results/bag_tools.json.
Targets: info under 1 s, check under 5 s, export at least 20,000 rows/s.
"""

from __future__ import annotations

import argparse
import io
import statistics
import tempfile
import time
from pathlib import Path

from rosbags.highlevel import AnyReader

from bench_results import write_result
from ebts_ga.bag_tools.check import check_bag
from ebts_ga.bag_tools.export import export
from ebts_ga.bag_tools.info import summarize
from ebts_ga.bag_tools.selection import Selection
from ebts_ga.child_processes import run_child
from ebts_ga.recording.bag_files import open_bag
from ebts_ga.tools.synthetic_run import write_run_bag


def rosbags_decode(run_dir: Path, topic: str) -> int:
    """The independent reader's rate, for scale: rosbags reads and deserializes every message of ``topic``."""
    count = 0
    with AnyReader([run_dir]) as reader:
        chosen = [c for c in reader.connections if c.topic == topic]
        for connection, _, raw in reader.messages(connections=chosen):
            reader.deserialize(raw, connection.msgtype)
            count += 1
    return count


def timed(work) -> tuple[float, object]:
    start = time.perf_counter()
    out = work()
    return time.perf_counter() - start, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--generations', type=int, default=2000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        t, (run_dir, _) = timed(
            lambda: write_run_bag(Path(tmp), run_id='paper', agents=4, generations=args.generations, population=10)
        )
        size = sum(p.stat().st_size for p in run_dir.glob('*.mcap'))
        print(f'synthesised {args.generations} generations x 10 individuals: {size / 1e6:.2f} MB in {t:.1f} s')
        results: dict[str, list[float]] = {
            'info_s': [],
            'check_s': [],
            'export_rows_per_s': [],
            'export_stats_rows_per_s': [],
            'rosbags_decode_per_s': [],
            'info_cli_s': [],
        }
        ratios: list[float] = []
        for r in range(1, args.rounds + 1):
            info_s, summary = timed(lambda: summarize(open_bag(run_dir)))
            check_s, report = timed(lambda: check_bag(open_bag(run_dir)))
            assert report.problems == [], report.problems  # type: ignore[attr-defined]

            def export_topic(topic: str) -> int:
                bag = open_bag(run_dir)
                return export(Selection((topic,)).messages(bag), 'csv', io.StringIO(), bag.start_ns)

            export_s, count = timed(lambda: export_topic('/ebts/individuals'))
            reference_s, reference_count = timed(lambda: rosbags_decode(run_dir, '/ebts/individuals'))
            stats_s, stats_count = timed(lambda: export_topic('/ebts/generation_stats'))
            cli_s, _ = timed(
                lambda: run_child(['ros2', 'run', 'ebts_ga', 'bag', 'info', str(run_dir)]).check_returncode()
            )
            rate = count / export_s  # type: ignore[operator]
            stats_rate = stats_count / stats_s  # type: ignore[operator]
            reference = reference_count / reference_s  # type: ignore[operator]
            for key, value in zip(results, (info_s, check_s, rate, stats_rate, reference, cli_s), strict=True):
                results[key].append(value)
            print(
                f'round {r}: info {info_s:.3f} s, check {check_s:.3f} s, export individuals {count} rows in '
                f'{export_s:.3f} s ({rate:,.0f} rows/s), generation stats {stats_count} rows in {stats_s:.3f} s '
                f'({stats_rate:,.0f} rows/s); rosbags decodes the individuals at {reference:,.0f}/s '
                f'(export / rosbags {rate / reference:.2f}); bag info command {cli_s:.3f} s'
            )
            ratios.append(rate / reference)
        assert summary['run']['generations_recorded'] == args.generations  # type: ignore[index]
    result = {k: round(statistics.median(v), 4) for k, v in results.items()}
    result['export_vs_rosbags_decode'] = round(statistics.median(ratios), 3)
    result['bag_mb'] = round(size / 1e6, 3)
    write_result('bag_tools', result)


if __name__ == '__main__':
    main()
