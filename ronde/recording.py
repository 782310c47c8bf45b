"""A robot's bus traffic in MCAP: one JSON channel per key, stamped with the sim time.

The sim writes it (`ronde sim --record FILE`): it publishes most of the traffic itself and
hears the rest, so the recording costs no extra delivery on the bus. A channel's schema is
its message type's JSON Schema; the log time of a message is the sim time when the sim
sent or heard it. What another program sent that is not a message of its key's type goes
on a second, raw channel of that key (so a JSON reader of the recording never meets it),
unless it is larger than any message may be: that is not recorded.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import BinaryIO

import msgspec
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader
from mcap.writer import Writer

from ronde import wire

JSON = "json"
RAW = "application/octet-stream"  # the encoding of what was heard but is no message


class Recording:
    """An MCAP file being written, one channel per key."""

    def __init__(self, path: Path) -> None:
        self._file: BinaryIO = path.open("wb")
        self._writer = Writer(self._file)
        self._writer.start(profile="", library="ronde")
        self._channels: dict[tuple[str, str], int] = {}  # (key, encoding) -> channel
        self._schemas: dict[type, int] = {}
        self._sequence = 0

    def _channel(self, key: str, encoding: str) -> int:
        channel = self._channels.get((key, encoding))
        if channel is None:
            kind, schema = wire.topic_type(key), 0
            if kind is not None and encoding == JSON:
                schema = self._schemas.get(kind, 0)
                if not schema:
                    data = msgspec.json.encode(msgspec.json.schema(kind))
                    schema = self._writer.register_schema(kind.__name__, "jsonschema", data)
                    self._schemas[kind] = schema
            channel = self._writer.register_channel(key, encoding, schema)
            self._channels[(key, encoding)] = channel
        return channel

    def add(self, key: str, payload: bytes, t: float, checked: bool = False) -> None:
        """Record `payload`, heard on `key` at sim time t; `checked` when it is known to be
        a message of its key's type (the sim's own)."""
        if len(payload) > wire.MAX_PAYLOAD:
            return
        encoding = JSON if checked or _is_message(key, payload) else RAW
        stamp = int(max(t, 0.0) * 1e9)
        self._sequence += 1
        channel = self._channel(key, encoding)
        self._writer.add_message(channel, stamp, payload, stamp, self._sequence)

    def close(self) -> None:
        self._writer.finish()
        self._file.close()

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


def read_recording(path: Path) -> Iterator[tuple[str, bytes, int]]:
    """(key, payload, log time in ns) of every message, in the order they were written;
    read as a stream, one chunk at a time (the indexed reader holds much more)."""
    topics: dict[int, str] = {}
    with path.open("rb") as stream:
        for record in StreamReader(stream).records:
            if isinstance(record, Channel):
                topics[record.id] = record.topic
            elif isinstance(record, Message):
                yield topics[record.channel_id], record.data, record.log_time


def merge_recordings(paths: Iterable[Path], out: Path) -> None:
    """One MCAP of several robots' recordings, in sim-time order."""
    streams = [read_recording(path) for path in paths]
    with Recording(out) as merged:
        for key, payload, stamp in heapq.merge(*streams, key=lambda m: m[2]):
            merged.add(key, payload, stamp / 1e9)
