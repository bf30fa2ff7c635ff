"""A run's directory: its rosbag2 bag, its configuration and its GA checkpoint.

``<output_dir>/<run id>/``

* ``metadata.yaml`` and ``<run id>_<k>.mcap``: the rosbag2 bag (one MCAP
  file per coordinator session; a resumed run adds one);
* ``run.json``: everything that fixes the run (task, agents, every task and
  GA parameter, seed, EBTS version), written once at the start;
* ``checkpoint.json``: the GA state after the last complete generation,
  rewritten atomically after the bag has been flushed for that generation;
* ``history.jsonl``: one line of statistics per complete generation, appended
  (so the checkpoint stays small however long the run);
* ``physics.json``: the physics fingerprint the run adopted from its first
  worker (also a PHYSICS event in the bag); a resumed run keeps it;
* at the end (or on Ctrl-C): ``best_table.json``, ``best_table.md``,
  ``fitness.png``, ``history.csv``; local workers' logs under ``workers/``;
* ``.ebts.lock``: locked by the coordinator that owns the run while it lives
  (ebts_ga.run.directory_lock): a second one, a resume of a live run included,
  is refused before it writes anything.

Resuming reads ``run.json`` and ``checkpoint.json``, rewrites the last MCAP
file as a complete one holding only what belongs to complete generations (a
kill -9 may have cut it), and opens the next file.
"""

from __future__ import annotations

import errno
import glob
import json
import os
import shutil
from collections import Counter
from pathlib import Path
from typing import Any

import yaml

from ..core import GenerationRecord
from ..core.atomic_write import write_atomic
from ..recording.bag_files import BagError, BagMessage, open_bag
from ..recording.bag_writer import BagWriter, FileInfo, QosInfo, TopicInfo
from ..recording.cdr import CdrError
from ..write_errors import naming
from .config import RunConfig, SettingsError
from .directory_lock import DirectoryInUseError, DirectoryLock

PHYSICS_FILE = 'physics.json'
STAGING_SUFFIX = '.creating'  # a run directory being made: .<run id>.<pid>.creating


class RunStoreError(RuntimeError):
    """A run directory cannot be created or resumed; the message says why."""


def _write_json(path: Path, data: Any) -> None:
    write_atomic(path, json.dumps(data, indent=1) + '\n', durable=True)


def _remove_stale_stages(directory: Path) -> None:
    """Remove what a create of this run killed before its rename left (a staging directory of a dead process)."""
    prefix = f'.{directory.name}.'
    for stage in directory.parent.glob(f'{glob.escape(prefix)}*{STAGING_SUFFIX}'):
        pid = stage.name.removeprefix(prefix).removesuffix(STAGING_SUFFIX)
        if pid.isdigit() and not Path(f'/proc/{pid}').exists():
            shutil.rmtree(stage, ignore_errors=True)


