"""Pictures of an evaluation, and the quick local evolution."""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ebts_ga.child_processes import die_with_parent
from ebts_ga.core import COLLECTIVE, BehaviorTable, TableRecord, load_table, save_table
from support.runs import history, reference_history


def test_render_writes_a_strip_and_a_gif_from_a_table(tmp_path):
    genome = np.random.default_rng(3).integers(0, 2, 128)
    table = save_table(tmp_path / 'demo.json', TableRecord(BehaviorTable(COLLECTIVE, genome), None, {}))
    result = subprocess.run(
        ['ros2', 'run', 'ebts_sim', 'render', str(table), '--episode', '2', '--output-dir', str(tmp_path / 'pics')],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    png, gif = tmp_path / 'pics' / 'demo_episode2.png', tmp_path / 'pics' / 'demo_episode2.gif'
    strip = Image.open(png)
    assert strip.width > 6 * strip.height  # a strip of 8 panels
    assert len(strip.convert('RGB').getcolors(maxcolors=1 << 20)) > 20  # something was drawn
    animation = Image.open(gif)
    assert animation.n_frames >= 80


def test_render_from_a_genome_and_bad_input(tmp_path):
    ok = subprocess.run(
        [
            'ros2',
            'run',
            'ebts_sim',
            'render',
            '--task',
            'collective',
            '--genome',
            '1' * 128,
            '--output-dir',
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert ok.returncode == 0 and (tmp_path / 'genome_episode0.png').is_file()
    bad = subprocess.run(
        ['ros2', 'run', 'ebts_sim', 'render', '--task', 'collective', '--genome', '12'],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 1 and bad.stderr.strip().startswith('render: error:')
    assert 'Traceback' not in bad.stderr


SEEDS = (0, 1, 2)


def evolve_cli(task: str, tmp_path, *args: str, timeout: float) -> tuple[Path, subprocess.CompletedProcess]:
    """``ros2 run ebts_sim evolve`` of 30 generations, seed 0: its output directory and the finished process."""
    out = tmp_path / f'{task}0'
    argv = ['ros2', 'run', 'ebts_sim', 'evolve', '--task', task, '--agents', '2', '--generations', '30']
    argv += ['--seed', '0', '--output-dir', str(out), *args]
    return out, subprocess.run(argv, capture_output=True, text=True, timeout=timeout, preexec_fn=die_with_parent)


def beat_the_initial_population(task: str) -> None:
    """Every seed's 30-generation run (the in-process reference) ends above its random initial population."""
    for seed in SEEDS:
        rows = reference_history(seed, 30, task=task)
        assert len(rows) == 30 and rows[-1][1] > rows[0][1], (seed, rows[0], rows[-1])


@pytest.mark.reference(0, 30)
@pytest.mark.reference(1, 30)
@pytest.mark.reference(2, 30)
def test_thirty_generations_beat_the_initial_population(tmp_path):
    out, proc = evolve_cli('collective', tmp_path, timeout=400)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip().splitlines()[-1] == str(out.resolve())
    assert history(out) == reference_history(0, 30)  # the CLI is the core's GA over the evaluator, bit for bit
    beat_the_initial_population('collective')
    final_best = history(out)[-1][1]
    record = load_table(out / 'best_table.json', expect=COLLECTIVE)
    assert record.fitness == pytest.approx(final_best)
    assert record.provenance['seed'] == 0 and record.row_usage is not None
    assert (out / 'fitness.png').stat().st_size > 5000 and (out / 'best_table.md').is_file()
    assert '%|' in proc.stderr  # the progress bar was shown
    doc = json.loads((out / 'best_table.json').read_text())
    assert doc['provenance']['generation'] == 29


def test_render_draws_the_hand_task(tmp_path):
    genome = np.random.default_rng(4).integers(0, 2, 256)
    from ebts_ga.core import HAND

    table = save_table(tmp_path / 'hand.json', TableRecord(BehaviorTable(HAND, genome), None, {}))
    result = subprocess.run(
        ['ros2', 'run', 'ebts_sim', 'render', str(table), '--agents', '4', '--output-dir', str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    strip = Image.open(tmp_path / 'hand_episode0.png')
    assert strip.width > 6 * strip.height and len(strip.convert('RGB').getcolors(maxcolors=1 << 20)) > 20


@pytest.mark.reference(0, 30, task='hand')
@pytest.mark.reference(1, 30, task='hand')
@pytest.mark.reference(2, 30, task='hand')
def test_thirty_hand_generations_beat_the_initial_population(tmp_path):
    from ebts_ga.core import HAND

    out, proc = evolve_cli('hand', tmp_path, '--no-progress', timeout=500)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert history(out) == reference_history(0, 30, task='hand')
    beat_the_initial_population('hand')
    assert load_table(out / 'best_table.json', expect=HAND).provenance['ga']['mutation_rate'] == 0.1
