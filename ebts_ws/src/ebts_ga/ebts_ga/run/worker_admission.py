"""Which workers get a run's work: their heartbeats, signatures and physics fingerprints (no rclpy).

A worker gets work once its heartbeat says it holds the run, with the run's
physics fingerprint: the first fingerprint heard is adopted (and saved in
the run directory), any other is refused with one REFUSED event. In a
signed run a heartbeat that does not verify makes one FORGED event and
counts for nothing, and a signed heartbeat older than the newest one heard
(a replay) cannot keep a dead worker alive. Forged messages are counted;
the first ``FORGED_RECORDED`` of a session are recorded as events.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ebts_msgs.msg import WorkerEvent

from .scheduler import Scheduler
from .store import RunStore

FORGED_RECORDED = 1000  # forged messages recorded as events per session; a flood is counted, not recorded


class WorkerAdmission:
    """Heartbeats in, scheduler news and worker events out."""

    def __init__(
        self,
        run_id: str,
        scheduler: Scheduler,
        store: RunStore,
        event: Callable[[str, int, str], None],
        warn: Callable[[str], None],
        info: Callable[[str], None],
        *,
        refusal: Callable[[Any], str] = lambda _: '',
        signed: bool = False,
    ):
        self.run_id = run_id
        self.scheduler = scheduler
        self.store = store
        self.event = event  # (worker, WorkerEvent kind, detail): recorded
        self.warn = warn
        self.info = info
        self.refusal = refusal
        self.signed = signed
        self.physics = store.physics()  # the run's physics fingerprint, once a first worker brought one
        self.forged_count = 0  # forged messages seen this session
        self._told: set[tuple[str, str]] = set()  # (worker, why) already logged and recorded once
        self._last_beat: dict[str, tuple[int, int]] = {}  # worker -> stamp of its newest signed heartbeat

    def heartbeat(self, msg: Any, now: float) -> None:
        """A WorkerStatus, from anyone on the domain."""
        why = self.refusal(msg)
        if why:
            self.event_once(msg.worker_id, WorkerEvent.FORGED, f'its heartbeats are {why}; it gets no work')
            return
        if self.signed:  # a signed heartbeat replayed later must not keep a dead worker alive
            stamp = (msg.stamp.sec, msg.stamp.nanosec)
            if stamp <= self._last_beat.get(msg.worker_id, (-1, 0)):
                return
            self._last_beat[msg.worker_id] = stamp
        holds = self.run_id in msg.runs and self._physics_fits(msg)
        news = self.scheduler.heartbeat(msg.worker_id, holds, now)
        if news == 'joined':
            self.event(msg.worker_id, WorkerEvent.JOINED, f'{msg.hostname} pid {msg.pid}')
        elif news == 'returned':
            self.event(msg.worker_id, WorkerEvent.RETURNED, 'heartbeats again')

    def event_once(self, worker_id: str, kind: int, detail: str) -> None:
        """Record (and log) an event about a worker's standing only the first time it happens."""
        if (worker_id, detail) not in self._told:
            self._told.add((worker_id, detail))
            self.event(worker_id, kind, detail)
            if kind == WorkerEvent.FORGED:
                self.warn(f'worker {worker_id}: {detail}')

    def forged(self, worker_id: str, detail: str) -> None:
        """A forged message: recorded (the first FORGED_RECORDED of a session), logged once per worker."""
        self.forged_count += 1
        if self.forged_count <= FORGED_RECORDED:
            self.event(worker_id, WorkerEvent.FORGED, detail)
        elif self.forged_count == FORGED_RECORDED + 1:
            self.event(worker_id, WorkerEvent.FORGED, f'more than {FORGED_RECORDED} forged messages: no more recorded')
        if (worker_id, 'forged') not in self._told:
            self._told.add((worker_id, 'forged'))
            self.warn(f'messages claiming to be from worker {worker_id} are forged: {detail}')

    def _physics_fits(self, msg: Any) -> bool:
        """Whether the worker's physics fingerprint for this run is the run's (the first one heard is adopted)."""
        runs, prints = list(msg.runs), list(msg.fingerprints)
        fingerprint = prints[runs.index(self.run_id)] if len(prints) == len(runs) else ''
        if not fingerprint:
            self.event_once(msg.worker_id, WorkerEvent.REFUSED, 'it sends no physics fingerprint; it gets no work')
            return False
        if self.physics is None:
            self.physics = fingerprint
            self.store.adopt_physics(fingerprint, msg.worker_id)
            self.event(msg.worker_id, WorkerEvent.PHYSICS, fingerprint)
            self.info(f'physics fingerprint of the run: {fingerprint} (from worker {msg.worker_id})')
        if fingerprint != self.physics:
            self.event_once(
                msg.worker_id,
                WorkerEvent.REFUSED,
                f"its physics fingerprint {fingerprint} differs from the run's {self.physics}; it gets no work",
            )
            return False
        return True
