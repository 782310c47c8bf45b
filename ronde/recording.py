"""The robots' bus traffic in MCAP: one JSON channel per key, stamped with the sim time.

The sim writes it (`ronde sim --record FILE`): it publishes most of the traffic itself and
hears the rest, so the recording costs no extra delivery on the bus. A channel's schema is
its message type's JSON Schema. The log time of a message is a real date: the wall-clock
time the recording started (its `ronde-time` metadata) plus the sim time when the sim sent
or heard it; every payload carries the sim time itself (`t`), and reading a recording back
gives the time since its start. What another program sent that is not a message of its
key's type goes on a second, raw channel of that key (so a JSON reader of the recording
never meets it), unless it is larger than any message may be: that is not recorded. Files
the recording is given (a run's description) are attachments.

A recording may also carry the traffic translated into messages of other schemas, on
channels of their own topics beside ronde's: a `Beside` made for the recording's start
(ronde.foxglove.scene's Scene: Foxglove's well-known messages, in protobuf, so that
Foxglove shows the map and the robots as it opens the file) gives what the recording
carries from its start and what each message it records makes. Reading a recording back
gives ronde's own channels only.

A recording is readable up to its last flushed chunk: a recorder killed before it finished
the file loses what it had not flushed, and the reader stops at the cut.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Callable, Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import foxglove
import msgspec
from foxglove import Schema
from foxglove.mcap import MCAPWriteOptions
from mcap import records
from mcap.exceptions import McapError
from mcap.records import Attachment, McapRecord, Message, Metadata
from mcap.stream_reader import StreamReader
from mcap.writer import MCAP0_MAGIC

from ronde import wire

if TYPE_CHECKING:
    from foxglove._foxglove_py import BaseChannel

Carried = tuple[str, Any, float]  # a topic, a message of its own schema, its sim time


class Beside(Protocol):
    """What a recording carries beside ronde's channels: messages with `get_schema()` (a
    name, an encoding and the schema's bytes) and `encode()`."""

    def map(self) -> list[Carried]:
        """What the recording carries from its start."""
        ...

    def take(self, key: str, payload: bytes, t: float | None = None) -> list[Carried]:
        """What one message the recording records, heard on `key` at sim time t, makes."""
        ...

    def draws(self, key: str) -> bool:
        """Whether messages on `key` may make anything (a recording asks once per key)."""
        ...


JSON = "json"
RAW = "application/octet-stream"  # the encoding of what was heard but is no message
TIME = "ronde-time"  # the metadata that says when the recording started
ZSTD_LEVEL = 1  # the chunks' compression level


