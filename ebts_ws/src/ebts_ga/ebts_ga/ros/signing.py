"""HMAC-SHA256 signatures on a run's messages (the pip Fast DDS has no DDS Security).

A signed message carries ``signature`` = HMAC-SHA256(key, tag + type + bytes),
where *bytes* are the message's CDR values with ``signature`` empty and every
alignment gap zeroed (:meth:`~ebts_ga.recording.cdr.MessageCodec.content`):
the same for the same values whoever serialized them. The fields signed are
all of them, so the run id, request id and sender id are covered: a result
cannot be moved to another request, run or worker, and a table or heartbeat
cannot be altered. A genuine message replayed as it is stays what it was
(an answer to a request already answered, an old heartbeat), which the
receivers reject as such.
"""

from __future__ import annotations

import hashlib
import hmac
from typing import TYPE_CHECKING, Any

from rclpy.serialization import serialize_message

if TYPE_CHECKING:
    from ..recording.cdr import MessageCodec

TAG = b'EBTS-HMAC-SHA256-1\0'
UNSIGNED = 'unsigned'
BAD_SIGNATURE = 'not signed with the run key'


def _codec(msg: Any) -> tuple[str, MessageCodec]:
    # imported here: a node without a key (an agent on a robot) loads none of the recording code
    from ..recording.cdr import compiled
    from ..recording.msgdefs import message_definition

    cls = type(msg)
    type_name = f'{cls.__module__.split(".")[0]}/msg/{cls.__name__}'
    return type_name, compiled(type_name, message_definition(type_name))


def _digest(key: bytes, msg: Any) -> bytes:
    type_name, codec = _codec(msg)
    kept = msg.signature
    msg.signature = b''
    try:
        data = codec.content(serialize_message(msg))
    finally:
        msg.signature = kept
    return hmac.new(key, TAG + type_name.encode() + b'\0' + data, hashlib.sha256).digest()


class Signer:
    """Signs and checks messages with a run key; with no key, signs nothing and accepts everything."""

    def __init__(self, key: bytes | None):
        self.key = key

    @property
    def enabled(self) -> bool:
        """Whether a key is set."""
        return self.key is not None

    def sign(self, msg: Any) -> Any:
        """Set ``msg.signature`` (left empty without a key); returns ``msg``."""
        if self.key is not None:
            msg.signature = _digest(self.key, msg)
        return msg

    def refusal(self, msg: Any) -> str:
        """Why ``msg`` is not accepted ('' when it is): unsigned, or not signed with this key."""
        if self.key is None:
            return ''
        if len(msg.signature) == 0:
            return UNSIGNED
        if not hmac.compare_digest(bytes(msg.signature), _digest(self.key, msg)):
            return BAD_SIGNATURE
        return ''
