"""The `sim` node: publishes the simulated robot's sensors and the clock, applies wheel orders.

Lockstep (DESIGN §1): the sim advances a tick only when every registered node has
acknowledged the last tick it acts on (a member joins with its cadence, every n-th tick);
nodes join and leave on the `sim/lockstep` queryable. Before
the first tick the sim announces tick 0 (clock, encoders, truth) every 100 ms until every
expected node has joined and acknowledged it: an acknowledgement proves the member's
subscriptions reach the sim, so no member misses tick 1. A member silent for `lost_after`
wall seconds is dropped, so a crashed node cannot stall the world. With `realtime` set,
ticks are paced on the wall clock at that factor instead.

The sonar ring and the beacon sensor report every `report_every`-th tick (240 ms, the
perception cycle): one SonarBatch with every range fired since the last report and the
beacon sensor's latest BeaconBatch, both sent even when empty, so a listener knows that
nothing more is coming for that tick.

In lockstep the sim computes the next tick while the members work on the one it has just
published, and publishes it once they have acknowledged: wheel orders given on tick k drive
the wheels from tick k + 2 (an 80 ms actuation delay, as a motor bus has), and the world
runs on two cores instead of waiting for each round trip.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from ronde import wire
from ronde.node import Node
from ronde.recording import Recording
from ronde.sim.core import SimCore, TickOutput


@dataclass
class Lockstep:
    """Who must acknowledge which ticks, and what they have acknowledged."""

    expect: set[str]
    acked: dict[str, int] = field(default_factory=dict)
    every: dict[str, int] = field(default_factory=dict)
    waiting_since: float = 0.0

    def join(self, node: str, tick: int, every: int = 1) -> None:
        self.acked[node] = tick
        self.every[node] = every

    def leave(self, node: str) -> None:
        self.acked.pop(node, None)
        self.every.pop(node, None)

    def ack(self, node: str, tick: int) -> None:
        if node in self.acked:
            self.acked[node] = max(self.acked[node], tick)

    def gathered(self) -> bool:
        """Every expected member has joined and acknowledged the start-up tick."""
        return self.expect <= self.acked.keys() and all(t >= 0 for t in self.acked.values())

    def _due(self, node: str, tick: int) -> int:
        """The last tick up to `tick` that `node` must have acknowledged."""
        return tick - tick % self.every[node]

    def ready(self, tick: int) -> bool:
        return self.expect <= self.acked.keys() and all(
            t >= self._due(n, tick) for n, t in self.acked.items()
        )

    def laggards(self, tick: int) -> list[str]:
        return sorted(n for n, t in self.acked.items() if t < self._due(n, tick))


class SimNode:
    """Runs a SimCore on the bus."""

    def __init__(
        self,
        node: Node,
        core: SimCore,
        expect: set[str],
        realtime: float | None = None,
        duration: float | None = None,
        lost_after: float = 5.0,
        recording: Recording | None = None,
    ) -> None:
        self.node = node
        self.recording = recording
        self.core = core
        self.lockstep = Lockstep(expect=set(expect))
        self.realtime = realtime
        self.duration = duration
        self.lost_after = lost_after
        self.started = False
        self.shown = core.current().clock  # the last tick published: the one members are on
        self.ranges: list[wire.SonarRange] = []  # fired since the last sonar report
        self.via_motors: set[str] = set()
        keys = node.keys
        node.subscribe(keys.motors, {keys.motors: self._on_motors})
        node.subscribe(keys.doors, {keys.doors: self._on_door})
        node.subscribe(keys.acks, {keys.acks: self._on_ack})
        node.queryable(keys.lockstep, self._on_lockstep)
        if recording is not None:
            node.tap(keys.all, self._on_heard)

    def _on_heard(self, key: str, payload: bytes) -> None:
        if self.recording is not None:
            self.recording.add(key, payload, self.shown.t)

    def _on_motors(self, payload: bytes) -> None:
        order = wire.decode(payload, wire.Motors)
        if not (math.isfinite(order.left) and math.isfinite(order.right)):
            raise wire.WireError("Motors: left and right must be finite numbers")
        self.core.set_motors(order.left, order.right)
        if order.t >= self.shown.t - 1e-9:
            for member in self.via_motors:
                self.lockstep.ack(member, self.shown.tick)

    def _on_door(self, payload: bytes) -> None:
        command = wire.decode(payload, wire.DoorCommand)
        self.core.set_door(command.door, command.open)

    def _on_ack(self, payload: bytes) -> None:
        ack = wire.decode(payload, wire.Ack)
        self.lockstep.ack(ack.node, ack.tick)

    def _on_lockstep(self, payload: bytes) -> bytes:
        try:
            request = wire.decode(payload, wire.LockstepRequest)
        except wire.WireError as exc:
            return wire.encode(wire.Reply(ok=False, error=str(exc)))
        if request.op == "status":
            shown = self.shown
            return wire.encode(wire.Reply(ok=True, command="status", tick=shown.tick, t=shown.t))
        if request.op not in ("join", "leave"):
            error = f"LockstepRequest.op: {request.op!r}, expected 'join', 'leave' or 'status'"
            return wire.encode(wire.Reply(ok=False, error=error))
        if request.via not in ("ack", "motors"):
            error = f"LockstepRequest.via: {request.via!r}, expected 'ack' or 'motors'"
            return wire.encode(wire.Reply(ok=False, error=error))
        if not 1 <= request.every <= 1000:
            error = f"LockstepRequest.every: {request.every}, expected 1 to 1000 ticks"
            return wire.encode(wire.Reply(ok=False, error=error))
        self.node.work.put((self.node.keys.lockstep, self._apply_lockstep, payload))
        return wire.encode(wire.Reply(ok=True, command=request.op, tick=self.shown.tick))

    def _apply_lockstep(self, payload: bytes) -> None:
        request = wire.decode(payload, wire.LockstepRequest)
        if request.op == "join":
            tick = self.shown.tick if self.started else -1
            self.lockstep.join(request.node, tick, request.every)
            if request.via == "motors":
                self.via_motors.add(request.node)
        else:
            self.lockstep.leave(request.node)
            self.via_motors.discard(request.node)

    def _put(self, key: str, message: wire.Message) -> None:
        payload = self.node.put(key, message)
        if self.recording is not None:
            self.recording.add(key, payload, self.shown.t, checked=True)

    def _publish(self, out: TickOutput) -> None:
        """The tick's messages, encoders first (the vehicle's cycle starts on them), the
        clock last (a tick's batches and events come before its clock)."""
        self.shown = out.clock
        keys, put = self.node.keys, self._put
        put(keys.encoders, out.encoders)
        put(keys.truth, out.truth)
        self.ranges += out.sonar.ranges
        if out.clock.tick > 0 and out.clock.tick % self.core.robot.report_every == 0:
            put(keys.sonar, wire.SonarBatch(t=out.clock.t, ranges=self.ranges))
            self.ranges = []
            beacons = out.beacons or wire.BeaconBatch(t=out.clock.t, sightings=[])
            put(keys.beacons, beacons)
        for event in out.events:
            put(keys.sim_events, event)
        put(keys.clock, out.clock)

    def _drop_lost(self) -> None:
        now = time.monotonic()
        if now - self.lockstep.waiting_since < self.lost_after:
            return
        for lost in self.lockstep.laggards(self.shown.tick):
            self.lockstep.leave(lost)
            event = wire.SimEvent(t=self.shown.t, kind="node-lost", detail={"node": lost})
            self._put(self.node.keys.sim_events, event)

    def _wait_for_acks(self) -> bool:
        """Wait (bounded) for the acknowledgements of the tick published; True when the
        next may be."""
        tick = self.shown.tick
        self.lockstep.waiting_since = time.monotonic()
        while not self.node.stopping.is_set():
            self.node.drain()
            if self.lockstep.ready(tick):
                return True
            if not self.node.run_once(0.05):
                self._drop_lost()
        return False

    def _wait_for_members(self, announce_every: float = 0.1) -> bool:
        """Announce tick 0 until every expected node has acknowledged it; False if stopped."""
        announce = time.monotonic()
        while not self.node.stopping.is_set():
            self.node.drain()
            if self.lockstep.gathered():
                self.started = True
                return True
            if time.monotonic() >= announce:
                self._publish(self.core.current())
                announce = time.monotonic() + announce_every
            self.node.run_once(0.02)
        return False

    def _done(self) -> bool:
        stop = self.node.stopping.is_set()
        return stop or (self.duration is not None and self.shown.t >= self.duration - 1e-9)

    def run(self) -> None:
        """Tick until stopped or `duration` sim seconds have passed."""
        if not self._wait_for_members():
            return
        if self.realtime is not None:
            self._run_paced(self.realtime)
            return
        while not self._done():
            ahead = self.core.tick()  # while the members work on the tick shown
            if not self._wait_for_acks():
                break
            self._publish(ahead)

    def _run_paced(self, factor: float) -> None:
        """Tick on the wall clock at `factor` times real time; orders act on arrival."""
        start_wall, start_t = time.monotonic(), self.core.t
        while not self._done():
            self.node.drain()
            ahead = start_wall + (self.core.t - start_t) / factor - time.monotonic()
            if ahead > 0:
                self.node.stopping.wait(ahead)
                continue
            self._publish(self.core.tick())
