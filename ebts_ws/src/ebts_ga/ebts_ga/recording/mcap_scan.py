"""Reading an MCAP file record by record, keeping everything readable and naming every defect.

:func:`scan_mcap` needs no summary section and never raises on a bad file: it
returns what it could read (schemas, channels, messages in file order,
metadata records, the summary's statistics) and a list of :class:`Defect`,
each with the byte offset where it was found. A chunk whose CRC fails or that
does not decompress is skipped whole (its record length still frames the
next one); a record that does not parse, or a file that ends inside a
record, ends the walk there. Checks made on the way: magic bytes at both ends,
header first, the data section CRC, the summary CRC, schema and channel ids
defined once (and the summary's copies identical), every message on a known
channel, every channel on a known schema, and the summary's statistics and
chunk indexes against what the data section holds.
"""

from __future__ import annotations

import io
import os
import struct
import zlib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    Schema,
    Statistics,
)

MAGIC = b'\x89MCAP0\r\n'
_RECORD_HEAD = struct.Struct('<BQ')
_MESSAGE_HEAD = struct.Struct('<HIQQ')  # channel id, sequence, log time, publish time
_ZSTD = zstandard.ZstdDecompressor()  # one for every chunk (making one costs more than a small chunk)
_NAMES = {int(op): op.name.lower().replace('_', ' ') for op in Opcode}


@dataclass(frozen=True)
class Defect:
    """Something wrong with a file, where it was found, and whether messages were lost with it."""

    offset: int
    what: str
    lost: bool = False  # messages (or the rest of the file) could not be read because of it

    def __str__(self) -> str:
        return f'byte {self.offset}: {self.what}'


@dataclass(slots=True)
class ScannedMessage:
    """One message record, as stored."""

    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: bytes


@dataclass
class ScannedFile:
    """What :func:`scan_mcap` read from one file."""

    path: Path
    size: int
    profile: str = ''
    library: str = ''
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[ScannedMessage] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    statistics: Statistics | None = None
    chunks: int = 0
    chunks_lost: int = 0
    is_mcap: bool = False  # starts with the magic bytes and a header
    has_summary: bool = False
    complete: bool = False  # a footer followed by the closing magic bytes
    readable_to: int = 0  # end of the last record that was read
    defects: list[Defect] = field(default_factory=list)

    @property
    def lossless(self) -> bool:
        """Every message the file holds was read."""
        return self.is_mcap and self.complete and not any(d.lost for d in self.defects)

    def type_of(self, channel_id: int) -> str:
        """The schema name of a channel ('' without schema)."""
        schema = self.schemas.get(self.channels[channel_id].schema_id)
        return schema.name if schema else ''


def _parse(opcode: int, body: bytes) -> object:
    reader = _READERS.get(opcode)
    return None if reader is None else reader.read(ReadDataStream(io.BytesIO(body)))  # type: ignore[attr-defined]


_READERS: dict[int, type] = {
    Opcode.HEADER: Header,
    Opcode.FOOTER: Footer,
    Opcode.SCHEMA: Schema,
    Opcode.CHANNEL: Channel,
    Opcode.CHUNK: Chunk,
    Opcode.CHUNK_INDEX: ChunkIndex,
    Opcode.STATISTICS: Statistics,
    Opcode.METADATA: Metadata,
    Opcode.DATA_END: DataEnd,
}


