"""What every ronde node process shares: its zenoh session, declared resources, signals,
and a lockstep member's side of the sim's lockstep (docs/design.md §1.2).

A node's zenoh callbacks only put work on one queue; the node's own loop takes it off and
drives its core, so a core never sees two threads. SIGTERM and SIGINT end the loop, and every
subscriber, queryable and the session are closed before the process exits. A publisher
knows whether anything subscribes to its key (a zenoh matching listener), so what nobody
listens to need not be sent. The node counts, per key, the samples it put, those it
offered while nobody listened (not sent), and those it received, and says them on stderr
as one line of JSON when its session closes (`NAME (ROBOT): counted {...}`), for a run to
check that nothing was dropped between processes. A lockstep member joins the sim's
lockstep, naming its session (a join sent again when a reply is lost changes nothing),
takes one Batch on each of its ticks from the first the sim's reply names (one before it
was sent to a process this one replaces, and is refused) and answers each with one Ack;
it says on stderr when it joins and leaves, and leaves when the sim's clock ends (the
sim's liveliness token goes).
"""

from __future__ import annotations

import functools
import json
import math
import queue
import signal
import sys
import threading
from collections import Counter, deque
from collections.abc import Callable, Sequence
from types import FrameType
from typing import Any

import zenoh

from ronde import wire
from ronde.bus import BusOptions, open_session

Handler = Callable[[bytes], None]


def _nothing(payload: bytes) -> None:
    """A job that only wakes the node's loop."""


def _reply(query: zenoh.Query, answer: Callable[[bytes], bytes], payload: bytes) -> None:
    """Answer a query kept for the node's loop, and let it go (its final reply)."""
    try:
        query.reply(query.key_expr, answer(payload))
    finally:
        query.drop()