class Recording:
    """An MCAP file being written, one channel per key; its log times count from `start`
    (wall-clock ns since the epoch; by default, now). With `beside` (made for the start),
    it carries the channels that gives too. The file is written by the Foxglove SDK's
    MCAP writer (compiled: a message costs a few microseconds), in a context of its own,
    so that no other sink of the process hears the recording."""

    def __init__(
        self,
        path: Path,
        start: int | None = None,
        beside: Callable[[int], Beside] | None = None,
    ) -> None:
        self._context = foxglove.Context()
        # zstd in this thread, not a pool of its own, at level 1 (on a run's
        # traffic, a quarter less CPU than its default and a file no larger); each chunk
        # written whole, never a chunk begun on disk and finished later (a file cut short
        # ends at a whole chunk)
        options = MCAPWriteOptions(
            profile="",
            compression_level=ZSTD_LEVEL,
            compression_threads=0,
            disable_seeking=True,
        )
        self._writer = foxglove.open_mcap(
            path, allow_overwrite=True, context=self._context, writer_options=options
        )
        self.start = time.time_ns() if start is None else start
        date = datetime.fromtimestamp(self.start / 1e9, UTC).isoformat()
        self._writer.write_metadata(TIME, {"start_ns": str(self.start), "start": date})
        self._channels: dict[tuple[str, str], BaseChannel] = {}  # (key, encoding) -> channel
        # key -> its JSON channel, once there is one, and whether `beside` draws the key
        self._json: dict[str, tuple[BaseChannel, bool]] = {}
        self._schemas: dict[type, Schema] = {}
        self._beside = beside(self.start) if beside is not None else None
        self._carried: dict[str, BaseChannel] = {}  # topic -> channel
        if self._beside is not None:
            self._carry(self._beside.map())

    def _channel(self, key: str, encoding: str) -> BaseChannel:
        channel = self._channels.get((key, encoding))
        if channel is None:
            kind, schema = wire.topic_type(key), None
            if kind is not None and encoding == JSON:
                schema = self._schemas.get(kind)
                if schema is None:
                    data = msgspec.json.encode(msgspec.json.schema(kind))
                    schema = Schema(name=kind.__name__, encoding="jsonschema", data=data)
                    self._schemas[kind] = schema
            channel = self._open(key, encoding, schema)
            self._channels[(key, encoding)] = channel
            if encoding == JSON:
                self._json[key] = channel, self._beside is not None and self._beside.draws(key)
        return channel

    def _open(self, topic: str, encoding: str, schema: Schema | None) -> BaseChannel:
        """A channel of the recording's context (the context's own constructor: the SDK's
        Channel would give a channel of no schema an empty JSON one)."""
        return self._context._create_channel(topic, message_encoding=encoding, schema=schema)

    def add(self, key: str, payload: bytes, t: float, checked: bool = False) -> None:
        """Record `payload`, heard on `key` at sim time t; `checked` when it is known to be
        a message of its key's type (the sim's own)."""
        if len(payload) > wire.MAX_PAYLOAD:
            return
        known = self._json.get(key) if checked else None
        if known is None:
            encoding = JSON if checked or _is_message(key, payload) else RAW
            channel = self._channel(key, encoding)
            drawn = encoding == JSON and self._json[key][1]
        else:
            channel, drawn = known
        channel.log(payload, self.start + int(max(t, 0.0) * 1e9))
        if drawn:
            assert self._beside is not None
            carried = self._beside.take(key, payload, t)
            if carried:
                self._carry(carried)

    def _carry(self, messages: list[Carried]) -> None:
        """Record messages of their own schemas at their sim times, each on its topic's
        channel."""
        for topic, message, t in messages:
            channel = self._carried.get(topic)
            if channel is None:
                schema = message.get_schema()
                channel = self._carried[topic] = self._open(topic, schema.encoding, schema)
            channel.log(message.encode(), self.start + int(max(t, 0.0) * 1e9))

    def attach(self, name: str, data: bytes, media_type: str) -> None:
        """Carry the file `name` in the recording."""
        self._writer.attach(
            log_time=self.start, create_time=self.start, name=name, media_type=media_type, data=data
        )

    def flush(self) -> None:
        """Write out what was recorded so far, as a chunk a reader finds if the file is
        never finished."""
        self._writer.flush()

    def close(self) -> None:
        self._writer.close()

    def __enter__(self) -> Recording:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _is_message(key: str, payload: bytes) -> bool:
    """Whether `payload` is a message of the type of `key` (any JSON for a key of none)."""
    kind = wire.topic_type(key)
    try:
        if kind is None:
            msgspec.json.decode(payload)
        else:
            wire.decode(payload, kind)
    except (msgspec.DecodeError, wire.WireError):
        return False
    return True


class RecordingError(ValueError):
    """A file that is no recording: missing, unreadable, or not MCAP."""


def check_recording(path: Path) -> None:
    """Refuse, naming the file, what cannot be read as an MCAP recording."""
    try:
        with path.open("rb") as stream:
            magic = stream.read(len(MCAP0_MAGIC))
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if magic != MCAP0_MAGIC:
        raise RecordingError(f"{path}: not an MCAP file")


def _records(path: Path, emit_chunks: bool = False) -> Iterator[McapRecord]:
    """The records of an MCAP file in the order they were written, read as a stream, one
    chunk at a time (the indexed reader holds much more); a file cut short (its recorder
    killed) ends at its last whole record."""
    with path.open("rb") as stream:
        try:
            yield from StreamReader(stream, emit_chunks=emit_chunks).records
        except (McapError, struct.error):
            return


def read_recording(path: Path) -> Iterator[tuple[str, bytes, int]]:
    """(key, payload, ns since the recording's start) of every message on ronde's own
    channels (not Foxglove's), in the order they were written: for a sim's recording, the
    sim time."""
    topics: dict[int, str] = {}
    start = 0
    for record in _records(path):
        if isinstance(record, records.Channel):
            if record.message_encoding in (JSON, RAW):
                topics[record.id] = record.topic
        elif isinstance(record, Message) and record.channel_id in topics:
            yield topics[record.channel_id], record.data, record.log_time - start
        elif isinstance(record, Metadata) and record.name == TIME:
            start = int(record.metadata.get("start_ns", "0"))


def recording_start(path: Path) -> int | None:
    """When the recording started (wall-clock ns since the epoch), if it says."""
    for record in _records(path, emit_chunks=True):
        if isinstance(record, Metadata) and record.name == TIME:
            return int(record.metadata.get("start_ns", "0"))
    return None


def read_attachments(path: Path) -> list[Attachment]:
    """The files the recording carries, in the order they were attached."""
    return [record for record in _records(path, emit_chunks=True) if isinstance(record, Attachment)]
