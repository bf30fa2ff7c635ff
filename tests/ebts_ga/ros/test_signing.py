"""Message signatures: any changed field breaks them; equal values sign equally whatever the padding bytes."""

from __future__ import annotations

import copy

import pytest

from ebts_ga.ros.signing import BAD_SIGNATURE, UNSIGNED, Signer
from ebts_msgs.msg import (
    BehaviorTable,
    EpisodeResult,
    EvaluationRequest,
    EvaluationResult,
    Fitness,
    Genome,
    RunInfo,
    WorkerStatus,
)

KEY, OTHER = bytes(range(32)), bytes(range(1, 33))


def result() -> EvaluationResult:
    f = Fitness(run_id='r', generation=2, index=5, fitness=31.5, row_usage=[540] * 32)
    f.episodes = [EpisodeResult(episode=e, e1=3.0 + e, e2=0.5, delivery_frame=-1) for e in range(8)]
    return EvaluationResult(run_id='r', worker_id='w1', request_id=77, results=[f], eval_seconds=0.25)


TAMPERINGS = {
    'request id': lambda m: setattr(m, 'request_id', 78),
    'worker id': lambda m: setattr(m, 'worker_id', 'w2'),
    'run id': lambda m: setattr(m, 'run_id', 'r2'),
    'fitness': lambda m: setattr(m.results[0], 'fitness', 9999.0),
    'an episode': lambda m: setattr(m.results[0].episodes[3], 'e1', 3.0000000000000004),
    'row usage': lambda m: m.results[0].row_usage.__setitem__(0, 539),
    'a result dropped': lambda m: setattr(m, 'results', []),
}


@pytest.mark.parametrize('change', list(TAMPERINGS))
def test_any_changed_field_breaks_the_signature(change):
    signer = Signer(KEY)
    msg = signer.sign(result())
    assert signer.refusal(msg) == ''
    TAMPERINGS[change](msg)
    assert signer.refusal(msg) == BAD_SIGNATURE


def test_unsigned_and_other_keys_are_refused_and_no_key_refuses_nothing():
    signer = Signer(KEY)
    assert signer.refusal(result()) == UNSIGNED
    assert signer.refusal(Signer(OTHER).sign(result())) == BAD_SIGNATURE
    assert Signer(None).refusal(Signer(OTHER).sign(result())) == ''
    assert len(Signer(None).sign(result()).signature) == 0


def test_every_signed_type_signs_and_a_copy_verifies():
    signer = Signer(KEY)
    messages = [
        RunInfo(run_id='r', task='collective', agents=2, genome_length=64),
        EvaluationRequest(run_id='r', worker_id='w', request_id=1, genomes=[Genome(run_id='r', bits=[0, 1] * 32)]),
        result(),
        WorkerStatus(worker_id='w', runs=['r'], fingerprints=['abc']),
        BehaviorTable(run_id='r', task='collective', genome=[1, 0] * 32, fitness=1.5),
    ]
    for msg in messages:
        signed = signer.sign(msg)
        assert len(signed.signature) == 32 and signer.refusal(copy.deepcopy(signed)) == ''


def test_the_signature_ignores_padding_bytes():
    """Serializers may leave alignment gaps as they find them; signing covers values only."""
    from ebts_ga.ros import signing

    signer = Signer(KEY)
    msg = signer.sign(result())
    real = signing.serialize_message
    try:  # every alignment gap of the bytes being signed turned to 0xff
        signing.serialize_message = lambda m: _dirty_gaps(real(m), m)
        assert signer.refusal(msg) == ''
    finally:
        signing.serialize_message = real


def _dirty_gaps(data: bytes, msg) -> bytes:
    """``data`` with every byte that carries no value, as rclpy reads it, set to 0xff."""
    from rclpy.serialization import deserialize_message

    kind = type(msg)
    value = deserialize_message(data, kind)
    out = bytearray(data)
    for i in range(len(data)):
        changed = bytearray(data)
        changed[i] = 0xFF if data[i] != 0xFF else 0
        try:
            same = deserialize_message(bytes(changed), kind) == value
        except Exception:  # rclpy refuses bytes that do not read  # noqa: BLE001
            same = False
        if same:
            out[i] = 0xFF
    assert bytes(out) != data  # this message has gaps: the check means something
    return bytes(out)
