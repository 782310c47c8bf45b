"""Task files: every form of the grammar, and every mistake named by line and column."""

from __future__ import annotations

from pathlib import Path

import pytest

from ronde.demo import DEMO_BUILDING
from ronde.diagnostics import InvalidInput
from ronde.missions.taskfile import (
    Mission,
    Task,
    TaskKind,
    Window,
    _parser,
    _tables,
    check_against,
    load_mission,
    parse_mission,
)
from ronde.missions.times import format_time
from ronde.places.load import load_network
from ronde.places.model import Place, PlaceNetwork

from helpers import DATA

MISSIONS = DATA / "missions"
LAB = load_network(DEMO_BUILDING)
NIGHT = PlaceNetwork(
    name="night",
    places={"station": Place(x=0, y=0), "ward-a": Place(x=4, y=0), "ward-b": Place(x=4, y=3)},
    regions={"east-wing": ["ward-a", "ward-b"]},
)
VERBS = "expected one of: 'be at', 'survey', 'signal', got"


def errors(text: str, network: PlaceNetwork | None = None) -> list[str]:
    """The diagnostics of a task file that must not parse (or not name what `network` has),
    as printed."""
    with pytest.raises(InvalidInput) as caught:
        parse_mission(text, "m", network)
    return [str(diagnostic) for diagnostic in caught.value.diagnostics]


def only_task(text: str) -> Task:
    (task,) = parse_mission(text).tasks
    return task


def test_the_three_tasks_of_the_paper() -> None:
    text = (
        "be at door-a during 00:01:00-00:02:00\n"
        "survey east-wing during 00:02:00-00:06:00\n"
        "signal intruder within east-wing during 00:00:00-00:10:00\n"
    )
    assert parse_mission(text, "patrol") == Mission(
        "patrol",
        (
            Task(
                "t1",
                TaskKind.be_at,
                Window(60, 120),
                place="door-a",
                line=1,
                text="be at door-a during 00:01:00-00:02:00",
            ),
            Task(
                "t2",
                TaskKind.survey,
                Window(120, 360),
                region="east-wing",
                line=2,
                text="survey east-wing during 00:02:00-00:06:00",
            ),
            Task(
                "t3",
                TaskKind.signal,
                Window(0, 600),
                region="east-wing",
                event="intruder",
                line=3,
                text="signal intruder within east-wing during 00:00:00-00:10:00",
            ),
        ),
    )


@pytest.mark.parametrize(
    ("window", "start", "end"),
    [
        ("+90s-+2m", 90, 120),
        ("+1h-+1h30m", 3600, 5400),
        ("+1m30s-+2m", 90, 120),
        ("+1h2m3s-+2h", 3723, 7200),
        ("00:00:30-+1m", 30, 60),
        ("+0s-00:00:01", 0, 1),
        ("23:59:59-25:00:00", 86399, 90000),
        ("99:00:00-99:59:59", 356400, 359999),
        ("1:00:00-2:00:00", 3600, 7200),
        ("00:01:00 - 00:02:00", 60, 120),
    ],
)
def test_times_are_hh_mm_ss_or_offsets_from_the_mission_start(
    window: str, start: float, end: float
) -> None:
    assert only_task(f"be at a during {window}").window == Window(start, end)


def test_verbs_and_keywords_in_any_case() -> None:
    task = only_task("SIGNAL Intruder Within East-Wing During +1m-+2m")
    assert (task.kind, task.event, task.region) == (TaskKind.signal, "Intruder", "East-Wing")
    assert only_task("Be At hall DURING +1m-+2m").place == "hall"
    assert only_task("sUrVeY r1 during +1m-+2m").kind is TaskKind.survey


def test_names_are_letters_digits_underscores_and_dashes() -> None:
    assert only_task("be at office_2-b during +1m-+2m").place == "office_2-b"
    assert only_task("be at 42 during +1m-+2m").place == "42"
    # a keyword that does not come next is a name like any other
    assert only_task("be at at during +1m-+2m").place == "at"
    assert only_task("survey during-x during +1m-+2m").region == "during-x"


def test_comments_blank_lines_and_line_ends() -> None:
    text = (
        "# the morning round\r\n"
        "\r\n"
        "   be at hall during +1m-+2m   # trailing comment\r\n"
        "\t\n"
        "survey wing during +2m-+3m#touching\n"
        "# done"
    )
    mission = parse_mission(text)
    assert [(task.id, task.line) for task in mission.tasks] == [("t1", 3), ("t2", 5)]
    assert mission.tasks[0].text == "   be at hall during +1m-+2m   # trailing comment"
    assert mission.tasks[1].region == "wing"


