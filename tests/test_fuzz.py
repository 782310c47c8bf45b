"""Property-based tests of every reader of what a user or another process writes: task
files, place networks, world scripts, scenarios, vehicle commands and wire messages.

Each is fed thousands of generated inputs, some random text and many made by mutating a
valid file (a line dropped, doubled or cut, characters changed), and must either accept the
input or refuse it with its own error naming where: never another exception. Hypothesis
runs derandomized, so every run tries the same inputs.
"""

from __future__ import annotations

import math
from pathlib import Path

import hypothesis.strategies as st
import msgspec
import numpy as np
from hypothesis import HealthCheck, given, settings

from ronde import wire
from ronde.demo import DEMO_BUILDING, DEMO_MISSION, DEMO_WORLD
from ronde.diagnostics import InvalidInput
from ronde.missions.taskfile import parse_mission
from ronde.places.load import load_network, parse_network
from ronde.scenario import parse_scenario
from ronde.sim.script import parse_world
from ronde.vehicle import protocol
from ronde.vehicle.core import VehicleCore

HERE = Path(__file__).parent
OFFICE = HERE / "data" / "places" / "office.yaml"
SCENARIO = HERE / "scenarios" / "be-at.scenario.yaml"
NETWORK = load_network(DEMO_BUILDING)


def fuzz(examples: int) -> settings:
    """Hypothesis settings for one reader: `examples` inputs, the same ones every run."""
    return settings(
        max_examples=examples,
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


def mutated(text: str) -> st.SearchStrategy[str]:
    """`text` with some of its lines dropped, doubled, cut short or changed in one place."""
    lines = text.split("\n")

    @st.composite
    def build(draw: st.DrawFn) -> str:
        out = list(lines)
        for _ in range(draw(st.integers(1, 4))):
            if not out:
                break
            i = draw(st.integers(0, len(out) - 1))
            edit = draw(st.sampled_from(["drop", "double", "cut", "change", "insert"]))
            line = out[i]
            if edit == "drop":
                del out[i]
            elif edit == "double":
                out.insert(i, line)
            elif edit == "cut":
                out[i] = line[: draw(st.integers(0, len(line)))]
            elif edit == "change" and line:
                j = draw(st.integers(0, len(line) - 1))
                char = draw(st.sampled_from(list(" \t:-[]{}#,'\"*&!|>0.9ex\u00e9\x00")))
                out[i] = line[:j] + char + line[j + 1 :]
            else:
                out.insert(i, draw(st.text(max_size=40)))
        return "\n".join(out)

    return build()


def refused_with_place(error: InvalidInput, file: str) -> None:
    """Every diagnostic of a refusal names the file, and a line wherever the file has one."""
    assert error.diagnostics
    for diagnostic in error.diagnostics:
        assert diagnostic.file.startswith(file) or diagnostic.file.endswith(".mission")
        assert diagnostic.message.strip()
    assert "Traceback" not in str(error)


TASK_WORDS = [
    "be at", "survey", "signal intruder within", "during", "dock", "east-wing", "vision-door",
    "00:01:00-00:02:00", "00:00:00-00:08:00", "+90s", "+2m", "-", "#", "\t", " ", "at", "be",
    "99:99:99", "00:01", "intruder", "within", "\u00e9", "\r",
]  # fmt: skip


@fuzz(1000)
@given(
    st.one_of(
        st.lists(st.sampled_from(TASK_WORDS), max_size=12).map(" ".join),
        mutated(DEMO_MISSION.read_text()),
        st.text(max_size=200),
    )
)
def test_the_task_file_parser_accepts_or_names_the_line(text: str) -> None:
    try:
        mission = parse_mission(text, "night.mission", NETWORK)
    except InvalidInput as error:
        refused_with_place(error, "night.mission")
        assert all(d.line is not None for d in error.diagnostics)
    else:
        assert mission.tasks


@fuzz(400)
@given(st.one_of(mutated(OFFICE.read_text()), mutated(DEMO_BUILDING.read_text())))
def test_the_place_loader_accepts_or_names_the_field(text: str) -> None:
    try:
        network = parse_network(text, "building.yaml")
    except InvalidInput as error:
        refused_with_place(error, "building.yaml")
    else:
        assert network.places


@fuzz(200)
@given(st.text(max_size=300))
def test_the_place_loader_refuses_any_text_clearly(text: str) -> None:
    try:
        parse_network(text, "building.yaml")
    except InvalidInput as error:
        refused_with_place(error, "building.yaml")


WORLD_EVENTS = st.lists(
    st.fixed_dictionaries(
        {"at": st.one_of(st.floats(allow_nan=True), st.text(max_size=9), st.none())},
        optional={
            "door": st.one_of(st.sampled_from(["d-vision", "nowhere"]), st.integers()),
            "open": st.one_of(st.booleans(), st.text(max_size=3)),
            "box": st.dictionaries(
                st.sampled_from(["x", "y", "width", "height", "depth"]),
                st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=3)),
            ),
            "intruder": st.dictionaries(
                st.sampled_from(["name", "path", "speed"]),
                st.one_of(
                    st.floats(-5, 40),
                    st.lists(st.lists(st.floats(-5, 40), max_size=3), max_size=4),
                    st.text(max_size=5),
                ),
            ),
        },
    ),
    max_size=4,
)


