"""Perception's kidnap watch: ring turns whose pose corrections fail their gate, several
in a row, make one "kidnap" event; a turn that passes again re-arms it."""

from __future__ import annotations

from ronde.perception.detection import GATED, KIDNAP_TURNS, KidnapWatch


def turns(watch: KidnapWatch, tests: list[tuple[int, int]]) -> list[tuple[int, dict]]:
    """Feed one (gated, passed) a ring turn; the turns that gave an event, with its detail."""
    told = []
    for turn, (gated, passed) in enumerate(tests):
        watch.tested(gated, passed)
        for event in watch.update(turn * 1.44, 1.0, 2.0):
            assert (event.kind, event.x, event.y) == ("kidnap", 1.0, 2.0)
            told.append((turn, event.detail))
    return told


def test_three_turns_out_of_gate_in_a_row_are_a_kidnap_told_once() -> None:
    assert (KIDNAP_TURNS, GATED) == (3, 3)
    watch = KidnapWatch()
    told = turns(watch, [(0, 12), (12, 0), (13, 1), (14, 0), (12, 2), (12, 0)])
    assert told == [(3, {"gated": 14, "passed": 0, "turns": 3})]


def test_a_turn_that_passes_again_breaks_the_run_and_rearms_the_watch() -> None:
    watch = KidnapWatch()
    tests = [(12, 0), (12, 0), (1, 10), (12, 0), (12, 0), (12, 0), (0, 9), (5, 1), (5, 1), (5, 1)]
    assert [turn for turn, _ in turns(watch, tests)] == [5, 9]


def test_few_or_outnumbered_failures_are_no_kidnap() -> None:
    watch = KidnapWatch()
    # two failures a turn (a consistent filter's rare misses), or failures outnumbered
    assert turns(watch, [(2, 0)] * 10 + [(4, 6)] * 10 + [(3, 3)] * 10) == []