class RunStore:
    """Owns a run directory and the bag writer of this session."""

    def __init__(
        self,
        directory: Path,
        config: RunConfig,
        checkpoint: dict[str, Any] | None,
        bag: BagWriter,
        lock: DirectoryLock,
        earlier_messages: list[BagMessage] | None = None,
    ):
        self.directory = directory
        self.lock = lock  # held while this session lives: no second coordinator writes the run
        self.config = config
        self.checkpoint = checkpoint
        self.bag = bag
        # what earlier sessions recorded (resume), read once: for the topic counts and for ``recorded``
        self.earlier_messages = earlier_messages or []

    @property
    def run_id(self) -> str:
        """The run's id."""
        return self.config.run_id

    @classmethod
    def create(cls, output_dir: str | os.PathLike[str], config: RunConfig) -> 'RunStore':
        """A new run directory ``<output_dir>/<run id>``."""
        directory = Path(output_dir) / config.run_id
        exists = RunStoreError(f'{directory} exists already (resume it with -p resume:={directory})')
        # The directory is made and filled under a staging name, then renamed: it appears with its run.json or
        # not at all. A kill between a bare mkdir and run.json left a directory that could be neither resumed
        # (no run.json) nor created again (it exists), which a killed campaign then could not continue.
        stage = directory.with_name(f'.{config.run_id}.{os.getpid()}{STAGING_SUFFIX}')
        try:
            directory.parent.mkdir(parents=True, exist_ok=True)
            _remove_stale_stages(directory)
            if os.path.lexists(directory):  # rename(2) would replace an empty directory
                raise exists
            stage.mkdir()
            try:
                lock = DirectoryLock.acquire(stage, 'coordinator')  # renamed with it: the run appears locked
                _write_json(stage / 'run.json', config.to_dict())
                os.rename(stage, directory)
            except BaseException:
                shutil.rmtree(stage, ignore_errors=True)
                raise
        except FileExistsError:
            raise exists from None
        except OSError as exc:
            if exc.errno == errno.ENOTEMPTY:  # made by someone else since the check
                raise exists from None
            raise RunStoreError(f'cannot create {directory}: {exc.strerror}') from None
        bag = BagWriter(directory, config.run_id, custom_data={'ebts_run_id': config.run_id})
        return cls(directory, config, None, bag, lock)

    @classmethod
    def resume(cls, directory: str | os.PathLike[str]) -> 'RunStore':
        """Reopen an interrupted run: recover its bag up to the last complete generation.

        RunStoreError, before anything is written, if another coordinator holds the run.
        """
        directory = Path(directory)
        try:
            config = RunConfig.from_dict(json.loads((directory / 'run.json').read_text()))
        except (OSError, ValueError) as exc:
            what = exc if isinstance(exc, SettingsError) else f'cannot read run.json ({exc})'
            raise RunStoreError(f'{directory} is not a run directory: {what}') from None
        try:
            lock = DirectoryLock.acquire(directory, 'coordinator')
        except DirectoryInUseError as exc:
            raise RunStoreError(f'run {config.run_id}: {exc}') from None
        except OSError as exc:
            raise RunStoreError(f'cannot lock {directory}: {exc.strerror}') from None
        try:
            checkpoint = json.loads((directory / 'checkpoint.json').read_text())
        except FileNotFoundError:
            checkpoint = None  # killed before generation 0 completed: start over
        except ValueError as exc:
            raise RunStoreError(f'{directory}/checkpoint.json is damaged: {exc}') from None
        last = -1 if checkpoint is None else int(checkpoint['ga']['generation'])
        files, topics = cls._bag_inventory(directory)
        earlier: list[BagMessage] = []
        if files:
            # the newest file may have been cut by a kill -9: rewrite it complete
            newest = directory / files.pop().path
            kept = (
                [m for m in _file_messages(newest) if _belongs_to_complete_generation(m, last)]
                if newest.exists()
                else []
            )
            moved = newest.with_name(newest.name + '.interrupted')
            if newest.exists():
                os.replace(newest, moved)
            earlier = [m for f in files for m in _file_messages(directory / f.path)]
            counts = Counter(m.topic for m in earlier)
            for t in topics.values():
                t.count = counts.get(t.name, 0)
            earlier += kept  # as the rewritten file holds them
            recovered = BagWriter(
                directory,
                config.run_id,
                previous_files=files,
                previous_topics=topics,
                custom_data={'ebts_run_id': config.run_id},
            )
            for m in kept:
                qos = topics[m.topic].qos if m.topic in topics else None
                recovered.add_topic(m.topic, m.type_name, qos, definition=m.schema.schema_data)
                recovered.write_serialized(m.topic, m.data, m.log_time)
            recovered.close()
            files, topics = recovered.files + [recovered.file], recovered.topics
            moved.unlink(missing_ok=True)
        bag = BagWriter(
            directory,
            config.run_id,
            previous_files=files,
            previous_topics=topics,
            custom_data={'ebts_run_id': config.run_id},
        )
        return cls(directory, config, checkpoint, bag, lock, earlier)

    def recorded(self, topic: str) -> list[BagMessage]:
        """The messages on ``topic`` that earlier sessions recorded (complete generations only), in order."""
        return [m for m in self.earlier_messages if m.topic == topic]

    @staticmethod
    def _bag_inventory(directory: Path) -> tuple[list[FileInfo], dict[str, TopicInfo]]:
        try:
            info = yaml.safe_load((directory / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        except (OSError, KeyError, TypeError, yaml.YAMLError):
            return [], {}
        files = [
            FileInfo(
                f['path'],
                f['starting_time']['nanoseconds_since_epoch'],
                f['starting_time']['nanoseconds_since_epoch'] + f['duration']['nanoseconds'],
                f['message_count'],
            )
            for f in info.get('files', [])
        ]
        topics = {}
        for t in info.get('topics_with_message_count', []):
            meta = t['topic_metadata']
            qos = (meta.get('offered_qos_profiles') or [{}])[0]
            topics[meta['name']] = TopicInfo(
                meta['name'],
                meta['type'],
                QosInfo(
                    int(qos.get('depth', 10)), qos.get('reliability', 'reliable'), qos.get('durability', 'volatile')
                ),
                int(t['message_count']),
            )
        return files, topics

    def save_checkpoint(self, state: dict[str, Any], record: GenerationRecord) -> None:
        """Record the state after a complete (and flushed) generation: history line, then checkpoint."""
        with naming(self.directory / 'history.jsonl'), open(self.directory / 'history.jsonl', 'a') as f:
            f.write(json.dumps(record.to_dict()) + '\n')
        self.checkpoint = state
        _write_json(self.directory / 'checkpoint.json', state)

    def physics(self) -> str | None:
        """The physics fingerprint the run adopted, None before its first worker joined."""
        try:
            return str(json.loads((self.directory / PHYSICS_FILE).read_text())['fingerprint'])
        except FileNotFoundError:
            return None
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise RunStoreError(f'{self.directory / PHYSICS_FILE} is damaged: {exc}') from None

    def adopt_physics(self, fingerprint: str, worker_id: str) -> None:
        """Keep the run's physics fingerprint, learnt from ``worker_id``."""
        _write_json(self.directory / PHYSICS_FILE, {'fingerprint': fingerprint, 'from_worker': worker_id})

    def history(self) -> list[GenerationRecord]:
        """The generation records saved so far, each generation once (the latest line wins)."""
        records: dict[int, GenerationRecord] = {}
        try:
            lines = (self.directory / 'history.jsonl').read_text().splitlines()
        except FileNotFoundError:
            return []
        for line in lines:
            try:
                record = GenerationRecord(**json.loads(line))
            except (ValueError, TypeError):
                continue  # a line cut by a kill -9
            records[record.generation] = record
        return [records[g] for g in sorted(records)]


def _file_messages(path: Path) -> list[BagMessage]:
    """The readable messages of one (possibly cut-off) MCAP file of the run."""
    try:
        return list(open_bag(path).messages())
    except BagError:
        return []


def _belongs_to_complete_generation(message: BagMessage, last_generation: int) -> bool:
    """Keep run-wide messages and those of generations up to ``last_generation`` (and none that do not decode)."""
    try:
        generation = message.schema.decoder(message.data).get('generation')
    except (CdrError, ValueError):
        return False
    return generation is None or int(generation) <= last_generation
