"""The vehicle controller's text protocol (§4.2): command strings into typed commands, and
the writers of every command string ronde sends.

    m[ove] [d[, v[, a]]]     metres, m/s, m/s^2
    t[urn] [d[, v[, a]]]     degrees, deg/s, deg/s^2
    stop
    alive                    a supervisor's heartbeat
    GetEstPos
    GetEstSpeed
    CorrectPos Y, K          Y = [dx, dy, dtheta], K a 3x3 gain, JSON arrays
    ResetPos X[, C]          X = [x, y, theta] (radians), C a 3x3 covariance

Command words are case-insensitive. Move and turn parameters are optional from the right;
a missing one keeps its last value (`fill`). Anything malformed raises ProtocolError
naming the parameter, the offending text and what was expected.

The writers `move`, `turn`, `stop`, `alive`, `reset_pos` and `correct_pos` write what `parse`
reads back to the same values: a move or turn within MOVE_LIMITS or TURN_LIMITS (the
parser's limits, clipped to them) at DECIMALS decimals; a pose, covariance or correction
with every number exact (repr), which MAX_LENGTH leaves room for.
"""

from __future__ import annotations

import json
import math
import re
import unicodedata
from collections.abc import Sequence
from dataclasses import dataclass

import msgspec
import numpy as np

from ronde.diagnostics import did_you_mean
from ronde.vehicle.odometry import Matrix3, check_covariance

MAX_LENGTH = 512  # characters: a CorrectPos of 12 floats of 24 characters (repr) takes 320

NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
NON_FINITE = re.compile(r"[+-]?(nan|inf|infinity)", re.IGNORECASE)
ASCII_CONTROL = re.compile(r"[\x00-\x1f\x7f]")  # the ASCII characters of category Cc


class ProtocolError(ValueError):
    """A command string that is not a valid command."""


@dataclass(frozen=True)
class Motion:
    """The full parameters of a move (m, m/s, m/s^2) or a turn (deg, deg/s, deg/s^2)."""

    d: float
    speed: float
    accel: float


@dataclass(frozen=True)
class Move:
    """`m[ove] [d[, v[, a]]]`; None keeps the last value."""

    d: float | None = None
    speed: float | None = None
    accel: float | None = None


@dataclass(frozen=True)
class Turn:
    """`t[urn] [d[, v[, a]]]` in degrees; None keeps the last value."""

    d: float | None = None
    speed: float | None = None
    accel: float | None = None


@dataclass(frozen=True)
class Stop:
    pass


@dataclass(frozen=True)
class Alive:
    """A supervisor's heartbeat: it is there and has a mission."""


@dataclass(frozen=True)
class GetEstPos:
    pass


@dataclass(frozen=True)
class GetEstSpeed:
    pass


@dataclass(frozen=True)
class CorrectPos:
    """X := X + K Y; C := C - K C."""

    innovation: tuple[float, float, float]
    gain: Matrix3


@dataclass(frozen=True)
class ResetPos:
    """Set the pose (radians) and, when given, the covariance."""

    pose: tuple[float, float, float]
    covariance: Matrix3 | None = None


Command = Move | Turn | Stop | Alive | GetEstPos | GetEstSpeed | CorrectPos | ResetPos

MOVE_DEFAULTS = Motion(d=1.0, speed=0.3, accel=0.3)
TURN_DEFAULTS = Motion(d=90.0, speed=45.0, accel=45.0)


@dataclass(frozen=True)
class Limits:
    """What a move or a turn may ask, in its unit: |d| <= d, 0 < v <= speed, 0 < a <= accel."""

    unit: str
    d: float
    speed: float
    accel: float


MOVE_LIMITS = Limits(unit="m", d=100.0, speed=1.5, accel=2.0)
TURN_LIMITS = Limits(unit="deg", d=3600.0, speed=180.0, accel=360.0)
DECIMALS = 3  # a move or turn is written to the millimetre, the thousandth of a degree
MIN_RATE = 10.0**-DECIMALS  # the smallest speed or acceleration a move or turn is written with

Vector3 = tuple[float, float, float]
_CORRECTION = msgspec.json.Decoder(tuple[Vector3, tuple[Vector3, Vector3, Vector3]])  # finite

NAMES = ("move", "turn", "stop", "alive", "GetEstPos", "GetEstSpeed", "CorrectPos", "ResetPos")
_WORDS = {
    **{w: "move" for w in ("m", "mo", "mov", "move")},
    **{w: "turn" for w in ("t", "tu", "tur", "turn")},
    **{name.lower(): name for name in NAMES[2:]},
}


def fill(command: Move | Turn, last: Motion) -> Motion:
    """The command's parameters, a missing one taken from the last motion of its kind."""
    return Motion(
        d=last.d if command.d is None else command.d,
        speed=last.speed if command.speed is None else command.speed,
        accel=last.accel if command.accel is None else command.accel,
    )


