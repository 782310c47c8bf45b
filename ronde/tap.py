"""Hearing a network: the samples on some key expressions, handed from zenoh's threads to
one loop with the wall time each was heard at. A sample the loop only needs the latest of
(`keep_latest`) replaces the one before it on its key instead of queueing, so a slow loop
never falls behind a flood of high-rate topics. A tap may be given a `check` that every
`take` runs first (bus.Refusal's: it raises once the network refuses the session)."""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable

import zenoh

Heard = tuple[str, bytes, int]  # key, payload, wall ns


class Tap:
    """Subscribers on `scopes`, their samples queued (or kept latest) for `take`."""

    def __init__(
        self,
        session: zenoh.Session,
        scopes: list[str],
        keep_latest: Callable[[str, bytes], bool] | None = None,
        check: Callable[[], None] = lambda: None,
    ) -> None:
        # not a SimpleQueue: its get(timeout) interrupted by a signal past its deadline
        # waits forever (CPython 3.11), and the signal that stops a watcher comes while it waits
        self._queue: queue.Queue[Heard] = queue.Queue()
        self._latest: dict[str, Heard] = {}
        self._lock = threading.Lock()
        self._keep_latest = keep_latest
        self._check = check
        self._subscribers = [session.declare_subscriber(s, self._on_sample) for s in scopes]

    def _on_sample(self, sample: zenoh.Sample) -> None:
        key, payload = str(sample.key_expr), sample.payload.to_bytes()
        heard = (key, payload, time.time_ns())
        if self._keep_latest is not None and self._keep_latest(key, payload):
            with self._lock:
                self._latest[key] = heard
        else:
            self._queue.put(heard)

    def take(self, wait: float) -> list[Heard]:
        """The queued samples, waiting up to `wait` s for the first."""
        self._check()
        found = []
        try:
            found.append(self._queue.get(timeout=wait) if wait > 0 else self._queue.get_nowait())
            while True:
                found.append(self._queue.get_nowait())
        except queue.Empty:
            return found

    def latest(self) -> list[Heard]:
        """The latest sample of each key kept latest since the last call."""
        with self._lock:
            found, self._latest = list(self._latest.values()), {}
        return found

    def close(self) -> None:
        for subscriber in self._subscribers:
            subscriber.undeclare()
