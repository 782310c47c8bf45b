"""A robot's bus traffic in MCAP: one JSON channel per key, stamped with the sim time.

The sim writes it (`ronde sim --record FILE`): it publishes most of the traffic itself and
hears the rest, so the recording costs no extra delivery on the bus. A channel's schema is
its message type's JSON Schema; the log time of a message is the sim time when the sim
sent or heard it.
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


class Recording:
    """An MCAP file being written, one channel per key."""

    def __init__(self, path: Path) -> None:
        self._file: BinaryIO = path.open("wb")
        self._writer = Writer(self._file)
        self._writer.start(profile="", library="ronde")
        self._channels: dict[str, int] = {}
        self._schemas: dict[type, int] = {}
        self._sequence = 0

    def _channel(self, key: str) -> int:
        channel = self._channels.get(key)
        if channel is None:
            kind, schema = wire.topic_type(key), 0
            if kind is not None:
                schema = self._schemas.get(kind, 0)
                if not schema:
                    data = msgspec.json.encode(msgspec.json.schema(kind))
                    schema = self._writer.register_schema(kind.__name__, "jsonschema", data)
                    self._schemas[kind] = schema
            channel = self._channels[key] = self._writer.register_channel(key, "json", schema)
        return channel

    def add(self, key: str, payload: bytes, t: float) -> None:
        stamp = int(max(t, 0.0) * 1e9)
        self._sequence += 1
        self._writer.add_message(self._channel(key), stamp, payload, stamp, self._sequence)

    def close(self) -> None:
        self._writer.finish()
        self._file.close()

    def __enter__(self) -> Recording:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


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
