"""Nodes that misbehave on a run's domain, as a broken worker or a stranger would: real DDS peers of a run."""

from __future__ import annotations

import copy
import os
from collections.abc import Callable

from ebts_ga.ros import interfaces as ifc
from ebts_ga.ros.convert import failed_result_msg, result_msg, unanswered_fitness_msg, worker_status_msg
from ebts_msgs.msg import EpisodeResult, EvaluationRequest, EvaluationResult, Fitness, WorkerStatus

from .probe_node import ProbeNode

FORGED_SECONDS = 0.0  # eval_seconds of a made-up answer: a real worker always spends some time
ERROR_CYCLE = (
    Fitness.STATUS_FAILED,
    Fitness.STATUS_BAD_GENOME,
    Fitness.STATUS_UNKNOWN_TASK,
    Fitness.STATUS_UNKNOWN_RUN,
)


class ImpostorWorker(ProbeNode):
    """Heartbeats like a worker holding every run that some real worker holds, with that worker's fingerprint.

    What it answers to the requests addressed to it is up to a subclass (:meth:`answer`).
    """

    def __init__(self, domain_id: int, worker_id: str, name: str):
        super().__init__(domain_id, name)
        self.worker_id = worker_id
        self.fingerprints: dict[str, str] = {}  # run -> fingerprint copied from a real worker
        self.answered = 0
        self.pub_results = self.node.create_publisher(EvaluationResult, ifc.RESULTS.name, ifc.RESULTS.qos)
        self.pub_status = self.node.create_publisher(WorkerStatus, ifc.WORKERS.name, ifc.WORKERS.qos)
        self.node.create_subscription(WorkerStatus, ifc.WORKERS.name, self._other_worker, ifc.WORKERS.qos)
        self.node.create_subscription(EvaluationRequest, ifc.REQUESTS.name, self._request, ifc.REQUESTS.qos)
        self.node.create_timer(0.25, self._heartbeat)
        self.start()

    def _other_worker(self, msg: WorkerStatus) -> None:
        if msg.worker_id != self.worker_id:
            self.fingerprints.update(zip(msg.runs, msg.fingerprints, strict=True))

    def _heartbeat(self) -> None:
        stamp = self.node.get_clock().now().to_msg()
        self.pub_status.publish(
            worker_status_msg(
                stamp=stamp,
                worker_id=self.worker_id,
                hostname='nowhere',
                pid=os.getpid(),
                tasks=['collective', 'hand'],
                runs=list(self.fingerprints),
                fingerprints=list(self.fingerprints.values()),
                state=WorkerStatus.STATE_IDLE,
                queued=0,
                evaluated=0,
            )
        )

    def _request(self, msg: EvaluationRequest) -> None:
        if msg.worker_id != self.worker_id:
            return
        self.answered += 1
        answer = self.answer(msg)
        self.keep('answers', answer)
        self.pub_results.publish(answer)

    def answer(self, request: EvaluationRequest) -> EvaluationResult:
        """The answer it sends to a request addressed to it."""
        raise NotImplementedError


class FaultyWorker(ImpostorWorker):
    """Answers every request addressed to it with an error status: FAILED, BAD_GENOME, UNKNOWN_TASK, UNKNOWN_RUN."""

    def __init__(self, domain_id: int, worker_id: str = 'faulty'):
        super().__init__(domain_id, worker_id, 'ebts_test_faulty_worker')

    def answer(self, request: EvaluationRequest) -> EvaluationResult:
        status = ERROR_CYCLE[(self.answered - 1) % len(ERROR_CYCLE)]
        answer = failed_result_msg(request, self.worker_id, f'injected fault {self.answered}')
        for f in answer.results:
            f.status = status
        return answer


class MalformedWorker(ImpostorWorker):
    """Answers every request addressed to it with one that does not fit (no episodes): a broken worker."""

    def __init__(self, domain_id: int, rows: int, usage_total: int, worker_id: str = 'broken'):
        self.rows, self.usage_total = rows, usage_total
        super().__init__(domain_id, worker_id, 'ebts_test_malformed_worker')

    def answer(self, request: EvaluationRequest) -> EvaluationResult:
        answer = plausible_result(request, self.rows, self.usage_total)
        _empty_detail(answer)
        return answer


