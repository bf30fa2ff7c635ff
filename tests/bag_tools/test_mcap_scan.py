"""The record-by-record scanner never raises on a damaged file, and what it reads of one is what was written."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

from ebts_ga.recording.mcap_scan import scan_mcap
from support.bags import write_run_bag


class Original(tuple):
    """(file bytes, messages as written) with a short repr: hypothesis prints the arguments of a failing case."""

    def __repr__(self) -> str:
        return f'<MCAP file of {len(self[0])} bytes, {len(self[1])} messages>'


@pytest.fixture(scope='module')
def original(tmp_path_factory) -> Original:
    run_dir, _ = write_run_bag(tmp_path_factory.mktemp('scan'), generations=4, population=3)
    path = next(run_dir.glob('*.mcap'))
    with open(path, 'rb') as f:
        messages = [(m.log_time, bytes(m.data)) for _, _, m in make_reader(f).iter_messages(log_time_order=False)]
    return Original((path.read_bytes(), messages))


def test_an_intact_file_reads_completely_without_defects(original, tmp_path):
    data, messages = original
    path = tmp_path / 'x.mcap'
    path.write_bytes(data)
    scan = scan_mcap(path)
    assert scan.defects == [] and scan.complete and scan.has_summary and scan.lossless
    assert [(m.log_time, m.data) for m in scan.messages] == messages


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_cut_or_flipped_file_gives_defects_and_only_true_messages(original, tmp_path, data):
    content, messages = original
    damaged = bytearray(content)
    if data.draw(st.booleans(), label='cut'):
        del damaged[data.draw(st.integers(0, len(content) - 1), label='cut at') :]
    else:
        for _ in range(data.draw(st.integers(1, 4), label='flips')):
            damaged[data.draw(st.integers(0, len(content) - 1), label='at')] ^= data.draw(st.integers(1, 255))
    assume(bytes(damaged) != content)  # two flips of one byte can cancel
    path = tmp_path / 'damaged.mcap'
    path.write_bytes(bytes(damaged))
    scan = scan_mcap(path)  # never raises
    assert scan.defects, 'a damaged file passed as intact'
    truth = set(messages)
    read = [(m.log_time, m.data) for m in scan.messages]
    assert set(read) <= truth and len(read) <= len(messages)  # chunks are CRC-checked: nothing altered is read
