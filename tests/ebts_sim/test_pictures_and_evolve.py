"""Pictures of an evaluation, and the quick local evolution."""

import json
import subprocess

import numpy as np
import pytest
from PIL import Image

from ebts_ga.core import COLLECTIVE, BehaviorTable, TableRecord, load_table, save_table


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


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_thirty_generations_beat_the_initial_population(tmp_path, seed):
    out = tmp_path / f'seed{seed}'
    result = subprocess.run(
        [
            'ros2',
            'run',
            'ebts_sim',
            'evolve',
            '--task',
            'collective',
            '--agents',
            '2',
            '--generations',
            '30',
            '--seed',
            str(seed),
            '--output-dir',
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip().splitlines()[-1] == str(out.resolve())
    history = [line.split(',') for line in (out / 'history.csv').read_text().splitlines()[1:]]
    assert len(history) == 30
    initial_best, final_best = float(history[0][1]), float(history[-1][1])
    assert final_best > initial_best
    record = load_table(out / 'best_table.json', expect=COLLECTIVE)
    assert record.fitness == pytest.approx(final_best)
    assert record.provenance['seed'] == seed and record.row_usage is not None
    assert (out / 'fitness.png').stat().st_size > 5000 and (out / 'best_table.md').is_file()
    assert '%|' in result.stderr  # the progress bar was shown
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


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_thirty_hand_generations_beat_the_initial_population(tmp_path, seed):
    out = tmp_path / f'hand{seed}'
    result = subprocess.run(
        [
            'ros2',
            'run',
            'ebts_sim',
            'evolve',
            '--task',
            'hand',
            '--agents',
            '2',
            '--generations',
            '30',
            '--seed',
            str(seed),
            '--output-dir',
            str(out),
            '--no-progress',
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    history = [line.split(',') for line in (out / 'history.csv').read_text().splitlines()[1:]]
    assert len(history) == 30 and float(history[-1][1]) > float(history[0][1])
    from ebts_ga.core import HAND

    assert load_table(out / 'best_table.json', expect=HAND).provenance['ga']['mutation_rate'] == 0.1