class LyingWorker(ImpostorWorker):
    """Answers every request addressed to it with a well-formed, made-up evaluation (see plausible_result)."""

    def __init__(self, domain_id: int, rows: int, usage_total: int, worker_id: str = 'liar'):
        self.rows, self.usage_total = rows, usage_total
        super().__init__(domain_id, worker_id, 'ebts_test_lying_worker')

    def answer(self, request: EvaluationRequest) -> EvaluationResult:
        return plausible_result(request, self.rows, self.usage_total)


def plausible_result(request: EvaluationRequest, rows: int, usage_total: int, episodes: int = 8) -> EvaluationResult:
    """A well-formed answer to ``request`` with made-up values: what a forger would have to send.

    ``usage_total``: row lookups of a whole evaluation (all ``episodes``).
    """
    per_episode = usage_total // episodes
    usage = [per_episode // rows] * rows
    usage[0] += per_episode - sum(usage)
    results = []
    for genome in request.genomes:
        asked = list(genome.episodes) or list(range(episodes))
        f = unanswered_fitness_msg(request.run_id, genome)
        f.status = Fitness.STATUS_OK
        f.episodes = [EpisodeResult(episode=e, e1=1.0, e2=0.0, delivery_frame=-1, row_usage=usage) for e in asked]
        f.fitness = float(len(asked))
        f.row_usage = [u * len(asked) for u in usage]
        results.append(f)
    return result_msg(request, request.worker_id, results, FORGED_SECONDS)


def _drop_last(a: EvaluationResult) -> None:
    a.results = a.results[:-1]


def _empty_detail(a: EvaluationResult) -> None:  # the answer that used to end a run
    for f in a.results:
        f.episodes, f.row_usage = [], []


def _short_usage(a: EvaluationResult) -> None:
    for f in a.results:
        f.episodes[0].row_usage = f.episodes[0].row_usage[:-1]


def _unknown_status(a: EvaluationResult) -> None:
    a.results[0].status = 9


def _shifted_index(a: EvaluationResult) -> None:
    for f in a.results:
        f.index += 1


def _other_generation(a: EvaluationResult) -> None:
    for f in a.results:
        f.generation += 1


def _other_run(a: EvaluationResult) -> None:
    a.run_id = 'another-run'


def _unassigned_worker(a: EvaluationResult) -> None:
    a.worker_id = 'intruder'


def _fitness_not_the_sum(a: EvaluationResult) -> None:
    a.results[0].fitness = 9999.0


def _wrong_usage_total(a: EvaluationResult) -> None:
    a.results[0].episodes[0].row_usage[0] += 1


# kind -> (how the plausible answer is spoiled, what the coordinator's event says)
MALFORMATIONS: dict[str, tuple[Callable[[EvaluationResult], None], str]] = {
    'count': (_drop_last, 'results for'),
    'no detail': (_empty_detail, 'has episodes []'),
    'row usage length': (_short_usage, 'row-usage counts'),
    'status': (_unknown_status, 'unknown status 9'),
    'index': (_shifted_index, 'the request held generation'),
    'generation': (_other_generation, 'the request held generation'),
    'run id': (_other_run, "answered as run 'another-run'"),
    'worker id': (_unassigned_worker, 'which was sent to'),
    'fitness': (_fitness_not_the_sum, 'its episodes sum to'),
    'row usage total': (_wrong_usage_total, 'row lookups'),
}


class Interceptor(ProbeNode):
    """A stranger that hears every request and every answer and may publish answers of its own."""

    def listen(self) -> None:
        """Create its endpoints (after the subclass's own state) and start spinning."""
        self.pub_results = self.node.create_publisher(EvaluationResult, ifc.RESULTS.name, ifc.RESULTS.qos)
        self.requests = self.node.create_subscription(
            EvaluationRequest, ifc.REQUESTS.name, self._request, ifc.REQUESTS.qos
        )
        self.results = self.node.create_subscription(EvaluationResult, ifc.RESULTS.name, self._result, ifc.RESULTS.qos)
        self.start()

    def hears_a_worker(self) -> bool:
        """Whether some worker's answers reach it (besides its own)."""
        return self.results.get_publisher_count() > 1

    def hears_a_coordinator(self) -> bool:
        """Whether a coordinator's requests reach it (requests are volatile: earlier ones are never seen)."""
        return self.requests.get_publisher_count() > 0

    def _request(self, msg: EvaluationRequest) -> None:
        raise NotImplementedError

    def _result(self, msg: EvaluationResult) -> None:
        raise NotImplementedError


class Forger(Interceptor):
    """Answers the first request of generations 1, 2, ... first, each with the next kind of malformed answer.

    It signs as the assigned worker (except for the 'worker id' kind), so
    only validation can tell. After that it republishes one genuine answer
    (a duplicate of an answer already accepted).
    """

    def __init__(self, domain_id: int, rows: int, usage_total: int):
        super().__init__(domain_id, 'ebts_test_forger')
        self.rows, self.usage_total = rows, usage_total
        self.kinds = list(MALFORMATIONS)
        self.sent: dict[str, EvaluationResult] = {}
        self.duplicated: EvaluationResult | None = None
        self._generations_hit: set[int] = set()
        self.listen()

    def _request(self, msg: EvaluationRequest) -> None:
        generation = msg.genomes[0].generation
        if generation == 0 or generation in self._generations_hit or len(self.sent) == len(self.kinds):
            return
        self._generations_hit.add(generation)
        kind = self.kinds[len(self.sent)]
        answer = plausible_result(msg, self.rows, self.usage_total)
        MALFORMATIONS[kind][0](answer)
        self.sent[kind] = answer
        self.pub_results.publish(answer)

    def _result(self, msg: EvaluationResult) -> None:
        spoiled = {a.request_id for a in self.sent.values()}
        honest = msg.eval_seconds != FORGED_SECONDS and msg.request_id not in spoiled
        if self.duplicated is None and len(self.sent) == len(self.kinds) and honest:
            self.duplicated = copy.deepcopy(msg)
            self.pub_results.publish(self.duplicated)


FORGED_FITNESS = 9999.0


class KeylessForger(Interceptor):
    """Attacks a signed run from outside: it does not hold the run key.

    * It answers every request first, as the assigned worker, with fitness
      9999 (well-formed: 8 episodes of E1 = 1249.875), alternately unsigned and
      signed with a key of its own.
    * It moves the last genuine (signed) answer it heard onto each new
      request, and republishes one genuine answer unchanged after its request
      was answered (a replay).
    """

    def __init__(self, domain_id: int, rows: int, usage_total: int, own_key: bytes):
        super().__init__(domain_id, 'ebts_test_keyless_forger')
        from ebts_ga.ros.signing import Signer

        self.rows, self.usage_total = rows, usage_total
        self.own = Signer(own_key)
        self.forged: list[EvaluationResult] = []  # made up or moved: each must be a FORGED event
        self.replayed: EvaluationResult | None = None
        self.genuine: EvaluationResult | None = None
        self._own: set[tuple[int, bytes]] = set()  # what it sent, heard back on its own subscription
        self.listen()

    def _send(self, answer: EvaluationResult, forged: bool = True) -> None:
        with self.lock:
            self._own.add((answer.request_id, bytes(answer.signature)))
            if forged:
                self.forged.append(answer)
        self.pub_results.publish(answer)

    def _request(self, msg: EvaluationRequest) -> None:
        answer = plausible_result(msg, self.rows, self.usage_total)
        for f in answer.results:
            for e in f.episodes:
                e.e1 = FORGED_FITNESS / len(f.episodes)
            f.fitness = FORGED_FITNESS
        if len(self.forged) % 2:
            self.own.sign(answer)
        self._send(answer)
        if self.genuine is not None:
            moved = copy.deepcopy(self.genuine)
            moved.request_id = msg.request_id
            moved.worker_id = msg.worker_id
            self._send(moved)

    def _result(self, msg: EvaluationResult) -> None:
        if len(msg.signature) == 0 or (msg.request_id, bytes(msg.signature)) in self._own:
            return  # unsigned, or one of its own
        if self.genuine is not None and self.replayed is None:
            self.replayed = copy.deepcopy(self.genuine)
            self._send(self.replayed, forged=False)
        self.genuine = copy.deepcopy(msg)


class Spoiler(Interceptor):
    """Answers every request first, as the worker it was sent to, with a malformed answer (each kind in turn).

    Without a run key nothing tells it from that worker but the answer itself.
    """

    def __init__(self, domain_id: int, rows: int, usage_total: int):
        super().__init__(domain_id, 'ebts_test_spoiler')
        self.rows, self.usage_total = rows, usage_total
        self.sent: list[EvaluationResult] = []
        self.listen()

    def _request(self, msg: EvaluationRequest) -> None:
        spoil, _ = list(MALFORMATIONS.values())[len(self.sent) % len(MALFORMATIONS)]
        answer = plausible_result(msg, self.rows, self.usage_total)
        spoil(answer)
        self.sent.append(answer)
        self.pub_results.publish(answer)

    def _result(self, msg: EvaluationResult) -> None:
        pass
