"""The Foxglove node: a live Foxglove WebSocket (the foxglove-sdk's server, protocol
`foxglove.websocket.v1`) on localhost, showing ronde's traffic as ronde.foxglove.scene
draws it.

`FoxgloveServer` is the server and the scene it is fed from: `take` logs what a key's payload makes,
each message stamped with the scene's start plus its sim time, the server's clock kept at
the latest (its Time capability), so that Foxglove shows the run's own date. The map goes
out as the server starts and again with the first message after a client subscribes to
it. `serve` feeds one from the bus, as a node of a run (`ronde run --foxglove`): it hears
the robots' poses, truths, sonar reports, model, events, alarms and plans; `ronde replay
--foxglove` feeds one from the recording it publishes.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, Any

import foxglove
from foxglove.websocket import Capability, ChannelView, Client, ServerListener

from ronde import wire
from ronde.bus import BusOptions
from ronde.foxglove.scene import MAP, Out, Scene, topics
from ronde.node import Node

if TYPE_CHECKING:
    from ronde.places.model import PlaceNetwork

HOST = "127.0.0.1"
PORT = 8765  # Foxglove's default connection string
HEARD = (  # what the viewer hears of each robot
    "vehicle/pose",
    "sim/truth",
    "sim/sonar",
    "sim/events",
    "perception/model",
    "perception/events",
    "supervisor/events",
    "supervisor/alarms",
    "supervisor/plan",
)


class _Listener(ServerListener):
    """Marks the map due again when a client subscribes to it (it is sent from the feeding
    thread, not the server's), and says that a client subscribed."""

    def __init__(self, live: FoxgloveServer) -> None:
        self.live = live

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        if channel.topic == MAP:
            self.live.map_due = True
        self.live.subscribed.set()


class FoxgloveServer:
    """A Foxglove WebSocket server on HOST:`port` (0: any free one) fed with the scene of
    `network` and `robots`, its sim times counted from `start_ns` (wall-clock ns since the
    epoch). Every channel is advertised from the start, so that a client subscribed before
    the traffic comes misses none of it."""

    def __init__(self, network: PlaceNetwork, robots: list[str], port: int, start_ns: int) -> None:
        self.scene = Scene(network, start_ns)
        self.subscribed = threading.Event()  # a client subscribed to a channel
        self.map_due = False
        self._context = foxglove.Context()
        self._channels: dict[str, foxglove.Channel] = {}
        self._latest = start_ns
        self.server = foxglove.start_server(
            name="ronde",
            host=HOST,
            port=port,
            capabilities=[Capability.Time],
            server_listener=_Listener(self),
            context=self._context,
        )
        for topic, kind in topics(robots).items():
            self._channels[topic] = self._channel(topic, kind)
        self.log(self.scene.map())

    @property
    def port(self) -> int:
        return self.server.port

    def take(self, key: str, payload: bytes) -> None:
        """Show one payload heard on `key` (and the map again, when it is due)."""
        if self.map_due:
            self.map_due = False
            self.log(self.scene.map())
        self.log(self.scene.take(key, payload))

    def log(self, messages: list[Out]) -> None:
        """Send Foxglove messages to the clients subscribed to their topics."""
        for topic, message, t in messages:
            channel = self._channels.get(topic)
            if channel is None:
                channel = self._channels[topic] = self._channel(topic, type(message))
            stamp = self.scene.start_ns + int(max(t, 0.0) * 1e9)
            channel.log(message.encode(), log_time=stamp)
            if stamp > self._latest:
                self._latest = stamp
                self.server.broadcast_time(stamp)

    def _channel(self, topic: str, kind: Any) -> foxglove.Channel:
        schema = kind.get_schema()
        return foxglove.Channel(
            topic, schema=schema, message_encoding=schema.encoding, context=self._context
        )

    def stop(self) -> None:
        self.server.stop()


def serve(
    network: PlaceNetwork, robots: list[str], port: int, options: BusOptions, start_ns: int
) -> None:
    """The Foxglove node's life: its server up and its session open, the robots' traffic
    shown until SIGTERM or SIGINT."""
    live = FoxgloveServer(network, robots, port, start_ns)
    try:
        with Node("foxglove", robots[0], options) as node:
            for robot in robots:
                for topic in HEARD:
                    node.tap(f"{wire.ROOT}/{robot}/{topic}", live.take)
            node.spin()
    finally:
        live.stop()
