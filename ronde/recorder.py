"""How `ronde record` stamps what it hears: each sample's log time is its sim time (the `t`
it carries, else the last its robot's samples carried) on the wall clock of the moment that
robot's run was first heard, so a recording of a live network reads as a real date and
replays at the pace the robots lived it. When a robot's sim time goes back (its sim was
started again: a new run), its clock is set again, and the recorder asks the new run for
its description. Pure: it is given payloads and the wall time they were heard at."""

from __future__ import annotations

import msgspec

from ronde import wire

NEW_RUN = 1.0  # s: a robot's sim time going back by more than this is a new run


class _Timed(msgspec.Struct):
    t: float | None = None


_timed = msgspec.json.Decoder(_Timed)


def sim_time(payload: bytes) -> float | None:
    """The sim time a payload carries: its `t`, when it is a JSON object with one."""
    try:
        return _timed.decode(payload).t
    except msgspec.DecodeError:
        return None


class Stamps:
    """The log time of each sample heard, in seconds from the recording's start."""

    def __init__(self, start_ns: int) -> None:
        self.start = start_ns
        self.offsets: dict[str, float] = {}  # robot -> its sim time's 0 on the recording's
        self.last: dict[str, float] = {}  # robot -> the latest sim time it carried

    def stamp(self, key: str, payload: bytes, heard_ns: int) -> tuple[float, str | None]:
        """The sample's log time, and its robot when the sample begins a run of it."""
        now = (heard_ns - self.start) / 1e9
        parts = key.split("/")
        robot = parts[1] if len(parts) >= 4 and parts[0] == wire.ROOT else None
        t = sim_time(payload)
        if robot is None or t is None:
            if robot in self.offsets:
                return self.last[robot] + self.offsets[robot], None
            return now, None
        begins = robot not in self.offsets or t < self.last[robot] - NEW_RUN
        if begins:
            self.offsets[robot], self.last[robot] = now - t, t
        else:
            self.last[robot] = max(self.last[robot], t)
        return t + self.offsets[robot], robot if begins else None
