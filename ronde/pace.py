"""A clock's pace on the wall clock: when the next instant of sim time is due at a speed
(times real time, 0 for as fast as it goes), paused or not, and the pause, resume and speed
changes of `sim/control` (docs/wire.md §4.8) that the sim and a replay carry out alike.
Pure: the caller gives the sim time and the wall time (monotonic s) of each question and
change; a change takes effect from the sim time it is made at, so pausing, resuming or
changing speed never makes the clock jump or catch up."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ronde import wire


@dataclass
class Pace:
    """How a clock is kept: `pacing` (wire.PACINGS), `speed` times real time (0: unpaced)."""

    pacing: str
    speed: float = 0.0
    paused: bool = False
    _wall: float | None = None  # the wall time the pace was last set at (None: not yet)
    _t: float = 0.0  # the sim time it was set at

    def start(self, t: float, wall: float) -> None:
        """The clock starts (or starts again) from sim time `t` at wall time `wall`."""
        self._wall, self._t = wall, t

    def wait(self, t: float, wall: float) -> float:
        """Wall s to wait, at `wall`, before sim time `t` is due (inf while paused; 0 when
        unpaced, or the first time asked)."""
        if self.paused:
            return math.inf
        if self.speed == 0.0:
            return 0.0
        if self._wall is None:
            self.start(t, wall)
        assert self._wall is not None
        return max(self._wall + (t - self._t) / self.speed - wall, 0.0)

    def control(self, request: wire.SimControl, t: float, wall: float) -> wire.SimPace:
        """Carry out a `sim/control` request made at sim time `t` and wall time `wall`;
        the pace after it (a request that is wrong changes nothing and says why)."""
        error = refusal(request, self.pacing)
        if error is not None:
            return self.answer(t, error)
        match request.op:
            case "pause":
                self.paused = True
            case "resume":
                self.paused = False
            case "speed":
                assert request.speed is not None
                self.speed = request.speed
        self.start(t, wall)
        return self.answer(t)

    def ask(self, payload: bytes, t: float, wall: float) -> bytes:
        """The answer to a `sim/control` query's payload (a SimControl), carried out."""
        try:
            request = wire.decode(payload, wire.SimControl)
        except wire.WireError as exc:
            return wire.encode(self.answer(t, str(exc)))
        return wire.encode(self.control(request, t, wall))

    def answer(self, t: float, error: str | None = None) -> wire.SimPace:
        return wire.SimPace(
            ok=error is None,
            error=error,
            pacing=self.pacing,
            paused=self.paused,
            speed=self.speed,
            t=t,
        )


def refusal(request: wire.SimControl, pacing: str | None = None) -> str | None:
    """What is wrong with a `sim/control` request, if anything (for a clock kept as
    `pacing`, when given: a realtime one refuses to go unpaced)."""
    if request.op not in wire.PACE_OPS:
        return f"SimControl.op: {request.op!r}, expected one of {', '.join(wire.PACE_OPS)}"
    if request.op != "speed":
        return None
    if request.speed is None:
        return "SimControl.speed: missing, expected a factor of real time (0: unpaced)"
    if request.speed == 0.0 and pacing == "realtime":
        return "SimControl.speed: 0, expected a positive factor: a realtime sim waits for nobody"
    return None