def parse(text: str | bytes) -> Command:
    """The typed command of one command string; ProtocolError when it is not one."""
    line = _decode(text)
    word, _, rest = line.partition(" ")
    name = _WORDS.get(word.lower())
    if name is None:
        raise ProtocolError(_unknown(word))
    rest = rest.strip()
    if name in ("move", "turn"):
        return _motion(name, rest)
    if name == "CorrectPos":
        try:  # a well-formed correction, read at once (what perception sends every cycle)
            innovation, gain = _CORRECTION.decode(f"[{rest}]")
            return CorrectPos(innovation=innovation, gain=gain)
        except msgspec.DecodeError:
            pass  # read again below, to say what is wrong
        y, k = _arrays(name, rest, ("Y", "K"), required=2)
        return CorrectPos(innovation=_vector(name, "Y", y), gain=_matrix(name, "K", k))
    if name == "ResetPos":
        arrays = _arrays(name, rest, ("X", "C"), required=1)
        pose = _vector(name, "X", arrays[0])
        if len(arrays) == 1:
            return ResetPos(pose=pose)
        covariance = _matrix(name, "C", arrays[1])
        try:
            check_covariance(np.array(covariance), "C")
        except ValueError as exc:
            raise ProtocolError(f"{name}: {exc}, got {arrays[1]}") from None
        return ResetPos(pose=pose, covariance=covariance)
    if rest:
        raise ProtocolError(f"{name} takes no parameters, got {rest!r}")
    return {"stop": Stop, "alive": Alive, "GetEstPos": GetEstPos, "GetEstSpeed": GetEstSpeed}[
        name
    ]()


def _decode(text: str | bytes) -> str:
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ProtocolError(
                f"command is not UTF-8 text: byte {text[exc.start]:#04x} at offset {exc.start}"
            ) from None
    if len(text) > MAX_LENGTH:
        raise ProtocolError(f"command of {len(text)} characters exceeds {MAX_LENGTH}")
    printable_ascii = text.isascii() and ASCII_CONTROL.search(text) is None
    if not printable_ascii:  # printable ASCII needs no look at each character
        for column, char in enumerate(text, 1):
            if unicodedata.category(char) in ("Cc", "Cf"):
                raise ProtocolError(
                    f"control character U+{ord(char):04X} at column {column}: "
                    "a command is one line of printable text"
                )
    line = text.strip()
    if not line:
        raise ProtocolError(f"empty command: expected one of {', '.join(NAMES)}")
    return line


def _unknown(word: str) -> str:
    hint = did_you_mean(word.lower(), _WORDS, list_known=False, written=_WORDS)
    return f"unknown command {word!r}{hint}: expected one of {', '.join(NAMES)}"


def _motion(name: str, rest: str) -> Move | Turn:
    limits = MOVE_LIMITS if name == "move" else TURN_LIMITS
    texts = [part.strip() for part in rest.split(",")] if rest else []
    if len(texts) > 3:
        raise ProtocolError(
            f"{name} takes at most 3 parameters (d, v, a), got {len(texts)}: {rest!r}"
        )
    checks = (
        ("d", lambda d: abs(d) <= limits.d, f"|d| <= {limits.d:g} {limits.unit}"),
        ("v", lambda v: 0 < v <= limits.speed, f"0 < v <= {limits.speed:g} {limits.unit}/s"),
        ("a", lambda a: 0 < a <= limits.accel, f"0 < a <= {limits.accel:g} {limits.unit}/s^2"),
    )
    values: list[float | None] = [None, None, None]
    for i, text in enumerate(texts):
        param, within, expected = checks[i]
        value = _number(name, param, text)
        if not within(value):
            raise ProtocolError(
                f"{name}: parameter {param} = {text!r} is out of range: expected {expected}"
            )
        values[i] = value
    kind = Move if name == "move" else Turn
    return kind(d=values[0], speed=values[1], accel=values[2])


def _number(name: str, param: str, text: str) -> float:
    if not text:
        raise ProtocolError(f"{name}: parameter {param} is empty: expected a number")
    if NON_FINITE.fullmatch(text):
        raise ProtocolError(f"{name}: parameter {param} = {text!r}: expected a finite number")
    if not NUMBER.fullmatch(text):
        raise ProtocolError(
            f"{name}: parameter {param} = {text!r} is not a number "
            "(parameters are decimal numbers separated by commas)"
        )
    value = float(text)
    if not math.isfinite(value):
        raise ProtocolError(f"{name}: parameter {param} = {text!r}: expected a finite number")
    return value


def _reject_constant(token: str) -> float:
    raise ValueError(f"{token} is not a finite number")


