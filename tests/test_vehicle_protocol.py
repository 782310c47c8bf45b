"""The vehicle controller's text protocol (§4.2): parsing, abbreviations, refusals."""

from __future__ import annotations

import pytest

from ronde.vehicle.protocol import (
    MOVE_DEFAULTS,
    TURN_DEFAULTS,
    CorrectPos,
    GetEstPos,
    GetEstSpeed,
    Motion,
    Move,
    ProtocolError,
    ResetPos,
    Stop,
    Turn,
    fill,
    parse,
)

IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@pytest.mark.parametrize("word", ["m", "mo", "mov", "move", "M", "MOVE", "Mov"])
def test_every_abbreviation_of_move(word: str) -> None:
    assert parse(f"{word} 2, 0.5, 0.4") == Move(d=2.0, speed=0.5, accel=0.4)


@pytest.mark.parametrize("word", ["t", "tu", "tur", "turn", "T", "TURN", "tUrN"])
def test_every_abbreviation_of_turn(word: str) -> None:
    assert parse(f"{word} -45, 30, 60") == Turn(d=-45.0, speed=30.0, accel=60.0)


@pytest.mark.parametrize(
    ("text", "command"),
    [
        ("stop", Stop()),
        ("STOP", Stop()),
        ("Stop", Stop()),
        ("GetEstPos", GetEstPos()),
        ("getestpos", GetEstPos()),
        ("GETESTSPEED", GetEstSpeed()),
        ("GetEstSpeed", GetEstSpeed()),
        ("  stop  ", Stop()),
    ],
)
def test_commands_without_parameters(text: str, command: object) -> None:
    assert parse(text) == command


def test_parameters_are_optional_from_the_right() -> None:
    assert parse("m") == Move()
    assert parse("m 3") == Move(d=3.0)
    assert parse("m 3, 0.2") == Move(d=3.0, speed=0.2)
    assert parse("move -1.5,0.2,1e-1") == Move(d=-1.5, speed=0.2, accel=0.1)
    assert parse("t") == Turn()
    assert parse("t +10") == Turn(d=10.0)


def test_fill_keeps_the_last_values() -> None:
    last = Motion(d=4.0, speed=0.8, accel=0.6)
    assert fill(Move(), last) == last
    assert fill(Move(d=2.0), last) == Motion(d=2.0, speed=0.8, accel=0.6)
    assert fill(Move(d=2.0, speed=0.1), last) == Motion(d=2.0, speed=0.1, accel=0.6)
    assert fill(Turn(d=0.0), TURN_DEFAULTS) == Motion(d=0.0, speed=45.0, accel=45.0)


def test_initial_defaults() -> None:
    assert Motion(d=1.0, speed=0.3, accel=0.3) == MOVE_DEFAULTS
    assert Motion(d=90.0, speed=45.0, accel=45.0) == TURN_DEFAULTS


def test_correct_pos() -> None:
    command = parse("CorrectPos [0.1, 0, 0.01], [[0.5,0,0],[0,0.5,0],[0,0,0.5]]")
    assert command == CorrectPos(
        innovation=(0.1, 0.0, 0.01),
        gain=((0.5, 0.0, 0.0), (0.0, 0.5, 0.0), (0.0, 0.0, 0.5)),
    )
    assert parse("correctpos [1,2,3],[[1,0,0],[0,1,0],[0,0,1]]") == CorrectPos(
        innovation=(1.0, 2.0, 3.0), gain=IDENTITY
    )


def test_reset_pos_with_and_without_covariance() -> None:
    assert parse("ResetPos [1, 2, 0.5]") == ResetPos(pose=(1.0, 2.0, 0.5))
    assert parse("RESETPOS [1, 2, 0.5], [[1,0,0],[0,1,0],[0,0,1]]") == ResetPos(
        pose=(1.0, 2.0, 0.5), covariance=IDENTITY
    )


