"""Spreading a generation's evaluations over workers (ROS-free, clock passed in).

The scheduler deals in *units*, plain integers: the coordinator makes each
episode to simulate of each genome one unit, so a generation is shared out
episode by episode.

The coordinator tells the scheduler what it hears (heartbeats, results) and
asks it what to send. The scheduler

* keeps each worker's last heartbeat; a worker silent for longer than
  ``heartbeat_timeout`` is *lost*, and the work it held goes back to the pool;
* hands the pool's units to the idle workers that hold the run's
  parameters, a share each in proportion to the worker's rate (at most
  ``max_batch`` units per request; see "Shares follow speed" below).
  Where units come in rows of ``row`` (a genome's episodes: unit = genome x
  row + episode), the shares are dealt like a checkerboard (the pool ordered
  by genome + episode modulo the number of idle workers before it is cut),
  so each share holds some episodes of every genome and some genomes of
  every episode. What a unit costs depends on both (the genome's behaviour,
  the episode's goal); contiguous shares of whole genomes differed by twice
  as much (median 20 ms against 9 ms for two 40-episode halves of a
  collective generation).
  With a generation's units all handed out at its start, shares are fixed
  per generation: a worker that finishes first gets more only from units
  that come back to the pool (retries, a lost worker's work, checks), so the
  slowest worker sets the generation's pace;
* re-assigns a request that is still unanswered after ``request_timeout``;
* accepts an answer only for a request it still waits for, from the worker
  it was sent to: :meth:`rejection` says why any other answer is not taken
  (late after re-assignment, a duplicate, or from a worker it was not sent to);
* keeps, per unit of the generation, the failed attempts (error answers,
  malformed answers): a failed unit goes back to the pool and is offered
  to a worker that has not failed it, if one is alive;
* puts a unit that is to be checked (``verify_fraction``) back in the pool
  for any worker but the one that evaluated it first.

Shares follow speed. Each answer says how long its worker simulated
(``measured``); the scheduler keeps each worker's rate (units per second,
smoothed over its answers) and cuts the next shares in proportion to the
rates of the idle workers (a worker not measured yet counts as their mean;
every idle worker gets at least one unit while there are enough, so a
worker once slow is measured again). The rate is the next share's best
guess because a generation's units cost about the same on average: on
machines or hosts of unequal speed, the faster worker gets more, and both
finish at about the same time instead of the faster one waiting. A batch
has work per frame whatever its size, so a smaller share runs at a lower
rate; cut in proportion to the rates, unequal shares of equally fast
workers still move towards equal ones (the smaller share's time falls less
than its units). Rates within ``SPEED_BAND`` (15 %) of each other give
equal shares: two halves of one generation differ in cost by several per
cent on equal workers, and shares that followed that noise would only move
the wait from one worker to the other. ``share_by_speed=False`` cuts equal
shares.

Which worker evaluated a genome never matters: a fitness is a pure function
of the genome, the task parameters and the episode.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field

RETIRED_KEPT = 4096  # request ids remembered after their end, to tell a duplicate from a stranger
RATE_WEIGHT = 0.5  # weight of a worker's newest answer in its rate: one noisy batch moves its share half way
# Rates within this fraction of each other are taken as equal: two halves of a generation differ in cost by
# several per cent whatever the workers' speeds, and following that noise only moves the wait around.
SPEED_BAND = 0.15


def by_genome(units: list[int], row: int) -> list[tuple[int, list[int]]]:
    """Units (genome x ``row`` + episode) as (genome, its episodes), genome by genome, in order."""
    work: dict[int, list[int]] = {}
    for unit in sorted(units):
        work.setdefault(unit // row, []).append(unit % row)
    return list(work.items())


@dataclass
class WorkerState:
    """What the scheduler knows of a worker."""

    worker_id: str
    last_seen: float
    holds_run: bool = False
    alive: bool = True
    rate: float | None = None  # units simulated per second of its own time, smoothed; None until measured


@dataclass
class Assignment:
    """A request sent to a worker: these genome indices of this generation."""

    request_id: int
    worker_id: str
    generation: int
    indices: list[int]
    sent_at: float


@dataclass
class Events:
    """What ``check`` found: workers lost and requests overdue (joins and returns are ``heartbeat``'s news)."""

    lost: list[str] = field(default_factory=list)
    timed_out: list[Assignment] = field(default_factory=list)


@dataclass(frozen=True)
class Rejection:
    """Why an answer is not taken: ``malformed`` when no honest worker sends such an answer."""

    malformed: bool
    detail: str


@dataclass(frozen=True)
class Attempt:
    """A failed evaluation of a genome: by which worker, and why."""

    worker_id: str
    reason: str


class Scheduler:
    """Load-balanced assignment of evaluations to workers, with failure handling."""

    def __init__(
        self,
        *,
        heartbeat_timeout: float = 3.0,
        request_timeout: float = 600.0,
        max_batch: int = 64,
        first_request_id: int = 1,
        row: int | None = None,
        share_by_speed: bool = True,
    ):
        if row is not None and row < 1:
            raise ValueError(f'row must be >= 1, got {row}')
        self.row = row  # None: units are not rows of a table, shares are cut in order
        self.heartbeat_timeout = heartbeat_timeout
        self.request_timeout = request_timeout
        self.max_batch = max_batch
        self.share_by_speed = share_by_speed
        self.workers: dict[str, WorkerState] = {}
        self.outstanding: dict[int, Assignment] = {}
        self.generation = -1
        self._pending: set[int] = set()
        self._next_request = first_request_id
        self._retired: OrderedDict[int, str] = OrderedDict()  # request id -> how it ended
        self._failures: dict[int, list[Attempt]] = {}  # genome index -> failed attempts this generation
        self._checking: dict[int, str] = {}  # genome index -> worker whose evaluation another must repeat
        self._unanswered: dict[int, set[str]] = {}  # genome index -> workers that let a request for it time out

    # -- what the coordinator hears --------------------------------------------------
    def heartbeat(self, worker_id: str, holds_run: bool, now: float) -> str | None:
        """Record a heartbeat; returns 'joined' or 'returned' when that is news."""
        state = self.workers.get(worker_id)
        if state is None:
            self.workers[worker_id] = WorkerState(worker_id, now, holds_run)
            return 'joined' if holds_run else None
        news = None
        if not state.alive:
            state.alive = True
            news = 'returned'
        elif holds_run and not state.holds_run:
            news = 'joined'
        state.last_seen = now
        state.holds_run = holds_run
        return news

    def awaited(self, request_id: int, worker_id: str) -> Assignment | None:
        """The open request an answer from ``worker_id`` may close, or None (late, duplicate or not its own)."""
        assignment = self.outstanding.get(request_id)
        if assignment is None or assignment.worker_id != worker_id:
            return None
        return assignment

    def answer(self, request_id: int, worker_id: str) -> Assignment | None:
        """Close the request an answer belongs to and return it, or None if it is late or a duplicate."""
        assignment = self.awaited(request_id, worker_id)
        if assignment is None:
            return None
        del self.outstanding[request_id]
        self._retire(request_id, 'answered')
        return assignment

    def measured(self, worker_id: str, units: int, seconds: float) -> None:
        """A worker says it simulated ``units`` in ``seconds``: its next shares follow its rate.

        A time that is not a positive finite number (a faulty or forged answer)
        is ignored; a rate only decides who simulates what, never a result.
        """
        state = self.workers.get(worker_id)
        if state is None or units < 1 or not (math.isfinite(seconds) and seconds > 0.0):
            return
        rate = units / seconds
        state.rate = rate if state.rate is None else (1.0 - RATE_WEIGHT) * state.rate + RATE_WEIGHT * rate

    def rejection(self, request_id: int, worker_id: str) -> Rejection:
        """Why an answer that ``answer`` did not take is not taken."""
        assignment = self.outstanding.get(request_id)
        if assignment is not None:
            return Rejection(True, f'answers request {request_id}, which was sent to {assignment.worker_id}')
        ended = self._retired.get(request_id)
        if ended == 'answered':
            return Rejection(False, f'request {request_id} was answered already; duplicate ignored')
        if ended == 're-assigned':
            return Rejection(False, f'request {request_id} was re-assigned; late answer ignored')
        return Rejection(False, f'request {request_id} is not one this coordinator awaits; ignored')

    def failed(self, index: int, worker_id: str, reason: str) -> list[Attempt]:
        """A genome's evaluation failed on a worker; returns its failed attempts so far this generation.

        The genome goes back to the pool (it is not done) and is offered to a
        worker that has not failed it, while one is alive.
        """
        attempts = self._failures.setdefault(index, [])
        attempts.append(Attempt(worker_id, reason))
        return list(attempts)

    def lacks_run(self, worker_id: str) -> None:
        """The worker said it has no parameters for the run: no work for it until a heartbeat says it has."""
        state = self.workers.get(worker_id)
        if state is not None:
            state.holds_run = False

    def _retire(self, request_id: int, how: str) -> None:
        self._retired[request_id] = how
        while len(self._retired) > RETIRED_KEPT:
            self._retired.popitem(last=False)

    def done(self, index: int) -> None:
        """A genome of the current generation has its fitness."""
        self._pending.discard(index)

    def check_elsewhere(self, index: int, worker_id: str) -> None:
        """The genome stays in the pool until a worker other than ``worker_id`` has evaluated it too."""
        self._checking[index] = worker_id

    # -- what the coordinator asks ---------------------------------------------------
    def start_generation(self, generation: int, indices: list[int]) -> None:
        """Begin distributing a generation's genomes (drops any older outstanding work)."""
        self.generation = generation
        self._pending = set(indices)
        self._failures = {}
        self._checking = {}
        self._unanswered = {}
        for request_id, a in list(self.outstanding.items()):
            if a.generation != generation:
                del self.outstanding[request_id]
                self._retire(request_id, 're-assigned')

    def expire_overdue(self, now: float) -> Events:
        """Expire silent workers and overdue requests; their genomes return to the pool."""
        events = Events()
        for state in self.workers.values():
            if state.alive and now - state.last_seen > self.heartbeat_timeout:
                state.alive = False
                events.lost.append(state.worker_id)
        for request_id, a in list(self.outstanding.items()):
            lost = not self.workers.get(a.worker_id, WorkerState('', 0.0, alive=False)).alive
            if lost or now - a.sent_at > self.request_timeout:
                del self.outstanding[request_id]
                self._retire(request_id, 're-assigned')
                if not lost:  # it may be stuck, or answer only malformed: the genomes go elsewhere first
                    events.timed_out.append(a)
                    for index in a.indices:
                        self._unanswered.setdefault(index, set()).add(a.worker_id)
        return events

    def busy_workers(self) -> set[str]:
        """Workers holding a request they have not answered yet."""
        return {a.worker_id for a in self.outstanding.values()}

    def alive_workers(self) -> list[str]:
        """Workers heard from within the timeout that hold the run's parameters."""
        return sorted(w.worker_id for w in self.workers.values() if w.alive and w.holds_run)

    def ready(self, required: set[str], min_workers: int, waited_long: bool) -> bool:
        """Whether work can start.

        It can once ``min_workers`` and every ``required`` worker hold the run,
        or, once ``waited_long``, as soon as any one worker does.
        """
        alive = set(self.alive_workers())
        enough = len(alive) >= min_workers and required <= alive
        return bool(alive) and (enough or waited_long)

    def unassigned(self) -> list[int]:
        """Genomes of the current generation that nobody is working on."""
        busy = {i for a in self.outstanding.values() for i in a.indices}
        return sorted(self._pending - busy)

    def assign(self, now: float) -> list[Assignment]:
        """New requests: the unassigned genomes shared among the idle live workers.

        A genome that failed on a worker, or whose request to it timed out,
        goes to a worker that has not failed it while one is alive (it waits
        for a busy one); when every live worker has, any may try again.
        """
        pool = self.unassigned()
        alive = self.alive_workers()
        busy_workers = self.busy_workers()
        idle = [w for w in alive if w not in busy_workers]
        if not pool or not idle:
            return []
        shares = self.shares(len(pool), idle)
        if self.row is not None and len(idle) > 1:  # the checkerboard (see the module docstring)
            n, row = len(idle), self.row
            pool.sort(key=lambda u: ((u // row + u % row) % n, u))
        everyone = set(alive)
        made = []
        for worker_id, share in zip(idle, shares, strict=True):
            chunk = [i for i in pool if self._may_take(i, worker_id, everyone)][:share]
            if not chunk:
                continue
            taken = set(chunk)
            pool = [i for i in pool if i not in taken]
            assignment = Assignment(self._next_request, worker_id, self.generation, chunk, now)
            self._next_request += 1
            self.outstanding[assignment.request_id] = assignment
            made.append(assignment)
        return made

    def shares(self, units: int, workers: list[str]) -> list[int]:
        """How many of ``units`` each of ``workers`` gets: in proportion to their rates, at most ``max_batch``.

        Equal shares while the rates are within ``SPEED_BAND`` of each other.
        Largest remainders (ties to the earlier worker), and at least one unit
        each: out of ``units`` while there are as many as workers, and in any
        case one to offer, since a unit one worker may not take goes to the next.
        """
        rates = [self.workers[w].rate for w in workers]  # idle workers: all heard from
        known = [r for r in rates if r is not None]
        if not self.share_by_speed or not known:
            weights = [1.0] * len(workers)
        else:
            mean = sum(known) / len(known)
            weights = [mean if r is None else r for r in rates]
            if max(weights) <= (1.0 + SPEED_BAND) * min(weights):
                weights = [1.0] * len(workers)
        quotas = [units * w / sum(weights) for w in weights]
        shares = [math.floor(q) for q in quotas]
        for k in sorted(range(len(workers)), key=lambda k: (shares[k] - quotas[k], k))[: units - sum(shares)]:
            shares[k] += 1
        while units >= len(workers) and 0 in shares:
            shares[shares.index(max(shares))] -= 1
            shares[shares.index(0)] = 1
        return [max(1, min(self.max_batch, share)) for share in shares]

    def _may_take(self, index: int, worker_id: str, alive: set[str]) -> bool:
        if self._checking.get(index) == worker_id:
            return False  # a check by the same worker would prove nothing: it waits for another
        failed_on = {a.worker_id for a in self._failures.get(index, ())} | self._unanswered.get(index, set())
        return worker_id not in failed_on or alive <= failed_on