class Node:
    """A node's session, its work queue and its stop flag."""

    def __init__(
        self,
        name: str,
        robot: str,
        options: BusOptions,
        leave_with_clock: bool = True,
        says_counts: bool = True,
    ) -> None:
        """`leave_with_clock`: a lockstep member stops when the sim's clock ends (by hand);
        a run's members are stopped by the run instead, after it has asked them what it
        needs (the supervisor's explanation). `says_counts`: say what it counted when its
        session closes (a node does; a one-shot command need not)."""
        self.name = name
        self.says_counts = says_counts
        self.leave_with_clock = leave_with_clock
        self.keys = wire.Keys(robot)
        self.options = options
        self.stopping = threading.Event()
        self.work: queue.SimpleQueue[tuple[str, Handler, bytes]] = queue.SimpleQueue()
        self.rejected = 0
        self._session_cm: Any = None
        self.session: zenoh.Session | None = None
        self._declared: list[Any] = []
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._listeners: list[Any] = []
        self._matched: dict[str, bool] = {}  # whether a subscriber matches each publisher
        self.batches: deque[wire.Batch] = deque()
        self._batch_tick = -1  # the tick of the last batch taken
        self._first = 0  # the first tick whose batch is this process's (the join's reply)
        self._check_batch: Callable[[wire.Batch], None] | None = None
        self._clock_seen = False  # the sim's liveliness token was seen (its clock runs)
        self.sim_ended = False  # the token went: the sim's clock ended
        self.counted: dict[str, Counter[str]] = {  # per key: put, offered unheard, received
            what: Counter() for what in ("sent", "unsent", "received")
        }
        self._counting = threading.Lock()  # zenoh's threads count what is received
        # (what is put or offered, the node's loop alone counts: its one thread puts)

    def __enter__(self) -> Node:
        for sig in (signal.SIGTERM, signal.SIGINT):
            signal.signal(sig, self._on_signal)
        self._session_cm = open_session(self.options)
        self.session = self._session_cm.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        for resource in [*reversed(self._declared), *self._listeners]:
            resource.undeclare()
        for publisher in self._publishers.values():
            publisher.undeclare()
        self._declared.clear()
        self._listeners.clear()
        self._publishers.clear()
        self._session_cm.__exit__(None, None, None)
        if self.says_counts:
            self._say(f"counted {json.dumps(self.counted, sort_keys=True)}")

    def _received(self, key: str) -> None:
        with self._counting:
            self.counted["received"][key] += 1

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        self.stopping.set()
        self.work.put(("signal", _nothing, b""))  # wake the loop now (SimpleQueue: reentrant)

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
            self._received(key)
            self.work.put((key, handler, sample.payload.to_bytes()))

        subscriber = self._session().declare_subscriber(
            scope, on_sample, allowed_origin=zenoh.Locality.REMOTE
        )
        self._declared.append(subscriber)

    def tap(self, scope: str, handler: Callable[[str, bytes], None]) -> None:
        """Queue every sample on `scope`, from other sessions, for `handler(key, payload)`."""

        def on_sample(sample: zenoh.Sample) -> None:
            key = str(sample.key_expr)
            self._received(key)
            self.work.put((key, functools.partial(handler, key), sample.payload.to_bytes()))

        subscriber = self._session().declare_subscriber(
            scope, on_sample, allowed_origin=zenoh.Locality.REMOTE
        )
        self._declared.append(subscriber)

    def queryable(self, key: str, answer: Callable[[bytes], bytes], on_loop: bool = False) -> None:
        """Answer queries on `key` from the zenoh thread, under the caller's own locking;
        `on_loop`: from the node's loop instead, the zenoh thread only queueing each query
        (a query not answered by the time it times out gets no reply)."""

        def on_query(query: zenoh.Query) -> None:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            if on_loop:
                self.work.put((key, functools.partial(_reply, query, answer), payload))
            else:
                query.reply(query.key_expr, answer(payload))

        self._declared.append(self._session().declare_queryable(key, on_query))

    def publisher(self, key: str) -> zenoh.Publisher:
        """The node's publisher on `key`, declared on first use."""
        publisher = self._publishers.get(key)
        if publisher is None:
            publisher = self._publishers[key] = self._session().declare_publisher(
                key,
                congestion_control=zenoh.CongestionControl.BLOCK,
                express=True,
                allowed_destination=zenoh.Locality.REMOTE,  # its own subscribers hear others
            )
            self._matched[key] = publisher.matching_status.matching  # then kept by a listener

            def on_matching(status: zenoh.MatchingStatus) -> None:
                self._matched[key] = status.matching
                self.work.put((key, _nothing, b""))  # the node's loop looks again

            self._listeners.append(publisher.declare_matching_listener(on_matching))
        return publisher

    def heard(self, key: str) -> bool:
        """Whether anything subscribes to `key` (as far as this session knows yet)."""
        self.publisher(key)
        return self._matched[key]

    def put(self, key: str, message: Any) -> bytes:
        """Publish `message` on `key`; the payload sent."""
        payload = wire.encode(message)
        self.publisher(key).put(payload)
        self.counted["sent"][key] += 1
        return payload

    def offer(self, key: str, message: Any) -> bytes:
        """Publish `message` on `key` if anything subscribes to it; the payload either way."""
        payload = wire.encode(message)
        publisher = self._publishers.get(key) or self.publisher(key)
        heard = self._matched[key]
        if heard:
            publisher.put(payload)
        self.counted["sent" if heard else "unsent"][key] += 1
        return payload

    def peers(self) -> tuple[str, set[str]]:
        """This session's id, and the ids of the sessions linked to it."""
        info = self._session().info
        return str(info.zid()), {str(zid) for zid in info.peers_zid()}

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
        while not self.work.empty():  # one loop takes them: a job seen is there to take
            self.run_once(0.0)

    def spin(self) -> None:
        """Run queued jobs until SIGTERM or SIGINT."""
        while not self.stopping.is_set():
            self.run_once(0.05)

    def join_lockstep(
        self,
        every: int = 1,
        lag: int = 1,
        wants: Sequence[str] = (),
        ends: bool = False,
        via: str = "ack",
        check: Callable[[wire.Batch], None] | None = None,
    ) -> bool:
        """Join the sim's lockstep (wire.LockstepRequest), retrying until the sim answers or
        a stop (a repeated join from the same session changes nothing, so a reply lost
        costs nothing); a member (`via` "ack") first subscribes to its batches, each of them
        refused unless its tick follows the last one's, is not before the first tick the
        sim's reply names (an earlier one was sent to a process this one replaces), and
        `check` passes it."""
        if via == "ack":
            key = self.keys.batch(self.name)
            self._check_batch = check
            self.subscribe(key, {key: self._on_batch})
        join = wire.LockstepRequest(
            op="join",
            node=self.name,
            via=via,
            every=every,
            lag=lag,
            wants=list(wants),
            ends=ends,
            session=self.peers()[0],
        )
        request = wire.encode(join)
        while not self.stopping.is_set():
            for payload in self.get(self.keys.lockstep, request, timeout=0.25):
                reply = wire.decode(payload, wire.Reply)
                if not reply.ok:
                    raise wire.WireError(f"the sim refused {self.name}'s join: {reply.error}")
                self._first = reply.first or 0
                self._watch_clock()
                self._say("joined the sim's lockstep")
                return True
            self.stopping.wait(0.01)
        return False

    def _watch_clock(self) -> None:
        """Stop the node when the sim's clock ends: its liveliness token (Keys.alive) goes
        when its clock stops or its session closes, the sim's end either way."""

        def on_token(sample: zenoh.Sample) -> None:
            if sample.kind == zenoh.SampleKind.PUT:
                self._clock_seen = True
            elif self._clock_seen and self.leave_with_clock:
                self.sim_ended = True
                self.stopping.set()
                self.work.put(("sim-ended", _nothing, b""))

        token = (
            self._session().liveliness().declare_subscriber(self.keys.alive, on_token, history=True)
        )
        self._declared.append(token)

    def token(self, key: str) -> zenoh.LivelinessToken:
        """A liveliness token on `key`, held until undeclared or the session closes."""
        return self._session().liveliness().declare_token(key)

    def leave_lockstep(self) -> None:
        """Leave the sim's lockstep (there is nothing to tell a sim whose clock ended)."""
        if not self.sim_ended:
            leave = wire.LockstepRequest(op="leave", node=self.name, session=self.peers()[0])
            request = wire.encode(leave)
            self.get(self.keys.lockstep, request, timeout=0.25)
        self._say("left: the sim's clock ended" if self.sim_ended else "left the sim's lockstep")

    def _say(self, what: str) -> None:
        """One line on stderr about the node's life, naming it and its robot."""
        print(f"{self.name} ({self.keys.robot}): {what}", file=sys.stderr, flush=True)

    def _on_batch(self, payload: bytes) -> None:
        batch = wire.decode(payload, wire.Batch)
        if batch.tick < self._first:
            error = (
                f"Batch.tick: {batch.tick}, before {self._first}, the first tick of this "
                "process's (sent to the one it replaces)"
            )
            raise wire.WireError(error)
        if not (batch.tick > self._batch_tick and math.isfinite(batch.t)):
            error = f"Batch.tick: {batch.tick} at t = {batch.t}, expected after {self._batch_tick}"
            raise wire.WireError(error)
        if self._check_batch is not None:
            self._check_batch(batch)
        self._batch_tick = batch.tick
        self.batches.append(batch)

    def next_batch(self) -> wire.Batch | None:
        """The next batch from the sim, waiting for it; None on a stop, once the batches
        that came before it are taken (one may still wait in the queue when the sim's
        clock ends)."""
        while not self.batches:
            if self.stopping.is_set():
                self.drain()
                if not self.batches:
                    return None
                break
            self.run_once(0.05)
        return self.batches.popleft()

    def ack(self, tick: int, **reported: Any) -> None:
        """Answer the batch of `tick` with what wire.Ack carries: commands, percepts,
        events, alarms, wake, done."""
        self.put(self.keys.ack(self.name), wire.Ack(node=self.name, tick=tick, **reported))