class _Scanner:
    def __init__(self, path: Path, buf: bytes):
        self.buf = buf
        self.out = ScannedFile(path, len(buf))
        self.in_summary = False
        self.chunk_offsets: set[int] = set()

    def defect(self, offset: int, what: str, lost: bool = False) -> None:
        self.out.defects.append(Defect(offset, what, lost))

    def run(self) -> ScannedFile:
        out, buf = self.out, self.buf
        if not buf:
            self.defect(0, 'empty file (0 bytes)', lost=True)
            return out
        if buf[:8] != MAGIC:
            self.defect(0, f'not an MCAP file (starts with {buf[:8].hex()}, not {MAGIC.hex()})', lost=True)
            return out
        pos = 8
        first = True
        while pos < len(buf):
            if len(buf) - pos < _RECORD_HEAD.size:
                self.defect(pos, f'the file ends {len(buf) - pos} bytes into a record head (cut)', lost=True)
                break
            opcode, length = _RECORD_HEAD.unpack_from(buf, pos)
            name = _NAMES.get(opcode, f'opcode 0x{opcode:02x}')
            end = pos + _RECORD_HEAD.size + length
            if end > len(buf):
                self.defect(
                    pos, f'the file ends inside a {name} record ({len(buf) - pos} of {end - pos} bytes: cut)', True
                )
                break
            if first and opcode != Opcode.HEADER:
                self.defect(pos, f'the first record is a {name}, not a header', lost=True)
                return out
            body = buf[pos + _RECORD_HEAD.size : end]
            try:
                record = _parse(opcode, body)
            except Exception as exc:  # noqa: BLE001 - the mcap readers raise many kinds on garbage
                self.defect(
                    pos, f'a {name} record does not parse ({type(exc).__name__}: {exc}); the rest is unread', True
                )
                break
            if first:
                assert isinstance(record, Header)
                out.profile, out.library, out.is_mcap, first = record.profile, record.library, True, False
            if isinstance(record, Footer):
                self.footer(pos, record)
                out.readable_to = end
                if buf[end : end + 8] == MAGIC and end + 8 == len(buf):
                    out.complete = True
                else:
                    self.defect(end, 'no closing magic bytes after the footer', lost=False)
                break
            if record is None and opcode not in _NAMES and opcode < 0x80:
                self.defect(pos, f'a record of unknown opcode 0x{opcode:02x} (reserved by the MCAP format)')
            self.record(pos, opcode, record, body)
            out.readable_to = end
            pos = end
        if first and not out.defects:
            self.defect(pos, 'the file ends before its header record (cut)', lost=True)
        if out.is_mcap and not out.complete and not any(d.lost for d in out.defects):
            self.defect(len(buf), 'the file ends without a footer (cut after a complete record)', lost=True)
        self.check_statistics()
        return out

    def record(self, pos: int, opcode: int, record: object, body: bytes) -> None:
        out = self.out
        if isinstance(record, Schema):
            self.define(pos, 'schema', out.schemas, record.id, record)
        elif isinstance(record, Channel):
            if record.schema_id and record.schema_id not in out.schemas:
                self.defect(pos, f'channel {record.id} ({record.topic}) names schema {record.schema_id}, never defined')
            self.define(pos, 'channel', out.channels, record.id, record)
        elif opcode == Opcode.MESSAGE:
            self.message(pos, body)
        elif isinstance(record, Chunk):
            if self.in_summary:
                self.defect(pos, 'a chunk inside the summary section')
            self.chunk(pos, record)
        elif isinstance(record, Metadata):
            out.metadata[record.name] = dict(record.metadata)
        elif isinstance(record, DataEnd):
            self.in_summary = True
            crc = record.data_section_crc
            if crc and zlib.crc32(self.buf[:pos]) != crc:
                self.defect(pos, 'the data section CRC does not match')
        elif isinstance(record, Statistics):
            out.statistics = record
            out.has_summary = True
        elif isinstance(record, ChunkIndex):
            out.has_summary = True
            if record.chunk_start_offset not in self.chunk_offsets:
                self.defect(pos, f'a chunk index points to byte {record.chunk_start_offset}, where no chunk starts')

    def define(self, pos: int, kind: str, table: dict[int, Any], key: int, record: object) -> None:
        known = table.get(key)
        if known is None:
            if self.in_summary:
                self.defect(pos, f'the summary defines {kind} {key}, which the data section does not')
            table[key] = record
        elif known != record:
            self.defect(pos, f'{kind} {key} is defined twice, differently')

    def message(self, pos: int, body: bytes) -> None:
        if len(body) < _MESSAGE_HEAD.size:
            self.defect(pos, 'a message record is too short', lost=True)
            return
        channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(body)
        if channel_id not in self.out.channels:
            self.defect(pos, f'a message on channel {channel_id}, never defined', lost=True)
            return
        self.out.messages.append(
            ScannedMessage(channel_id, sequence, log_time, publish_time, body[_MESSAGE_HEAD.size :])
        )

    def chunk(self, pos: int, chunk: Chunk) -> None:
        self.out.chunks += 1
        self.chunk_offsets.add(pos)
        try:
            if chunk.compression == 'zstd':
                data = _ZSTD.decompress(chunk.data, max_output_size=chunk.uncompressed_size)
            elif chunk.compression == 'lz4':
                import lz4.frame

                data = bytes(lz4.frame.decompress(chunk.data))
            elif chunk.compression == '':
                data = bytes(chunk.data)
            else:
                raise ValueError(f'unknown compression {chunk.compression!r}')
        except Exception as exc:  # noqa: BLE001 - each decompressor raises its own kind
            self.lose_chunk(pos, f'a {chunk.compression} chunk does not decompress ({exc})')
            return
        if len(data) != chunk.uncompressed_size:
            self.lose_chunk(pos, f'a chunk holds {len(data)} bytes, its header says {chunk.uncompressed_size}')
            return
        if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
            self.lose_chunk(pos, 'a chunk CRC does not match (its messages are skipped)')
            return
        inner = 0
        size = len(data)
        head, message_head = _RECORD_HEAD.size, _MESSAGE_HEAD.size
        channels, messages = self.out.channels, self.out.messages
        while inner < size:
            if size - inner < head:
                self.defect(pos, f'a chunk ends inside a record head at chunk byte {inner}', lost=True)
                return
            opcode, length = _RECORD_HEAD.unpack_from(data, inner)
            end = inner + head + length
            if end > size:
                self.defect(pos, f'a chunk ends inside a record at chunk byte {inner}', lost=True)
                return
            if opcode == Opcode.MESSAGE and length >= message_head:  # the common case, inlined
                channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(data, inner + head)
                if channel_id in channels:
                    messages.append(
                        ScannedMessage(
                            channel_id, sequence, log_time, publish_time, data[inner + head + message_head : end]
                        )
                    )
                    inner = end
                    continue
            body = data[inner + head : end]
            if opcode == Opcode.MESSAGE:
                self.message(pos, body)
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                try:
                    self.record(pos, opcode, _parse(opcode, body), body)
                except Exception as exc:  # noqa: BLE001
                    self.defect(pos, f'a record inside a chunk does not parse ({exc})', lost=True)
                    return
            inner = end

    def lose_chunk(self, pos: int, what: str) -> None:
        self.out.chunks_lost += 1
        self.defect(pos, what, lost=True)

    def footer(self, pos: int, footer: Footer) -> None:
        if not self.in_summary:
            self.defect(pos, 'the footer comes without a data end record before it')
        if footer.summary_start:
            self.out.has_summary = True
            covered = self.buf[footer.summary_start : pos + _RECORD_HEAD.size + 16]
            if footer.summary_crc and zlib.crc32(covered) != footer.summary_crc:
                self.defect(pos, 'the summary CRC does not match')

    def check_statistics(self) -> None:
        stats, out = self.out.statistics, self.out
        if stats is None or out.chunks_lost or any(d.lost for d in out.defects):
            return  # counts cannot agree when messages were lost; that loss is reported already
        count = len(out.messages)
        if stats.message_count != count:
            self.defect(0, f'the statistics count {stats.message_count} messages, the file holds {count}')
        if dict(stats.channel_message_counts) != dict(Counter(m.channel_id for m in out.messages)):
            self.defect(0, 'the statistics per channel do not match the messages')
        if stats.chunk_count != out.chunks:
            self.defect(0, f'the statistics count {stats.chunk_count} chunks, the file holds {out.chunks}')
        if out.messages:
            times = [m.log_time for m in out.messages]
            if (stats.message_start_time, stats.message_end_time) != (min(times), max(times)):
                self.defect(0, 'the statistics start and end times do not match the messages')


def scan_mcap(path: str | os.PathLike[str]) -> ScannedFile:
    """Everything readable in an MCAP file and every defect found; OSError only if it cannot be opened."""
    path = Path(path)
    return _Scanner(path, path.read_bytes()).run()
