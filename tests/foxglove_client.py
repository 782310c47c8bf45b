"""A Foxglove WebSocket client for the tests (the Foxglove WebSocket protocol, with the
`websockets` package; the foxglove-sdk's server speaks it as the subprotocol
`foxglove.sdk.v1`, the protocol's `foxglove.websocket.v1` renamed): it connects (trying
again until the server is up), subscribes to every channel the server advertises as it
advertises it, and decodes each message against the protobuf schema its channel was
advertised with."""

from __future__ import annotations

import asyncio
import base64
import json
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import websockets
from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory

SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")
MESSAGE_DATA, TIME = 0x01, 0x02  # the binary opcodes a server sends


@dataclass
class Heard:
    """What the client heard: each topic's schema name and decoded messages, in order, and
    the times the server broadcast."""

    schemas: dict[str, str] = field(default_factory=dict)
    messages: dict[str, list[Any]] = field(default_factory=dict)
    times: list[int] = field(default_factory=list)
    subprotocol: str | None = None


async def _listen(url: str, until: Callable[[Heard], bool], timeout: float) -> Heard:
    heard = Heard()
    deadline = time.monotonic() + timeout
    while True:
        try:
            socket = await websockets.connect(url, subprotocols=list(SUBPROTOCOLS), proxy=None)
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.05)
    heard.subprotocol = socket.subprotocol
    decoders: dict[int, tuple[str, Callable[[bytes], Any]]] = {}  # subscription -> topic
    factory = DecoderFactory()
    async with socket:
        while not until(heard) and time.monotonic() < deadline:
            try:
                frame = await asyncio.wait_for(socket.recv(), max(deadline - time.monotonic(), 0))
            except (TimeoutError, websockets.ConnectionClosed):
                break
            if isinstance(frame, str):
                said = json.loads(frame)
                if said["op"] != "advertise":
                    continue
                subscriptions = []
                for channel in said["channels"]:
                    data = base64.b64decode(channel["schema"])
                    name = channel["schemaName"]
                    schema = Schema(id=channel["id"], name=name, encoding="protobuf", data=data)
                    decoder = factory.decoder_for(channel["encoding"], schema)
                    assert decoder is not None, channel
                    decoders[channel["id"]] = (channel["topic"], decoder)
                    heard.schemas[channel["topic"]] = channel["schemaName"]
                    subscriptions.append({"id": channel["id"], "channelId": channel["id"]})
                await socket.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
            elif frame[0] == MESSAGE_DATA:
                subscription, _ = struct.unpack_from("<IQ", frame, 1)
                topic, decoder = decoders[subscription]
                heard.messages.setdefault(topic, []).append(decoder(frame[13:]))
            elif frame[0] == TIME:
                heard.times.append(struct.unpack_from("<Q", frame, 1)[0])
    return heard


def listen(url: str, until: Callable[[Heard], bool], timeout: float = 60.0) -> Heard:
    """Connect to `url` and hear it until `until` says so, the server closes, or `timeout`."""
    return asyncio.run(_listen(url, until, timeout))