def test_a_typo_in_the_verb_is_named_with_a_suggestion() -> None:
    assert errors("serve east-wing during 00:00:00-00:10:00") == [
        "m:1:1: expected one of: 'be at', 'survey', 'signal', got 'serve' (did you mean 'survey'?)"
    ]


@pytest.mark.parametrize(
    ("line", "error"),
    [
        ("bee at dock during +1m-+2m", f"m:1:1: {VERBS} 'bee' (did you mean 'be at'?)"),
        ("BEE at dock during +1m-+2m", f"m:1:1: {VERBS} 'BEE' (did you mean 'be at'?)"),
        ("beat dock during +1m-+2m", f"m:1:1: {VERBS} 'beat' (did you mean 'be at'?)"),
        ("surveil wing during +1m-+2m", f"m:1:1: {VERBS} 'surveil' (did you mean 'survey'?)"),
        ("surveyor wing during +1m-+2m", f"m:1:1: {VERBS} 'surveyor' (did you mean 'survey'?)"),
        (
            "signa intruder within wing during +1m-+2m",
            f"m:1:1: {VERBS} 'signa' (did you mean 'signal'?)",
        ),
        (
            "signalintruder within wing during +1m-+2m",
            f"m:1:1: {VERBS} 'signalintruder' (did you mean 'signal'?)",
        ),
        ("patrol wing during +1m-+2m", f"m:1:1: {VERBS} 'patrol'"),
    ],
)
def test_a_line_not_starting_with_a_verb_is_told_the_verbs_and_the_closest(
    line: str, error: str
) -> None:
    assert errors(line) == [error]


def test_a_verb_cut_short_is_told_the_word_it_lacks() -> None:
    assert errors("be a dock during +1m-+2m") == [
        "m:1:4: expected 'at', got 'a' (did you mean 'at'?)"
    ]


def test_a_keyword_run_into_the_next_word_is_not_that_keyword() -> None:
    assert errors("be atdock during +1m-+2m") == ["m:1:4: expected 'at', got 'atdock'"]
    assert errors("be at dock duringx +1m-+2m") == [
        "m:1:12: expected 'during', got 'duringx' (did you mean 'during'?)"
    ]
    assert errors("signal intruder withinx wing during +1m-+2m") == [
        "m:1:17: expected 'within', got 'withinx' (did you mean 'within'?)"
    ]


def test_names_that_begin_with_a_keyword() -> None:
    assert only_task("be at beach during +1m-+2m").place == "beach"
    assert only_task("survey signal-room during +1m-+2m").region == "signal-room"
    assert only_task("signal during-x within at-1 during +1m-+2m").event == "during-x"


def test_a_missing_event_name() -> None:
    assert errors("signal within east-wing during 00:00:00-00:10:00") == [
        "m:1:8: expected an event name (such as intruder), got 'within'"
    ]


def test_a_typo_in_a_keyword() -> None:
    assert errors("be at dock durin 00:01:00-00:02:00") == [
        "m:1:12: expected 'during', got 'durin' (did you mean 'during'?)"
    ]
    assert errors("be dock during 00:01:00-00:02:00") == ["m:1:4: expected 'at', got 'dock'"]


def test_a_task_cut_short_is_reported_just_after_its_last_word() -> None:
    assert errors("be at dock") == ["m:1:11: expected 'during', got the end of the line"]
    assert errors("be at dock during 00:01:00-") == [
        "m:1:28: expected one of: a time like 00:01:00, an offset like +90s,"
        " got the end of the line"
    ]


def test_what_may_follow_each_time() -> None:
    assert errors("be at dock during 00:01:00 00:02:00") == [
        "m:1:28: expected '-' between the start and end times, got '00:02:00'"
    ]
    assert errors("be at dock during 00:01:00-00:02:00 survey r during +1m-+2m") == [
        "m:1:37: expected the end of the task (one task per line), got 'survey'"
    ]


def test_a_malformed_time() -> None:
    assert errors("be at dock during 1:2-00:03:00") == [
        "m:1:19: expected one of: a time like 00:01:00, an offset like +90s, got '1:2'"
    ]


def test_minutes_and_seconds_out_of_range_name_their_field() -> None:
    assert errors("be at dock during 25:99:00-26:00:00") == [
        "m:1:22: minutes must be 00 to 59 in 25:99:00, got 99"
    ]
    assert errors("be at dock during 00:00:00-00:00:75") == [
        "m:1:34: seconds must be 00 to 59 in 00:00:75, got 75"
    ]
    assert errors("be at dock during 100:00:00-101:00:00") == [
        "m:1:19: hours must be 0 to 99 in 100:00:00, got 100",
        "m:1:29: hours must be 0 to 99 in 101:00:00, got 101",
    ]
    assert errors("be at dock during 00:1:00-00:02:00") == [
        "m:1:22: minutes must be 00 to 59 in 00:1:00, got 1"
    ]


