"""Mission times (docs/files.md §3): seconds from the mission start, written as a clock time
(`00:01:30`, hours may pass 23) or an offset (`+90s`, `+2m`, `+1h30m`). Task files and world
scripts read them with `parse_time`; plans, reports and rules write them with `format_time`.
"""

from __future__ import annotations

import re

MAX_HOURS = 99
CLOCK = re.compile(r"\d+:\d+:\d+")  # hh:mm:ss, its fields checked by parse_time
OFFSET = re.compile(r"\+\d+[hms](\d+[hms])*")
UNITS = {"h": 3600, "m": 60, "s": 1}
CLOCK_FIELDS = (("hours", f"0 to {MAX_HOURS}"), ("minutes", "00 to 59"), ("seconds", "00 to 59"))


class TimeError(ValueError):
    """A time written wrong: each problem with how many characters into the time it is."""

    def __init__(self, problems: list[tuple[int, str]]) -> None:
        self.problems = problems
        super().__init__("; ".join(message for _, message in problems))


def is_time(text: str) -> bool:
    """Whether `text` has the form of a clock time or an offset (its fields unchecked)."""
    return bool(CLOCK.fullmatch(text) or OFFSET.fullmatch(text))


def parse_time(text: str) -> float:
    """Seconds from the mission start of a clock time or an offset; TimeError naming every
    field out of range, or the offset's units out of order."""
    if OFFSET.fullmatch(text):
        return _offset(text)
    if CLOCK.fullmatch(text):
        return _clock(text)
    raise TimeError([(0, f"expected a time like 00:01:30 or an offset like +90s, got {text!r}")])


def format_time(seconds: float) -> str:
    """Seconds from the mission start as hh:mm:ss, to the nearest second."""
    total = round(seconds)
    sign = "-" if total < 0 else ""
    hours, rest = divmod(abs(total), 3600)
    minutes, secs = divmod(rest, 60)
    return f"{sign}{hours:02d}:{minutes:02d}:{secs:02d}"


def _offset(text: str) -> float:
    parts = re.findall(r"(\d+)([hms])", text)
    units = [unit for _, unit in parts]
    if units != sorted(set(units), key="hms".index):
        message = (
            f"offset {text}: give hours, minutes and seconds at most once each,"
            " in that order (like +1h30m or +1m30s)"
        )
        raise TimeError([(0, message)])
    return float(sum(int(value) * UNITS[unit] for value, unit in parts))


def _clock(text: str) -> float:
    """hh:mm:ss: hours count from the mission start, so may pass 23; minutes and seconds are
    two digits."""
    fields = text.split(":")
    problems = []
    at = 0
    for (name, allowed), value in zip(CLOCK_FIELDS, fields, strict=True):
        fits = len(value) <= 2 if name == "hours" else len(value) == 2 and int(value) <= 59
        if not fits:
            problems.append((at, f"{name} must be {allowed} in {text}, got {value}"))
        at += len(value) + 1
    if problems:
        raise TimeError(problems)
    hours, minutes, secs = (int(value) for value in fields)
    return float(hours * 3600 + minutes * 60 + secs)
