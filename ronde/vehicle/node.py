"""The `vehicle` node: the standard vehicle controller on the bus.

Each encoder reading runs one controller cycle (80 ms of sim time) and publishes the pose
estimate and the wheel orders, which also acknowledge the tick to the sim's lockstep, and
the controller's events (`vehicle/events`). Text commands arrive on the `vehicle/cmd`
queryable and are answered with a JSON Reply.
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
        self.motors: wire.Motors | None = None
        self.pose: wire.Pose | None = None
        keys = node.keys
        node.subscribe(keys.encoders, {keys.encoders: self._on_encoders})
        node.queryable(keys.cmd, self._on_command)

    def _on_encoders(self, payload: bytes) -> None:
        encoders = wire.decode(payload, wire.Encoders)
        if encoders.t > self.last_t:
            self.last_t = encoders.t
            with self._lock:
                self.motors, self.pose = self.core.step(encoders)
                said, self.core.events = self.core.events, []
            for event in said:
                self.node.put(self.node.keys.vehicle_events, event)
        elif self.pose is not None:  # the sim's start-up announcement, repeated
            with self._lock:
                self.pose = self.core.pose
        if self.pose is not None and self.motors is not None:
            self.node.put(self.node.keys.pose, self.pose)
            self.node.put(self.node.keys.motors, self.motors)

    def _on_command(self, payload: bytes) -> bytes:
        with self._lock:
            return wire.encode(self.core.command(payload))

    def run(self) -> None:
        if not self.node.join_lockstep(via="motors"):
            return
        try:
            self.node.spin()
        finally:
            self.node.leave_lockstep()