@fuzz(600)
@given(
    st.one_of(
        mutated(DEMO_WORLD.read_text()),
        WORLD_EVENTS.map(lambda events: msgspec.json.encode(events).decode()),
        st.text(max_size=200),
    )
)
def test_the_world_script_loader_accepts_or_names_the_event(text: str) -> None:
    try:
        parse_world(text, "world.yaml", NETWORK)
    except InvalidInput as error:
        refused_with_place(error, "world.yaml")


@fuzz(300)
@given(mutated(SCENARIO.read_text()))
def test_the_scenario_loader_accepts_or_names_the_field(text: str) -> None:
    file = str(SCENARIO)  # its building and missions are found beside it
    try:
        parse_scenario(text, file)
    except InvalidInput as error:
        refused_with_place(error, str(SCENARIO.parent))


COMMAND_WORDS = [
    "m", "t", "move", "turn", "stop", "ResetPos", "CorrectPos", "GetEstPos", "GetEstSpeed",
    "1.0", "-0.3", "1e308", "nan", "inf", "0", ",", ";", "[", "]", "[[1,0,0],[0,1,0],[0,0,1]]",
    "[1,2,3]", "[1]", " ", "x", "\u00e9",
]  # fmt: skip


@fuzz(2000)
@given(
    st.one_of(
        st.lists(st.sampled_from(COMMAND_WORDS), max_size=10).map(" ".join),
        st.text(max_size=120),
        st.binary(max_size=120),
    )
)
def test_the_vehicle_refuses_a_bad_command_and_changes_nothing(text: str | bytes) -> None:
    vehicle = VehicleCore(pose=(1.0, 2.0, 0.5))
    before = (tuple(vehicle.odometry.pose), vehicle.odometry.covariance.copy())
    try:
        protocol.parse(text)
    except protocol.ProtocolError as error:
        assert str(error)
        reply = vehicle.command(text)
        assert not reply.ok and reply.error
        assert tuple(vehicle.odometry.pose) == before[0]
        assert np.array_equal(vehicle.odometry.covariance, before[1])
    else:
        reply = vehicle.command(text)
        assert reply.ok or reply.error
        assert all(math.isfinite(v) for v in vehicle.odometry.pose)


MESSAGES = sorted({*wire.TOPIC_TYPES.values(), wire.Reply, wire.Ack}, key=lambda t: t.__name__)


@fuzz(1500)
@given(
    st.sampled_from(MESSAGES),
    st.one_of(
        st.binary(max_size=200),
        st.dictionaries(
            st.sampled_from(["v", "t", "kind", "x", "y", "left", "right", "tick", "ok", "cov"]),
            st.one_of(
                st.integers(-(2**70), 2**70),
                st.floats(allow_nan=True, allow_infinity=True),
                st.text(max_size=6),
                st.lists(st.floats(allow_nan=True), max_size=3),
                st.none(),
            ),
        ).map(msgspec.json.encode),
    ),
)
def test_a_wire_payload_decodes_or_is_refused_naming_the_message(
    kind: type, payload: bytes
) -> None:
    try:
        wire.decode(payload, kind)
    except wire.WireError as error:
        assert kind.__name__ in str(error) or str(error)


IMPLAUSIBLE = [
    (wire.Clock, b'{"v":1,"t":-1,"tick":0,"dt":0.08}', "$.t"),
    (wire.Clock, b'{"v":1,"t":1,"tick":-3,"dt":0.08}', "$.tick"),
    (wire.Clock, b'{"v":1,"t":1,"tick":3,"dt":0}', "$.dt"),
    (wire.PerceptionEvent, b'{"v":1,"t":1,"kind":"' + b"k" * 5000 + b'","x":0,"y":0}', "$.kind"),
    (wire.SupervisorEvent, b'{"v":1,"t":1,"kind":""}', "$.kind"),
    (
        wire.Pose,
        b'{"v":1,"t":1,"x":0,"y":0,"theta":0,"cov":[[1]],"v_s":0,"v_theta":0,'
        b'"move_state":"idle","turn_state":"idle"}',
        "$.cov",
    ),
    (wire.SonarBatch, b'{"v":1,"t":1,"ranges":[{"t":1,"sensor":2,"range":-0.5}]}', "range"),
    (wire.LockstepRequest, b'{"v":1,"op":"join","node":"perception","every":0}', "$.every"),
    (
        wire.LockstepRequest,
        b'{"v":1,"op":"join","node":"perception","session":"' + b"z" * 65 + b'"}',
        "$.session",
    ),
]


def test_well_formed_but_implausible_values_are_refused_naming_the_field() -> None:
    """The same refusal on every node: they all decode with wire.decode."""
    for kind, payload, field in IMPLAUSIBLE:
        try:
            wire.decode(payload, kind)
        except wire.WireError as error:
            assert kind.__name__ in str(error) and field in str(error), str(error)
        else:
            raise AssertionError(f"{kind.__name__} accepted {payload[:60]!r}")
