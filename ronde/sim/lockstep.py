"""Conservative lockstep (docs/design.md §1.2): who gets a batch on which tick, and when the
sim may go on.

Each member declares its cadence n (`every`) and its lag L. It gets a batch on ticks n, 2n,
... or, when its last acknowledgement asked for one (`wake`), on that tick, or on the first
tick that perception events are waiting for it; never sooner than L ticks after its last
batch (n, for a lag longer than its cadence), so that its commands have taken effect before
it looks again (or, with the longer lag, so that it has batches outstanding one cadence
apart). Its commands computed on tick k take effect before the vehicle's cycle of tick
k + L, so the sim may run that cycle once every member has acknowledged every batch of a
tick <= k: it waits only for a member that falls behind. A perception event reported on
tick k by a member of lag L is forwarded from tick k + L on, the first tick by which the
sim is sure to have heard it, so that what a member is told does not depend on how fast
the others ran.

Pure bookkeeping: no clock, no I/O.
"""

from __future__ import annotations

import bisect
from collections import deque
from dataclasses import dataclass, field

from ronde import wire


@dataclass(order=True)
class Forwarded:
    """A perception event on its way to the members that want them."""

    at: int  # the first tick it may be forwarded on
    source: str
    seq: int
    event: wire.PerceptionEvent = field(compare=False)


@dataclass
class Member:
    """One member: what it declared and where it is."""

    name: str
    every: int = 1
    lag: int = 1
    wants: frozenset[str] = frozenset()
    ends: bool = False
    start: int = 0  # the first tick it may get a batch on
    pending: deque[int] = field(default_factory=deque)  # its batches not acknowledged yet
    last: int | None = None  # the tick of its last batch
    wake: int | None = None  # the tick its last acknowledgement asked for
    done_at: int | None = None  # once it said it is done, the tick that takes effect at, as
    # its commands would
    inbox: list[Forwarded] = field(default_factory=list)  # percepts on their way to it


class Lockstep:
    """The members of one robot's lockstep and the batches they owe."""

    def __init__(self) -> None:
        self.members: dict[str, Member] = {}

    def join(self, member: Member) -> None:
        """Add (or re-add) a member; it takes part from `member.start` on."""
        self.members[member.name] = member

    def leave(self, name: str) -> None:
        self.members.pop(name, None)

    def due(self, tick: int) -> list[Member]:
        """The members that get a batch on this tick, by name."""
        return [self.members[name] for name in sorted(self.members) if self._due(name, tick)]

    def _due(self, name: str, tick: int) -> bool:
        member = self.members[name]
        if tick < member.start or member.done_at is not None:
            return False
        if member.last is not None and tick < member.last + min(member.lag, member.every):
            return False
        if member.last is None and tick == member.start:
            return True
        if member.inbox and member.inbox[0].at <= tick:
            return True
        if member.wake is not None:
            return tick >= member.wake
        return tick % member.every == 0

    def sent(self, member: Member, tick: int) -> None:
        """A batch of `tick` went to the member."""
        member.pending.append(tick)
        member.last = tick
        member.wake = None

    def ready(self, tick: int) -> bool:
        """Whether the vehicle may cycle on `tick`: every batch whose commands take effect
        by then has been acknowledged."""
        return all(not m.pending or m.pending[0] + m.lag > tick for m in self.members.values())

    def laggards(self, tick: int) -> list[str]:
        """The members holding up the vehicle's cycle of `tick`."""
        return sorted(
            m.name for m in self.members.values() if m.pending and m.pending[0] + m.lag <= tick
        )

    def acked(self, ack: wire.Ack) -> Member:
        """Take a member's acknowledgement of its oldest batch: its wake, done and percepts.
        WireError (nothing changed) for one from no member or of no batch it owes."""
        member = self.members.get(ack.node)
        if member is None:
            raise wire.WireError(f"Ack.node: {ack.node!r} is not a lockstep member")
        if not member.pending or member.pending[0] != ack.tick:
            owed = member.pending[0] if member.pending else None
            raise wire.WireError(
                f"Ack.tick: {ack.tick}, expected {owed} (the oldest batch {ack.node} owes)"
            )
        member.pending.popleft()
        if not member.pending:
            member.wake = ack.wake
        member.done_at = ack.tick + member.lag if ack.done else None
        for seq, event in enumerate(ack.percepts):
            item = Forwarded(ack.tick + member.lag, member.name, seq, event)
            for other in self.members.values():
                if "percepts" in other.wants:
                    bisect.insort(other.inbox, item)
        return member

    def finished(self, tick: int) -> bool:
        """Whether every member whose end ends the run has said it is done (and one has),
        each by a tick at least its lag before `tick`, the last tick done: the first by which
        the sim is sure to have heard it, so that a run ends on the same tick however fast
        its members ran."""
        enders = [m for m in self.members.values() if m.ends]
        return bool(enders) and all(m.done_at is not None and m.done_at <= tick for m in enders)

    def percepts_for(self, member: Member, tick: int) -> list[wire.PerceptionEvent]:
        """The perception events forwarded to the member on this tick, once each, in the
        order of the ticks they may be forwarded from, then of who reported them."""
        count = bisect.bisect_right([f.at for f in member.inbox], tick)
        given, member.inbox[:] = member.inbox[:count], member.inbox[count:]
        return [f.event for f in given]
