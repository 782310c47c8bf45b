"""The `vehicle` node: the standard vehicle controller on the bus.

Each encoder reading runs one controller cycle (80 ms of sim time), publishes the wheel
orders and the pose estimate; each clock tick is acknowledged for the sim's lockstep. Text
commands arrive on the `vehicle/cmd` queryable and are answered with a JSON Reply.
"""

from __future__ import annotations

import math
import threading

from ronde import wire
from ronde.node import Node
from ronde.vehicle.core import VehicleCore


class VehicleNode:
    """Runs a VehicleCore on the bus."""

    def __init__(self, node: Node, core: VehicleCore) -> None:
        self.node = node
        self.core = core
        self._lock = threading.Lock()
        self.last_t = -math.inf
        keys = node.keys
        node.subscribe(keys.sim, {keys.encoders: self._on_encoders, keys.clock: self._on_clock})
        node.queryable(keys.cmd, self._on_command)

    def _on_encoders(self, payload: bytes) -> None:
        encoders = wire.decode(payload, wire.Encoders)
        if encoders.t <= self.last_t:  # the sim's start-up announcement, repeated
            with self._lock:
                self.node.put(self.node.keys.pose, self.core.pose)
            return
        self.last_t = encoders.t
        with self._lock:
            motors, pose = self.core.step(encoders)
        self.node.put(self.node.keys.motors, motors)
        self.node.put(self.node.keys.pose, pose)

    def _on_clock(self, payload: bytes) -> None:
        self.node.ack(wire.decode(payload, wire.Clock).tick)

    def _on_command(self, payload: bytes) -> bytes:
        with self._lock:
            return wire.encode(self.core.command(payload))

    def run(self) -> None:
        if not self.node.join_lockstep():
            return
        try:
            self.node.spin()
        finally:
            self.node.leave_lockstep()
