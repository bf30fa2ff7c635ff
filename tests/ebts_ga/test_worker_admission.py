"""Worker admission without ROS: the first physics fingerprint is the run's, replays and forgeries get no work."""

from __future__ import annotations

from builtin_interfaces.msg import Time

from ebts_ga.run.config import resolve_run_config
from ebts_ga.run.scheduler import Scheduler
from ebts_ga.run.store import RunStore
from ebts_ga.run.worker_admission import FORGED_RECORDED, WorkerAdmission
from ebts_msgs.msg import WorkerEvent, WorkerStatus


class Admission:
    def __init__(self, tmp_path, *, refusal=lambda _: '', signed=False):
        config = resolve_run_config(task='collective', agents=2, generations=2, population=4, seed=1, run_id='adm')
        self.store = RunStore.create(tmp_path, config)
        self.scheduler = Scheduler(row=8)
        self.events: list[tuple[str, int, str]] = []
        self.warnings: list[str] = []
        self.admission = WorkerAdmission(
            'adm',
            self.scheduler,
            self.store,
            lambda w, k, d: self.events.append((w, k, d)),
            self.warnings.append,
            lambda _: None,
            refusal=refusal,
            signed=signed,
        )

    def beat(self, worker: str, fingerprint: str = 'f1', sec: int = 1, runs=('adm',)) -> None:
        msg = WorkerStatus(worker_id=worker, hostname='h', pid=7, stamp=Time(sec=sec))
        msg.runs = list(runs)
        msg.fingerprints = [fingerprint] * len(runs)
        self.admission.heartbeat(msg, float(sec))

    def kinds(self) -> list[tuple[str, int]]:
        return [(w, k) for w, k, _ in self.events]


def test_the_first_fingerprint_is_adopted_and_saved_and_another_is_refused_once(tmp_path):
    a = Admission(tmp_path)
    a.beat('w1', 'f1')
    a.beat('w2', 'f2')
    a.beat('w2', 'f2', sec=2)
    a.beat('w3', '')
    assert a.kinds() == [
        ('w1', WorkerEvent.PHYSICS),
        ('w1', WorkerEvent.JOINED),
        ('w2', WorkerEvent.REFUSED),  # once, though it beats twice
        ('w3', WorkerEvent.REFUSED),
    ]
    assert a.store.physics() == 'f1'
    assert [w for w, s in a.scheduler.workers.items() if s.holds_run] == ['w1']  # only w1 gets work
    assert 'differs from the run' in a.events[2][2] and 'no physics fingerprint' in a.events[3][2]


def test_a_signed_heartbeat_replayed_keeps_no_worker_alive_and_an_unsigned_one_is_forged(tmp_path):
    a = Admission(tmp_path, signed=True, refusal=lambda msg: 'unsigned' if msg.worker_id == 'x' else '')
    a.beat('w1', sec=5)
    a.beat('w1', sec=5)  # the same heartbeat again
    a.beat('w1', sec=4)  # an older one
    assert a.scheduler.workers['w1'].last_seen == 5.0
    a.beat('x')
    a.beat('x', sec=2)
    assert a.kinds()[-1] == ('x', WorkerEvent.FORGED) and len(a.kinds()) == 3  # PHYSICS, JOINED, one FORGED
    assert a.warnings == ['worker x: its heartbeats are unsigned; it gets no work']


def test_forged_messages_are_counted_and_a_flood_is_not_recorded(tmp_path):
    a = Admission(tmp_path)
    for _ in range(FORGED_RECORDED + 5):
        a.admission.forged('w1', 'bad')
    assert a.admission.forged_count == FORGED_RECORDED + 5
    assert len(a.events) == FORGED_RECORDED + 1 and 'no more recorded' in a.events[-1][2]
    assert len(a.warnings) == 1  # logged once per worker
