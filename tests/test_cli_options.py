"""The command line before the commands read it: an option whose value may be left out."""

from __future__ import annotations

import pytest

from ronde.cli.options import with_optional_values

FILLED = {
    "last": (["run", "--realtime"], ["run", "--realtime", "1"]),
    "before an option": (
        ["run", "--realtime", "--out", "x"],
        ["run", "--realtime", "1", "--out", "x"],
    ),
    "before the mission": (
        ["run", "--realtime", "m.mission"],
        ["run", "--realtime", "1", "m.mission"],
    ),
    "given": (["run", "--realtime", "2.5", "m"], ["run", "--realtime", "2.5", "m"]),
    "given negative (refused later)": (["sim", "--realtime", "-1"], ["sim", "--realtime", "-1"]),
    "given with =": (["run", "--realtime=3"], ["run", "--realtime=3"]),
    "after --": (["send", "--", "--realtime"], ["send", "--", "--realtime"]),
}


@pytest.mark.parametrize(("given", "read"), FILLED.values(), ids=FILLED.keys())
def test_a_realtime_factor_left_out_is_1(given: list[str], read: list[str]) -> None:
    assert with_optional_values(given) == read
