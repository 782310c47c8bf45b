"""`ronde replay`: a recording published back onto zenoh with its timing, so that `ronde
watch`, a recorder or a viewer hear the run again. Each message goes out on its key, raw
as it was recorded, when its log time comes (divided by the rate; with no rate, as fast as
the network takes them). The replay waits until something subscribes to ronde's keys
before the first message, and until every session that was trying to connect has had its
next try, so that the watchers started before it miss nothing (or, when it shows the
replay in Foxglove too, until a Foxglove client subscribes). Whoever else follows the replay
(its console, its Foxglove server) is told each message as it goes out."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path

import zenoh

from ronde import wire
from ronde.bus import RETRY
from ronde.recording import read_recording

LINGER = 0.5  # s given to the last messages to leave before the session closes
JOINING = RETRY + 0.5  # s after it listens: those trying to connect have joined, subscribed


class Replay:
    """A recording and the session it is published on."""

    def __init__(self, session: zenoh.Session, path: Path) -> None:
        self.session = session
        self.path = path
        self.opened = time.monotonic()  # about when the session began to listen
        self._publishers: dict[str, zenoh.Publisher] = {}

    def wait_for_listener(
        self, stopping: threading.Event, viewer: threading.Event | None = None
    ) -> bool:
        """Wait until a subscriber hears some of ronde's keys (or `viewer` is set), and
        JOINING s have passed since the session opened; False if stopped first."""
        probe = self.session.declare_publisher(f"{wire.ROOT}/**")
        try:
            while not probe.matching_status.matching and not (viewer and viewer.is_set()):
                if stopping.wait(0.05):
                    return False
        finally:
            probe.undeclare()
        return not stopping.wait(max(self.opened + JOINING - time.monotonic(), 0.0))

    def _publisher(self, key: str) -> zenoh.Publisher:
        publisher = self._publishers.get(key)
        if publisher is None:
            publisher = self._publishers[key] = self.session.declare_publisher(
                key, congestion_control=zenoh.CongestionControl.BLOCK
            )
        return publisher

    def run(
        self,
        rate: float | None,
        stopping: threading.Event,
        heard: Callable[[str, bytes, float], None] = lambda key, payload, t: None,
    ) -> int:
        """Publish every message at its time (log time / rate; none: at once), telling
        `heard` each (key, payload, s since the recording's start) as it goes; how many
        were sent before the end or a stop."""
        sent = 0
        first: int | None = None
        began = time.monotonic()
        for key, payload, stamp in read_recording(self.path):
            first = stamp if first is None else first
            if rate is not None:
                delay = began + (stamp - first) / 1e9 / rate - time.monotonic()
                if delay > 0 and stopping.wait(delay):
                    break
            elif stopping.is_set():
                break
            self._publisher(key).put(payload)
            heard(key, payload, stamp / 1e9)
            sent += 1
        stopping.wait(LINGER)
        return sent

    def close(self) -> None:
        for publisher in self._publishers.values():
            publisher.undeclare()
