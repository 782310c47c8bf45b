"""Asking the vehicle controller: one text command on `vehicle/cmd`, its answer a wire.Reply.

Every process that commands the vehicle (the supervisor, perception, `ronde send`, the
script driver) does it through a VehicleClient on its node's session. `send` gives the
vehicle's Reply, ok or refused; when no answer comes within the timeout, or the answer is
not a Reply, it gives a NoAnswer saying so instead of raising, so the node that asked goes
on. A query that zenoh ends early without an answer (a session that has not yet found the
vehicle's queryable) is asked again until the timeout, unless the node is stopping.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

from ronde import wire
from ronde.node import Node

RETRY = 0.05  # s between queries that found no vehicle


@dataclass(frozen=True)
class NoAnswer:
    """No usable answer to `command`; `ok` is False as a refusal's is."""

    command: str
    error: str
    ok: Literal[False] = False


Answer = wire.Reply | NoAnswer


class VehicleClient:
    """Sends text commands to the vehicle of the node's robot."""

    def __init__(self, node: Node, timeout: float = 2.0) -> None:
        self.node = node
        self.timeout = timeout

    def send(self, command: str) -> Answer:
        """The vehicle's answer to one command, or a NoAnswer after `timeout` seconds."""
        key = self.node.keys.cmd
        deadline = time.monotonic() + self.timeout
        payloads = self.node.get(key, command.encode(), timeout=self.timeout)
        while not payloads:
            remaining = deadline - time.monotonic()
            if remaining <= RETRY or self.node.stopping.is_set():
                return NoAnswer(command, f"no vehicle answered on {key} within {self.timeout:g} s")
            time.sleep(RETRY)
            payloads = self.node.get(key, command.encode(), timeout=remaining - RETRY)
        try:
            return wire.decode(payloads[0], wire.Reply)
        except wire.WireError as exc:
            return NoAnswer(command, f"the answer on {key} is not a vehicle reply: {exc}")
