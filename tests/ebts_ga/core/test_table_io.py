"""Table files: round trip, CSV/Markdown, and one clear error per malformed case."""

import json
import subprocess

import numpy as np
import pytest

from ebts_ga.core import COLLECTIVE, HAND, BehaviorTable, TableFileError, TableRecord, load_table, save_table
from ebts_ga.core.table_io import to_csv, to_markdown


def make_record(spec=COLLECTIVE, seed=0):
    genome = np.random.default_rng(seed).integers(0, 2, spec.genome_length)
    return TableRecord(
        BehaviorTable(spec, genome),
        123.5,
        {'run_id': 'r1', 'generation': 7, 'seed': 3, 'ebts_version': '0.1.0'},
        np.arange(spec.rows),
    )


@pytest.mark.parametrize('spec', [COLLECTIVE, HAND])
def test_json_round_trip(tmp_path, spec):
    record = make_record(spec)
    path = save_table(tmp_path / 't.json', record)
    doc = json.loads(path.read_text())
    assert doc['task'] == spec.task and doc['sensors'] == list(spec.sensors.names)
    assert doc['actuators'] == list(spec.actuators.names) and len(doc['genome']) == spec.genome_length
    assert doc['provenance']['run_id'] == 'r1' and doc['fitness'] == 123.5
    back = load_table(path, expect=spec)
    assert back.table == record.table and back.fitness == 123.5
    assert back.provenance == record.provenance and np.array_equal(back.row_usage, record.row_usage)


def test_csv_and_markdown_list_every_row():
    record = make_record()
    csv = to_csv(record).splitlines()
    assert csv[0].startswith('row,ir_front,ir_left,ir_right,photo_left,photo_right,left_wheel_b1')
    assert len(csv) == 1 + 32
    row5 = csv[1 + 5].split(',')
    assert row5[1:6] == ['0', '0', '1', '0', '1']
    assert row5[6:10] == [str(b) for b in record.table.rows[5]]
    md = to_markdown(record, {'left_wheel': {'fast': 'ir_front'}})
    assert '`left_wheel = fast` when `ir_front`' in md
    assert md.count('\n| ') == 1 + 32


def valid_doc():
    return make_record().to_dict()


def mutate(**changes):
    doc = valid_doc()
    for key, value in changes.items():
        if value is KeyError:
            del doc[key]
        else:
            doc[key] = value
    return json.dumps(doc)


MALFORMED = {
    'not json': ('hello', 'not valid JSON'),
    'truncated': (json.dumps(valid_doc())[:200], 'truncated?'),
    'empty': ('', 'empty file'),
    'array': ('[1, 2]', 'JSON object'),
    'missing genome': (mutate(genome=KeyError), 'missing genome'),
    'short genome': (mutate(genome='01' * 10), 'genome has 20 bits'),
    'non-binary': (mutate(genome='2' + '0' * 127), "genome character 0 is '2'"),
    'genome not a string': (mutate(genome=[0] * 128), 'must be a string'),
    'sensors not names': (mutate(sensors=[1, 2]), '"sensors" must be a non-empty list'),
    'sensors mismatch fields': (mutate(sensors=['a', 'b', 'c', 'd', 'e']), 'do not match'),
    'bad fitness': (mutate(fitness='high'), '"fitness" must be a number'),
    'wrong format': (mutate(format='other'), "format is 'other'"),
    'bad usage': (mutate(row_usage=[1, 2]), '"row_usage" must list 32'),
}


@pytest.mark.parametrize('case', sorted(MALFORMED))
def test_malformed_files_raise_one_clear_error(tmp_path, case):
    text, expected = MALFORMED[case]
    path = tmp_path / 'bad.json'
    path.write_text(text)
    with pytest.raises(TableFileError) as info:
        load_table(path)
    assert str(path) in str(info.value) and expected in str(info.value)


def test_mismatched_spec_is_named(tmp_path):
    path = save_table(tmp_path / 'c.json', make_record(COLLECTIVE))
    with pytest.raises(TableFileError, match="table is for task 'collective'.*expected task 'hand'"):
        load_table(path, expect=HAND)


def test_missing_file_is_a_table_error(tmp_path):
    with pytest.raises(TableFileError, match='cannot read'):
        load_table(tmp_path / 'nope.json')


@pytest.mark.parametrize('case', ['truncated', 'non-binary', 'missing genome'])
def test_cli_reports_one_line_and_fails_without_traceback(tmp_path, case):
    path = tmp_path / 'bad.json'
    path.write_text(MALFORMED[case][0])
    result = subprocess.run(
        ['ros2', 'run', 'ebts_ga', 'table', 'check', str(path)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('table: error: ') and 'Traceback' not in result.stderr


def test_cli_checks_task_and_prints_rules(tmp_path):
    path = save_table(tmp_path / 'c.json', make_record(COLLECTIVE))
    ok = subprocess.run(
        ['ros2', 'run', 'ebts_ga', 'table', 'check', str(path), '--task', 'collective'],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert ok.returncode == 0 and 'ok (collective' in ok.stdout
    wrong = subprocess.run(
        ['ros2', 'run', 'ebts_ga', 'table', 'check', str(path), '--task', 'hand'],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert wrong.returncode == 1 and "expected task 'hand'" in wrong.stderr
    rules = subprocess.run(
        ['ros2', 'run', 'ebts_ga', 'table', 'rules', str(path)], capture_output=True, text=True, timeout=60
    )
    assert rules.returncode == 0 and 'left_wheel = ' in rules.stdout
