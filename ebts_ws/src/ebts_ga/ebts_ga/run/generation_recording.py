"""Recording completed generations, in steps, while the workers simulate the next one (no rclpy).

A generation's record is its Individuals (in index order), its
GenerationStats and its best table (signed), then the bag's flush and
fsync, then the checkpoint: the order a resume reads. That takes several
milliseconds; done in one go, the last answer of the next generation often
came in meanwhile and waited for all of it, with every worker idle. So
:class:`GenerationRecorder` records in steps (a few Individuals each), and
the coordinator's loop spins the node between them, and only while fewer
than two workers simulate (:meth:`~GenerationRecorder.may_record`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

from ..ros import topic_names
from ..ros.convert import individual_msg, stats_msg, table_msg
from .answer_intake import Evaluated
from .config import RunConfig
from .evolution import CompletedGeneration, Evolution

RECORD_STEP_INDIVIDUALS = 5  # Individual messages per recording step (about 1 ms)
_DONE = object()  # what a finished recording's next step gives


class GenerationRecorder:
    """Completed generations waiting to be recorded, and the one being recorded, step by step."""

    def __init__(
        self,
        config: RunConfig,
        evolution: Evolution,
        emit: Callable[[str, Any], None],
        flush: Callable[[], None],
        *,
        sign: Callable[[Any], Any] = lambda msg: msg,
        workers: Callable[[], int] = lambda: 0,
        progress: Any = None,
    ):
        self.config = config
        self.run_id = config.run_id
        self.readings = config.params().readings()  # what the best table says it was evolved under
        self.evolution = evolution
        self.emit = emit  # (topic, message): recorded and published
        self.flush = flush  # the bag's flush (and fsync)
        self.sign = sign
        self.workers = workers  # how many workers are alive (for the statistics)
        self.progress = progress  # a tqdm bar, or None
        self._unrecorded: list[CompletedGeneration] = []
        self._recording: Iterator[None] | None = None  # the steps left of the generation being recorded

    @property
    def waiting(self) -> bool:
        """Whether a completed generation is not yet wholly recorded."""
        return self._recording is not None or bool(self._unrecorded)

    def add(self, completed: list[CompletedGeneration]) -> None:
        """Generations to record, in order."""
        self._unrecorded += completed

    def may_record(self, busy_workers: int) -> bool:
        """Whether a generation waits to be recorded and fewer than two workers are simulating.

        While two or more simulate the generation in flight, on a machine
        with a core per worker the recording would take CPU from one of them
        and so lengthen the generation; once the first of them has answered,
        it waits for the others, and its core is free for the recording. A
        kill -9 before then loses one generation more than it would
        otherwise, which a resume evaluates again (identically).
        """
        return self.waiting and busy_workers < 2

    def step(self) -> None:
        """Record the next few messages (or the flush, or the checkpoint) of the oldest generation waiting."""
        if self._recording is None:
            self._recording = self._record(self._unrecorded.pop(0))
        if next(self._recording, _DONE) is _DONE:
            self._recording = None

    def record_all(self) -> None:
        """Record everything that waits."""
        while self.waiting:
            self.step()

    def _record(self, done: CompletedGeneration) -> Iterator[None]:
        record = done.record
        for count, index in enumerate(sorted(done.answers), 1):
            evaluated: Evaluated = done.answers[index]
            self.emit(topic_names.INDIVIDUALS, individual_msg(self.run_id, *evaluated))
            if count % RECORD_STEP_INDIVIDUALS == 0:
                yield
        workers = self.workers()
        stats = stats_msg(
            self.run_id,
            record,
            self.config.spec.genome_length,
            done.elapsed_s,
            done.evals_per_s,
            workers,
            done.simulations,
            done.simulated_episodes,
        )
        self.emit(topic_names.GENERATION_STATS, stats)
        table = table_msg(
            self.run_id,
            self.config.spec,
            done.best,
            done.best_fitness,
            record.generation,
            self.config.ga.seed,
            self.readings,
        )
        self.emit(topic_names.BEST_TABLE, self.sign(table))
        yield
        self.flush()
        yield
        self.evolution.save(done)  # after the flush: the bag holds this generation
        if self.progress is not None:
            self.progress.set_postfix(
                best=f'{record.best:.1f}',
                mean=f'{record.mean:.1f}',
                evals_s=f'{done.evals_per_s:.1f}',
                workers=self.workers(),
            )
            self.progress.update(1)
