"""``ros2 run ebts_ga report``: a tiny campaign's figures and tables, made from its bags alone."""

from __future__ import annotations

import re
import shutil
import statistics

import numpy as np
from matplotlib import image
from scipy.stats import PermutationMethod, mannwhitneyu

from conftest import run_cmd
from support.errors import one_error_line
from support.processes import wait_for
from support.runs import read_bag, run_budget

SEEDS = (1, 2)
GENERATIONS = 3
DIAGONAL = 'collective, 2 robots, start_spots [1, 4]'  # the label of the runs with that variant


def report(campaign, *args):
    return run_cmd(['ros2', 'run', 'ebts_ga', 'report', str(campaign), *map(str, args)], timeout=300)


def test_a_report_from_the_bags_alone_shows_what_the_bags_hold(procs, tmp_path):
    campaign = tmp_path / 'campaign'
    plan = ['--conditions', 'collective:2', 'collective:4', 'collective:2@diagonal', '--seeds', '1-2']
    plan += ['--generations', GENERATIONS, '--variant', 'diagonal={"start_spots": [1, 4]}']
    argv = ['ros2', 'run', 'ebts_ga', 'experiment', str(campaign), *map(str, plan), '--set', 'population=4']
    # one worker: the campaign only makes the bags the report reads (test_campaign runs campaigns over two)
    proc = procs.start([*argv, '--workers', '1', '--no-progress'], 'experiment')
    wait_for(lambda: proc.poll() is not None, 6 * run_budget(GENERATIONS, agents=4, population=4), what='the campaign')
    assert proc.returncode == 0, procs.output(proc)[-2000:]
    runs = campaign / 'runs'
    finals = {}
    for run_dir in runs.iterdir():
        for f in run_dir.iterdir():  # keep the bag only: the report must not need anything else
            if f.suffix != '.mcap' and f.name != 'metadata.yaml':
                shutil.rmtree(f) if f.is_dir() else f.unlink()
        stats = read_bag(run_dir)['/ebts/generation_stats']  # rosbags, not our reader
        finals[run_dir.name] = stats[-1].best
    junk = runs / 'collective-2a-s9'  # a run directory whose bag is not a bag: named, left out
    junk.mkdir()
    (junk / 'metadata.yaml').write_text('rosbag2_bagfile_information: [')
    (junk / 'collective-2a-s9_0.mcap').write_bytes(b'not an mcap file')

    out = tmp_path / 'report'
    stale = out / 'strips' / 'collective-2a' / 'g99_i9_episode0.png'  # an earlier report's picture
    stale.parent.mkdir(parents=True)
    stale.write_bytes(b'')
    result = report(campaign, '--output-dir', out)
    assert result.returncode == 0, result.stderr
    assert 'Traceback' not in result.stderr
    (warning,) = [line for line in result.stderr.splitlines() if line.startswith('report: warning:')]
    assert 'collective-2a-s9' in warning and warning.endswith('left out')
    text = (out / 'report.md').read_text()
    plan = 'seeds 1, 2; generations 3; shared parameters population=4; variant diagonal = {"start_spots": [1, 4]}.'
    assert f'{plan} This report covers the 6 finished runs of the 6 planned.' in text

    for name, label in (('2a', 'collective, 2 robots'), ('4a', 'collective, 4 robots'), ('2a-diagonal', DIAGONAL)):
        values = [finals[f'collective-{name}-s{s}'] for s in SEEDS]
        row = (
            f'| {label} | 2 | {GENERATIONS} | {statistics.fmean(values):,.1f} '
            f'| {statistics.stdev(values):,.1f} | {min(values):,.1f} | {max(values):,.1f} |'
        )
        assert row in text, text
    two = statistics.fmean(finals[f'collective-2a-s{s}'] for s in SEEDS)
    four = statistics.fmean(finals[f'collective-4a-s{s}'] for s in SEEDS)
    pair = f'| {two:,.1f} | {four:,.1f} | {100 * (four - two) / two:+,.1f} % |'
    tested = mannwhitneyu(
        [finals[f'collective-2a-s{s}'] for s in SEEDS],
        [finals[f'collective-4a-s{s}'] for s in SEEDS],
        method=PermutationMethod(n_resamples=np.inf),
    )
    assert f'| collective, 2 robots | collective, 4 robots {pair} {tested.statistic:g}, {tested.pvalue:,.4f} |' in text
    verdicts = re.findall(r'^\| .+ \| .+ \| (matches|differs|not measured) \|$', text, flags=re.MULTILINE)
    assert len(verdicts) >= 10 and f'{verdicts.count("matches")} matches, {verdicts.count("differs")} differs' in text
    diagonal = statistics.fmean(finals[f'collective-2a-diagonal-s{s}'] for s in SEEDS)
    pair = f'| {diagonal:,.1f} | {four:,.1f} | {100 * (four - diagonal) / diagonal:+,.1f} % |'
    assert f'| {DIAGONAL} | collective, 4 robots {pair}' in text  # start spots fit one agent count: paired
    assert '| collective, 2 robots | 12 | ' in text and '| 2^128 |' in text  # 4 + 2 x 4 trials per run
    readings = {'the defaults': two, '`start_spots` [1, 4] (2 agents)': diagonal}  # two readings of one task
    changes = {reading: 100 * (four - mean) / mean for reading, mean in readings.items()}
    for reading, mean in readings.items():
        beat = 'yes' if mean > four else 'no'
        assert f'| {reading} | 2, 2 | {mean:,.1f} | {four:,.1f} | {changes[reading]:+,.1f} % | {beat} |' in text
    closest = min(changes, key=lambda r: abs(changes[r] + 10))
    assert f"Closest to the paper's about -10.0 %: {closest} ({changes[closest]:+,.1f} %)." in text

    contact = []  # the best table of each seed, as its episodes recorded its behaviour (rosbags)
    for seed in SEEDS:
        individuals = read_bag(runs / f'collective-4a-s{seed}')['/ebts/individuals']
        best = max(individuals, key=lambda i: (i.fitness, -i.generation, -i.index))
        contact += [e.robot_contact_frames for e in best.episodes]
    shown = sum(c > 0 for c in contact)
    assert f'| collective, 4 robots | {len(contact)} | {shown} | {statistics.fmean(contact):,.1f} |' in text
    assert '### collective: `robot_contact`' in text and '- these runs: collective, 2 robots "block", ' in text

    figure = image.imread(out / 'fitness_collective.png')
    assert figure.shape[0] > 300 and figure.shape[1] > 500
    colours = {tuple(np.round(px[:3], 2)) for px in figure.reshape(-1, figure.shape[-1])[::7]}
    assert len(colours) > 50  # curves, bands, text: not a blank canvas
    for name in ('2a', '4a', '2a-diagonal'):
        strips = sorted((out / 'strips' / f'collective-{name}').glob('*.png'))
        assert [p.name.split('_')[-1] for p in strips] == [f'episode{e}.png' for e in (0, 2, 4, 6)]
        assert all(image.imread(p).std() > 0.01 for p in strips)
        assert not list((out / 'strips' / f'collective-{name}').glob('*_world'))  # replay --no-world
        assert not list((out / 'strips' / f'collective-{name}').glob('*.gif'))  # and --no-gif
    assert text.count('(replayed; identical to the record)') == 3
    assert not stale.exists() and 'g99_i9' not in text

    elsewhere = tmp_path / 'docs' / 'REPRODUCTION.md'  # markdown away from its pictures: links still resolve
    moved = report(campaign, '--output-dir', tmp_path / 'pictures', '--markdown', elsewhere, '--no-strips')
    assert moved.returncode == 0, moved.stderr
    links = re.findall(r'!\[[^]]*\]\(([^)]+)\)', elsewhere.read_text())
    # the defaults' figure, then the diagonal start spots' (2 robots) against the 4 robots'
    assert links == ['../pictures/fitness_collective.png', '../pictures/fitness_collective_1.png']
    assert all((elsewhere.parent / link).is_file() for link in links)


def test_a_report_of_nothing_gives_one_line(tmp_path):
    empty = tmp_path / 'empty'
    (empty / 'runs').mkdir(parents=True)
    result = report(empty)
    assert result.returncode == 1
    assert 'no finished run to report' in one_error_line('report', result)
    missing = report(tmp_path / 'missing')
    assert missing.returncode == 1 and 'is not a directory' in one_error_line('report', missing)
