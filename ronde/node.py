"""What every ronde node process shares: its zenoh session, declared resources, signals.

A node's zenoh callbacks only put work on one queue; the node's own loop takes it off and
drives its core, so a core never sees two threads. SIGTERM and SIGINT end the loop, and every
subscriber, queryable and the session are closed before the process exits.
"""

from __future__ import annotations

import functools
import queue
import signal
import sys
import threading
from collections.abc import Callable
from types import FrameType
from typing import Any

import zenoh

from ronde import wire
from ronde.bus import BusOptions, open_session

Handler = Callable[[bytes], None]


class Node:
    """A node's session, its work queue and its stop flag."""

    def __init__(self, name: str, robot: str, options: BusOptions) -> None:
        self.name = name
        self.keys = wire.Keys(robot)
        self.options = options
        self.stopping = threading.Event()
        self.work: queue.SimpleQueue[tuple[str, Handler, bytes]] = queue.SimpleQueue()
        self.rejected = 0
        self._session_cm: Any = None
        self.session: zenoh.Session | None = None
        self._declared: list[Any] = []
        self._publishers: dict[str, zenoh.Publisher] = {}

    def __enter__(self) -> Node:
        for sig in (signal.SIGTERM, signal.SIGINT):
            signal.signal(sig, self._on_signal)
        self._session_cm = open_session(self.options)
        self.session = self._session_cm.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        for resource in reversed(self._declared):
            resource.undeclare()
        for publisher in self._publishers.values():
            publisher.undeclare()
        self._declared.clear()
        self._publishers.clear()
        self._session_cm.__exit__(None, None, None)

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        self.stopping.set()

    def _session(self) -> zenoh.Session:
        if self.session is None:
            raise RuntimeError(f"node {self.name} used outside its `with` block")
        return self.session

    def subscribe(self, scope: str, handlers: dict[str, Handler]) -> None:
        """Queue samples on `scope` (a key, or a key expression such as `ronde/r1/sim/**`)
        for the handler of their key, run by the node's loop; a handler key ending in `/*`
        takes one more chunk.

        One subscriber covers the whole scope: zenoh hands one subscriber's samples over in
        the order each publisher sent them (two subscribers' callbacks may interleave), so
        a sim's sonar batch of a tick always comes before that tick's clock.
        """
        exact = {k: h for k, h in handlers.items() if not k.endswith("/*")}
        chunks = {k[:-1]: h for k, h in handlers.items() if k.endswith("/*")}

        def on_sample(sample: zenoh.Sample) -> None:
            key = str(sample.key_expr)
            handler = exact.get(key)
            if handler is None:
                prefix = key[: key.rfind("/") + 1]
                handler = chunks.get(prefix)
                if handler is None:
                    return
            self.work.put((key, handler, sample.payload.to_bytes()))

        subscriber = self._session().declare_subscriber(
            scope, on_sample, allowed_origin=zenoh.Locality.REMOTE
        )
        self._declared.append(subscriber)

    def tap(self, scope: str, handler: Callable[[str, bytes], None]) -> None:
        """Queue every sample on `scope`, from other sessions, for `handler(key, payload)`."""

        def on_sample(sample: zenoh.Sample) -> None:
            key = str(sample.key_expr)
            self.work.put((key, functools.partial(handler, key), sample.payload.to_bytes()))

        subscriber = self._session().declare_subscriber(
            scope, on_sample, allowed_origin=zenoh.Locality.REMOTE
        )
        self._declared.append(subscriber)

    def queryable(self, key: str, answer: Callable[[bytes], bytes]) -> None:
        """Answer queries on `key` from the zenoh thread, under the caller's own locking."""

        def on_query(query: zenoh.Query) -> None:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            query.reply(query.key_expr, answer(payload))

        self._declared.append(self._session().declare_queryable(key, on_query))

    def put(self, key: str, message: Any) -> bytes:
        """Publish `message` on `key`; the payload sent."""
        publisher = self._publishers.get(key)
        if publisher is None:
            publisher = self._publishers[key] = self._session().declare_publisher(
                key, congestion_control=zenoh.CongestionControl.BLOCK, express=True
            )
        payload = wire.encode(message)
        publisher.put(payload)
        return payload

    def get(self, key: str, payload: bytes, timeout: float) -> list[bytes]:
        replies = self._session().get(key, payload=payload, timeout=timeout)
        return [r.ok.payload.to_bytes() for r in replies if r.ok is not None]

    def run_once(self, timeout: float) -> bool:
        """Run one queued job, waiting up to `timeout` s; False when none came."""
        try:
            key, handler, payload = self.work.get(timeout=timeout)
        except queue.Empty:
            return False
        try:
            handler(payload)
        except ValueError as exc:
            self.rejected += 1
            print(f"{self.name}: rejected a message on {key}: {exc}", file=sys.stderr)
        return True

    def drain(self) -> None:
        """Run every job already queued."""
        while self.run_once(0.0):
            pass

    def spin(self) -> None:
        """Run queued jobs until SIGTERM or SIGINT."""
        while not self.stopping.is_set():
            self.run_once(0.05)

    def join_lockstep(self, via: str = "ack", every: int = 1) -> bool:
        """Register with the sim's lockstep clock, retrying until the sim answers or a stop."""
        join = wire.LockstepRequest(op="join", node=self.name, via=via, every=every)
        request = wire.encode(join)
        while not self.stopping.is_set():
            for payload in self.get(self.keys.lockstep, request, timeout=0.25):
                if wire.decode(payload, wire.Reply).ok:
                    return True
            self.stopping.wait(0.05)
        return False

    def leave_lockstep(self) -> None:
        request = wire.encode(wire.LockstepRequest(op="leave", node=self.name))
        self.get(self.keys.lockstep, request, timeout=0.25)

    def ack(self, tick: int) -> None:
        self.put(self.keys.ack(self.name), wire.Ack(node=self.name, tick=tick))
