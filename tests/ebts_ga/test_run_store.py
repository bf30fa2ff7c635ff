"""Creating a run directory: it appears with its run.json in it, or not at all, whatever kills the creator."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from ebts_ga.run.config import resolve_run_config
from ebts_ga.run.store import RunStore, RunStoreError

# A creator killed with -9 at the worst moment: the run's directory made, run.json half written.
KILLED_WHILE_WRITING_RUN_JSON = """
import os, signal, sys
from pathlib import Path
import ebts_ga.run.store as run_store
from ebts_ga.run.config import resolve_run_config

def write_half_then_die(path, data):
    Path(str(path) + '.tmp').write_text('{"ta')
    os.kill(os.getpid(), signal.SIGKILL)

run_store._write_json = write_half_then_die
run_store.RunStore.create(sys.argv[1], resolve_run_config(task='collective', agents=2, seed=1, run_id='r'))
"""


def config():
    return resolve_run_config(task='collective', agents=2, generations=2, seed=1, run_id='r')


def test_a_create_killed_before_run_json_is_written_leaves_no_run_and_the_run_can_be_created_again(tmp_path):
    killed = subprocess.run([sys.executable, '-c', KILLED_WHILE_WRITING_RUN_JSON, str(tmp_path)], timeout=60)
    assert killed.returncode == -signal.SIGKILL
    assert not (tmp_path / 'r').exists()  # not a directory without run.json, that neither create nor resume takes
    created = config()  # one config: its 'created' stamp is the clock's second, and a second call may fall in the next
    store = RunStore.create(tmp_path, created)
    store.bag.close()
    with pytest.raises(RunStoreError, match=rf'run r: {tmp_path}/r is in use by coordinator pid {os.getpid()} on '):
        RunStore.resume(tmp_path / 'r')  # its creator still holds it
    store.lock.release()
    assert RunStore.resume(tmp_path / 'r').config.to_dict() == created.to_dict()
    assert sorted(p.name for p in tmp_path.iterdir()) == ['r']  # what the killed create left is gone


def test_an_existing_directory_is_never_taken_over_even_an_empty_one(tmp_path):
    (tmp_path / 'r').mkdir()
    with pytest.raises(RunStoreError, match=r'/r exists already \(resume it with -p resume:=.*/r\)'):
        RunStore.create(tmp_path, config())
    assert list((tmp_path / 'r').iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ['r']
