"""Behaviours one after another: the sequence composite, as py_trees has it (§2.2: a route
decomposed into the legs that make it up).

Each step steps the current child; when it is done the next one is stepped in the same
cycle, so no cycle is lost between them. The sequence fails when a child fails, with the
child's reason, and is done when the last child is. Stopping it stops the current child.
"""

from __future__ import annotations

import collections.abc

from ronde.supervisor.behaviours.behaviour import Behaviour, Observation, Status


class Sequence(Behaviour):
    """`children` in order; `current` is the index of the one running (or that failed)."""

    name = "sequence"

    def __init__(self, children: collections.abc.Sequence[Behaviour]) -> None:
        if not children:
            raise ValueError("a sequence needs at least one behaviour")
        super().__init__(children[0].reason)
        self.children = list(children)
        self.current = 0

    def update(self, obs: Observation) -> list[str]:
        commands: list[str] = []
        while self.status is Status.running:
            child = self.children[self.current]
            commands += child.step(obs)
            self.reason = child.reason
            if child.status is Status.failed:
                self.status = Status.failed
            elif child.status is Status.done:
                self.current += 1
                if self.current == len(self.children):
                    self.status = Status.done
            else:
                break
        return commands

    def stop(self, reason: str) -> list[str]:
        if self.status is not Status.running:
            return super().stop(reason)
        commands = self.children[self.current].stop(reason)
        self.status = Status.failed
        self.reason = reason
        return commands