def test_bytes_are_utf8() -> None:
    assert parse(b"m 2") == Move(d=2.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty command: expected one of move, turn, stop"),
        ("   ", "empty command"),
        ("mvoe 1", "unknown command 'mvoe' (did you mean 'move'?)"),
        ("getestpose", "unknown command 'getestpose' (did you mean 'GetEstPos'?)"),
        ("fly", "unknown command 'fly': expected one of move, turn, stop, alive, GetEstPos"),
        ("moves 1", "unknown command 'moves'"),
        ("s", "unknown command 's'"),
        ("m 1, 0.3, 0.3, 1", "move takes at most 3 parameters (d, v, a), got 4"),
        ("m one", "move: parameter d = 'one' is not a number"),
        ("m 1 0.3", "move: parameter d = '1 0.3' is not a number"),
        ("m 1, fast", "move: parameter v = 'fast' is not a number"),
        ("m 1,", "move: parameter v is empty: expected a number"),
        ("m ,0.3", "move: parameter d is empty"),
        ("m 0x10", "parameter d = '0x10' is not a number"),
        ("m 1_0", "parameter d = '1_0' is not a number"),
        ("m nan", "move: parameter d = 'nan': expected a finite number"),
        ("m 1, inf", "move: parameter v = 'inf': expected a finite number"),
        ("t -Infinity", "turn: parameter d = '-Infinity': expected a finite number"),
        ("m 1e999", "move: parameter d = '1e999': expected a finite number"),
        ("m 101", "move: parameter d = '101' is out of range: expected |d| <= 100 m"),
        ("m -100.5", "expected |d| <= 100 m"),
        ("m 1, 0", "move: parameter v = '0' is out of range: expected 0 < v <= 1.5 m/s"),
        ("m 1, -0.3", "parameter v = '-0.3' is out of range"),
        ("m 1, 1.6", "expected 0 < v <= 1.5 m/s"),
        ("m 1, 0.3, 0", "parameter a = '0' is out of range: expected 0 < a <= 2 m/s^2"),
        ("m 1, 0.3, 2.5", "expected 0 < a <= 2 m/s^2"),
        ("t 3601", "turn: parameter d = '3601' is out of range: expected |d| <= 3600 deg"),
        ("t 90, 181", "expected 0 < v <= 180 deg/s"),
        ("t 90, 45, 361", "expected 0 < a <= 360 deg/s^2"),
        ("stop now", "stop takes no parameters, got 'now'"),
        ("GetEstPos 1", "GetEstPos takes no parameters"),
        ("GetEstSpeed x", "GetEstSpeed takes no parameters"),
        ("CorrectPos", "CorrectPos: parameter Y is missing: expected CorrectPos Y, K"),
        ("CorrectPos [0,0,0]", "CorrectPos: parameter K is missing"),
        ("CorrectPos [0,0], [[1,0,0],[0,1,0],[0,0,1]]", "parameter Y = [0, 0]: expected an"),
        ("CorrectPos [0,0,0], [[1,0],[0,1]]", "parameter K = [[1, 0], [0, 1]]: expected a 3x3"),
        ("CorrectPos [0,0,true], [[1,0,0],[0,1,0],[0,0,1]]", "parameter Y = [0, 0, true]"),
        ('CorrectPos [0,0,"1"], [[1,0,0],[0,1,0],[0,0,1]]', "expected an array of 3 finite"),
        ("CorrectPos [0,0,NaN], [[1,0,0],[0,1,0],[0,0,1]]", "NaN is not a finite number"),
        ("CorrectPos [0,0,1e999], [[1,0,0],[0,1,0],[0,0,1]]", "parameter Y = [0, 0, Infinity]"),
        ("CorrectPos [0,0,0], [[1,0,0],[0,1,0],[0,0,1]], [1]", "at most 2 parameters"),
        ("CorrectPos [0,0,0 [[1,0,0],[0,1,0],[0,0,1]]", "are not JSON arrays"),
        ("ResetPos", "ResetPos: parameter X is missing"),
        ("ResetPos [1, 2]", "ResetPos: parameter X = [1, 2]: expected an array of 3"),
        ("ResetPos [0,0,0], [[1,0,0],[0,1,0],[0,0,-1]]", "ResetPos: C must be positive definite"),
        ("ResetPos [0,0,0], [[1,0.5,0],[0,1,0],[0,0,1]]", "ResetPos: C must be symmetric"),
        ("ResetPos [0,0,0], [[1,2,0],[2,1,0],[0,0,1]]", "C must be positive definite"),
        ("ResetPos [0,0,0], [[0,0,0],[0,0,0],[0,0,0]]", "C must be positive definite"),
        ("m " + "1" * 600, "command of 602 characters exceeds 512"),
        ("m 1\n", "control character U+000A at column 4"),
        ("m\t1", "control character U+0009 at column 2"),
        ("stop\x00", "control character U+0000 at column 5"),
        ("m 1\u200b", "control character U+200B at column 4"),
    ],
)
def test_refusals_name_what_is_wrong(text: str, message: str) -> None:
    with pytest.raises(ProtocolError) as caught:
        parse(text)
    assert message in str(caught.value)


def test_non_utf8_bytes_are_refused() -> None:
    with pytest.raises(ProtocolError, match=r"not UTF-8 text: byte 0xff at offset 2"):
        parse(b"m \xff")


def test_protocol_error_is_a_value_error() -> None:
    assert issubclass(ProtocolError, ValueError)


def test_a_256_character_command_is_accepted() -> None:
    text = "m 1" + " " * 253
    assert len(text) == 256
    assert parse(text) == Move(d=1.0)