def test_offset_units_in_order_each_once() -> None:
    assert errors("be at dock during +30s1m-+2m") == [
        "m:1:19: offset +30s1m: give hours, minutes and seconds at most once each,"
        " in that order (like +1h30m or +1m30s)"
    ]
    assert errors("be at dock during +1m1m-+3m") == [
        "m:1:19: offset +1m1m: give hours, minutes and seconds at most once each,"
        " in that order (like +1h30m or +1m30s)"
    ]


def test_an_end_before_its_start() -> None:
    assert errors("be at dock during 00:02:00-00:01:00") == [
        "m:1:28: the window ends at 00:01:00, not after its start 00:02:00"
    ]
    assert errors("be at dock during +1m-00:01:00") == [
        "m:1:23: the window ends at 00:01:00, not after its start 00:01:00"
    ]


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n   # and another\n"])
def test_an_empty_mission(text: str) -> None:
    assert errors(text) == [
        "m:1:1: empty mission: expected at least one task,"
        " such as 'be at PLACE during 00:01:00-00:02:00'"
    ]


def test_every_bad_line_is_reported_at_once() -> None:
    with pytest.raises(InvalidInput) as caught:
        load_mission(MISSIONS / "typos.mission")
    file = str(MISSIONS / "typos.mission")
    assert [str(d) for d in caught.value.diagnostics] == [
        f"{file}:2:1: expected one of: 'be at', 'survey', 'signal', got 'serve'"
        " (did you mean 'survey'?)",
        f"{file}:3:8: expected an event name (such as intruder), got 'within'",
        f"{file}:4:28: the window ends at 00:08:00, not after its start 00:09:00",
        f"{file}:5:22: minutes must be 00 to 59 in 25:99:00, got 99",
        f"{file}:6:12: expected 'during', got '00:09:00-00:10:00'",
    ]


def test_characters_outside_the_grammar() -> None:
    assert errors("be at dock during +1m-+2m !") == [
        "m:1:27: expected the end of the task (one task per line), got '!'"
    ]
    assert errors("be at dock during +1m-+2m\x00") == [
        "m:1:26: expected the end of the task (one task per line), got '\\x00'"
    ]
    assert errors("be at dóck during +1m-+2m") == ["m:1:8: expected 'during', got 'óck'"]


def test_a_task_file_on_disk(tmp_path: Path) -> None:
    mission = load_mission(MISSIONS / "patrol.mission")
    assert mission.file == str(MISSIONS / "patrol.mission")
    assert [(task.id, task.kind, task.line) for task in mission.tasks] == [
        ("t1", TaskKind.be_at, 2),
        ("t2", TaskKind.survey, 3),
        ("t3", TaskKind.signal, 5),
        ("t4", TaskKind.be_at, 6),
    ]
    bom = tmp_path / "bom.mission"
    bom.write_bytes(b"\xef\xbb\xbfbe at dock during +1m-+2m\n")
    assert load_mission(bom).tasks[0].place == "dock"


def test_unreadable_task_files(tmp_path: Path) -> None:
    with pytest.raises(InvalidInput, match="no such file"):
        load_mission(tmp_path / "missing.mission")
    binary = tmp_path / "binary.mission"
    binary.write_bytes(b"be at dock during +1m-+2m\nbe at \xff\n")
    with pytest.raises(InvalidInput) as caught:
        load_mission(binary)
    assert str(caught.value) == f"{binary}:2:7: not UTF-8 text: byte 0xff at byte offset 32"
    huge = tmp_path / "huge.mission"
    huge.write_text("# padding\n" * 200_000)
    with pytest.raises(InvalidInput, match="file too large"):
        load_mission(huge)
    with pytest.raises(InvalidInput, match="cannot read"):
        load_mission(tmp_path)


def test_unknown_places_and_regions_are_named_where_they_are_written() -> None:
    mission = load_mission(MISSIONS / "unknown.mission")
    with pytest.raises(InvalidInput) as caught:
        check_against(mission, LAB)
    file = mission.file
    assert [str(d) for d in caught.value.diagnostics] == [
        f"{file}:1:7: unknown place 'dok' (did you mean 'dock'?)",
        f"{file}:2:8: unknown region 'east-wng' (did you mean 'east-wing'?)",
        f"{file}:3:24: unknown region 'robotics-door': it is a place",
    ]


def test_a_region_where_a_place_belongs_and_the_other_way_round() -> None:
    text = "  be at west-wing during +1m-+2m\nsurvey dock during +2m-+3m\n"
    with pytest.raises(InvalidInput) as caught:
        check_against(parse_mission(text, "m"), LAB)
    assert [str(d) for d in caught.value.diagnostics] == [
        "m:1:9: unknown place 'west-wing': it is a region (did you mean 'survey west-wing'?)",
        "m:2:8: unknown region 'dock': it is a place (did you mean 'be at dock'?)",
    ]