def _arrays(name: str, rest: str, params: tuple[str, str], required: int) -> list[object]:
    usage = f"{name} {params[0]}, {params[1]}" + (" (C optional)" if required == 1 else "")
    if not rest:
        raise ProtocolError(f"{name}: parameter {params[0]} is missing: expected {usage}")
    try:
        arrays = json.loads(f"[{rest}]", parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise ProtocolError(
            f"{name}: parameters {rest!r} are not JSON arrays: {exc.msg} at column {exc.colno - 1}"
        ) from None
    except ValueError as exc:
        raise ProtocolError(f"{name}: parameters {rest!r}: {exc}") from None
    if len(arrays) < required:
        raise ProtocolError(f"{name}: parameter {params[1]} is missing: expected {usage}")
    if len(arrays) > 2:
        raise ProtocolError(f"{name} takes at most 2 parameters ({usage}), got {len(arrays)}")
    return arrays


def _is_number(value: object) -> bool:
    if not isinstance(value, int | float) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an integer too large for a float
        return False


def _vector(name: str, param: str, value: object) -> tuple[float, float, float]:
    if not (isinstance(value, list) and len(value) == 3 and all(map(_is_number, value))):
        raise ProtocolError(
            f"{name}: parameter {param} = {json.dumps(value)}: "
            "expected an array of 3 finite numbers"
        )
    x, y, z = value
    return float(x), float(y), float(z)


def _matrix(name: str, param: str, value: object) -> Matrix3:
    if not (
        isinstance(value, list)
        and len(value) == 3
        and all(isinstance(row, list) and len(row) == 3 for row in value)
        and all(_is_number(entry) for row in value for entry in row)
    ):
        raise ProtocolError(
            f"{name}: parameter {param} = {json.dumps(value)}: "
            "expected a 3x3 array of finite numbers, e.g. [[1,0,0],[0,1,0],[0,0,1]]"
        )
    a, b, c = (_vector(name, param, row) for row in value)
    return a, b, c


def move(d: float, speed: float, accel: float) -> str:
    """`m d, v, a`: move at most d metres (negative backwards) at v m/s, ramping at a m/s^2.

    Each value is clipped to MOVE_LIMITS (a distance beyond them is left for a later move,
    a rate kept at MIN_RATE at least); ValueError for one that is not finite."""
    return _write_motion("m", (d, speed, accel), MOVE_LIMITS)


def turn(d: float, speed: float, accel: float) -> str:
    """`t d, v, a`: turn at most d degrees (positive counter-clockwise) at v deg/s, ramping
    at a deg/s^2; clipped to TURN_LIMITS as `move` is to its own."""
    return _write_motion("t", (d, speed, accel), TURN_LIMITS)


def stop() -> str:
    """`stop`: stop both motions and hold position and heading."""
    return "stop"


def alive() -> str:
    """A supervisor's heartbeat."""
    return "alive"


def reset_pos(pose: Sequence[float], covariance: Sequence[Sequence[float]] | None = None) -> str:
    """`ResetPos X[, C]` at full precision: the pose (x, y, theta in radians) and, when
    given, its covariance; ValueError for a value the vehicle would refuse."""
    X = _write_vector("ResetPos", "X", pose)
    if covariance is None:
        return f"ResetPos {X}"
    C = _write_matrix("ResetPos", "C", covariance)
    try:
        check_covariance(np.array(covariance, dtype=float), "C")
    except ValueError as exc:
        raise ValueError(f"ResetPos: {exc}") from None
    return f"ResetPos {X},{C}"


def correct_pos(innovation: Sequence[float], gain: Sequence[Sequence[float]]) -> str:
    """`CorrectPos Y, K` (X += K Y, C := C - K C) with every number exact, so the vehicle
    applies the very correction computed; ValueError for a value that is not finite."""
    Y = _write_vector("CorrectPos", "Y", innovation)
    K = _write_matrix("CorrectPos", "K", gain)
    return f"CorrectPos {Y},{K}"


def _write_motion(word: str, values: tuple[float, float, float], limits: Limits) -> str:
    for param, value in zip("dva", values, strict=True):
        if not math.isfinite(value):
            raise ValueError(f"{word}: parameter {param} = {value!r}: expected a finite number")
    d, v, a = values
    d = min(max(d, -limits.d), limits.d)
    v = min(max(v, MIN_RATE), limits.speed)
    a = min(max(a, MIN_RATE), limits.accel)
    return f"{word} {d:.{DECIMALS}f}, {v:.{DECIMALS}f}, {a:.{DECIMALS}f}"


def _write_vector(name: str, param: str, values: Sequence[float]) -> str:
    """Three finite floats as a JSON array of numbers that read back to them exactly
    (repr)."""
    if len(values) != 3:
        raise ValueError(f"{name}: parameter {param} has {len(values)} numbers: expected 3")
    numbers = [float(v) for v in values]
    if not all(map(math.isfinite, numbers)):
        bad = next(v for v in numbers if not math.isfinite(v))
        raise ValueError(f"{name}: parameter {param} holds {bad!r}: expected finite numbers")
    return "[" + ",".join(map(repr, numbers)) + "]"


def _write_matrix(name: str, param: str, rows: Sequence[Sequence[float]]) -> str:
    if len(rows) != 3:
        raise ValueError(f"{name}: parameter {param} has {len(rows)} rows: expected 3x3")
    return "[" + ",".join(_write_vector(name, param, row) for row in rows) + "]"
