"""`ronde replay`: a recording published back onto zenoh with its timing, so that `ronde
watch`, a recorder or a viewer hear the run again. Each message goes out on its key, raw
as it was recorded, when its log time comes (divided by the rate; with no rate, as fast as
the network takes them). The replay waits until something subscribes to ronde's keys
before the first message, and until every session that was trying to connect has had its
next try, so that the watchers started before it miss nothing (or, when it shows the
replay in Foxglove too, until a Foxglove client subscribes). Whoever else follows the replay
(its console, its Foxglove server) is told each message as it goes out. Like a sim, the
replay answers every robot's `sim/control` (pause, resume, speed: ronde.pace, its speed
the rate) and, for a recording of a run, the run's `run/description`, so that a viewer
shows and steers a replay as it does a run."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path

import zenoh

from ronde import wire
from ronde.bus import RETRY
from ronde.pace import Pace
from ronde.recording import read_recording

LINGER = 0.5  # s given to the last messages to leave before the session closes
JOINING = RETRY + 0.5  # s after it listens: those trying to connect have joined, subscribed


class Replay:
    """A recording and the session it is published on."""

    def __init__(
        self,
        session: zenoh.Session,
        path: Path,
        rate: float | None,
        described: dict[str, bytes] | None = None,
    ) -> None:
        """Published at `rate` times the recorded pace (None: at once); `described`: the
        run's description to answer on each of these robots' `run/description`."""
        self.session = session
        self.path = path
        self.opened = time.monotonic()  # about when the session began to listen
        self.pace = Pace("replay", rate or 0.0)
        self.t = 0.0  # s since the recording's start of the last message out
        self._lock = threading.Lock()  # the pace is changed from zenoh's threads
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._declared = [session.declare_queryable(wire.CONTROLS, self._on_control)]
        for key, description in (described or {}).items():
            self._declared.append(
                session.declare_queryable(
                    key, lambda query, told=description: query.reply(query.key_expr, told)
                )
            )

    def _on_control(self, query: zenoh.Query) -> None:
        payload = query.payload.to_bytes() if query.payload is not None else b""
        with self._lock:
            answer = self.pace.ask(payload, self.t, time.monotonic())
        query.reply(query.key_expr, answer)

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
        stopping: threading.Event,
        heard: Callable[[str, bytes, float], None] = lambda key, payload, t: None,
    ) -> int:
        """Publish every message at its time as the pace has it (paused, or at its speed
        times the recorded pace; 0: at once), telling `heard` each (key, payload, s since
        the recording's start) as it goes; how many were sent before the end or a stop."""
        sent = 0
        first: int | None = None
        with self._lock:
            self.pace.start(0.0, time.monotonic())
        for key, payload, stamp in read_recording(self.path):
            first = stamp if first is None else first
            t = (stamp - first) / 1e9
            if not self._due(t, stopping):
                break
            self._publisher(key).put(payload)
            heard(key, payload, stamp / 1e9)
            self.t = t
            sent += 1
        stopping.wait(LINGER)
        return sent

    def _due(self, t: float, stopping: threading.Event) -> bool:
        """Wait until the pace has `t` due; False on a stop."""
        while True:
            with self._lock:
                wait = self.pace.wait(t, time.monotonic())
            if wait <= 0.0:
                return not stopping.is_set()
            if stopping.wait(min(wait, 0.05)):
                return False

    def close(self) -> None:
        for declared in self._declared:
            declared.undeclare()
        for publisher in self._publishers.values():
            publisher.undeclare()