def test_an_unknown_name_with_nothing_close_lists_some_known_ones() -> None:
    with pytest.raises(InvalidInput) as caught:
        check_against(parse_mission("be at zzz during +1m-+2m", "m"), LAB)
    assert str(caught.value) == (
        "m:1:7: unknown place 'zzz' (known: corridor-1, corridor-2, corridor-3,"
        " corridor-4, dock and 8 more)"
    )


def test_one_run_names_every_bad_line_and_the_unknown_names_of_the_others() -> None:
    file = MISSIONS / "night-typos.mission"
    with pytest.raises(InvalidInput) as caught:
        load_mission(file, NIGHT)
    assert [str(d) for d in caught.value.diagnostics] == [
        f"{file}:2:1: {VERBS} 'bee' (did you mean 'be at'?)",
        f"{file}:3:37: minutes must be 00 to 59 in 25:99:00, got 99",
        f"{file}:4:30: the window ends at 00:02:00, not after its start 00:05:00",
        f"{file}:5:7: unknown place 'statoin' (did you mean 'station'?)",
        f"{file}:6:24: unknown region 'east-wimg' (did you mean 'east-wing'?)",
    ]


def test_a_line_with_a_wrong_window_still_has_its_name_checked() -> None:
    text = (
        "be at statoin during 00:02:00-00:01:00\n"
        "survey east-wimg during 00:02:00-00:61:00\n"
        "signal intruder within ward-a during +1m1m-+3m\n"
    )
    assert errors(text, NIGHT) == [
        "m:1:7: unknown place 'statoin' (did you mean 'station'?)",
        "m:1:31: the window ends at 00:01:00, not after its start 00:02:00",
        "m:2:8: unknown region 'east-wimg' (did you mean 'east-wing'?)",
        "m:2:37: minutes must be 00 to 59 in 00:61:00, got 61",
        "m:3:24: unknown region 'ward-a': it is a place",
        "m:3:38: offset +1m1m: give hours, minutes and seconds at most once each,"
        " in that order (like +1h30m or +1m30s)",
    ]


def test_names_checked_while_parsing_are_those_check_against_refuses() -> None:
    mission = load_mission(MISSIONS / "unknown.mission")
    with pytest.raises(InvalidInput) as afterwards:
        check_against(mission, LAB)
    with pytest.raises(InvalidInput) as while_parsing:
        load_mission(MISSIONS / "unknown.mission", LAB)
    assert while_parsing.value.diagnostics == afterwards.value.diagnostics


def test_names_are_checked_only_against_a_network_given() -> None:
    text = (
        "be at station during +1m-+2m\n"
        "survey east-wing during +2m-+3m\n"
        "signal intruder within east-wing during +1m-+3m\n"
    )
    assert parse_mission(text, "m", NIGHT) == parse_mission(text, "m")
    assert only_task("be at nowhere during +1m-+2m").place == "nowhere"


def test_known_names_pass() -> None:
    check_against(load_mission(MISSIONS / "patrol.mission"), LAB)


@pytest.mark.parametrize(
    ("seconds", "text"),
    [
        (0, "00:00:00"),
        (62, "00:01:02"),
        (61.6, "00:01:02"),
        (3723, "01:02:03"),
        (360000, "100:00:00"),
    ],
)
def test_format_time(seconds: float, text: str) -> None:
    assert format_time(seconds) == text


@pytest.fixture
def fresh_parser():
    """The task grammar built anew for the test, and again after it."""
    _parser.cache_clear()
    yield
    _parser.cache_clear()


def test_the_grammars_tables_kept_in_the_cache_parse_as_built_ones(
    tmp_path, monkeypatch, fresh_parser
):
    text = "be at ward-a during 00:01:00-00:02:00\nsignal x within east-wing during +0s-+9m\n"
    bad = "be at ward-c during 00:01:00-00:02:00\nsurvey east-wing at 00:01:00\n"
    taken = tmp_path / "a-file"
    taken.write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(taken))  # no cache folder: built, not kept
    assert _tables() is False
    built, built_errors = parse_mission(text, "m", NIGHT), errors(bad, NIGHT)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    _parser.cache_clear()
    assert parse_mission(text, "m", NIGHT) == built  # built, and kept
    kept = tmp_path / "ronde" / "taskfile.lark.tables"
    assert kept.stat().st_size > 0
    _parser.cache_clear()
    assert parse_mission(text, "m", NIGHT) == built  # read from the cache
    assert errors(bad, NIGHT) == built_errors
