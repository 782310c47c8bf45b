"""Behaviours on synthetic observation sequences: what each sends, and when."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import replace

import pytest

from ronde import wire
from ronde.motion import MotionOptions
from ronde.robot import RobotConfig
from ronde.supervisor import ahead
from ronde.supervisor.behaviours import (
    Behaviour,
    FollowRoute,
    GoTo,
    Hold,
    Observation,
    Status,
    Survey,
    TurnTo,
    Wait,
)
from ronde.supervisor.behaviours.clothoid_route import plan_runs
from ronde.supervisor.behaviours.go_to import translate_and_steer
from ronde.supervisor.behaviours.sequence import Sequence
from ronde.supervisor.clothoid import clothoid_turn, sharpness_for
from ronde.vehicle.protocol import MOVE_DEFAULTS, MOVE_LIMITS, TURN_DEFAULTS, TURN_LIMITS

COMMAND = re.compile(r"(?P<word>[mt]) (?P<d>-?\d+\.\d{3}), (?P<v>\d+\.\d{3}), (?P<a>\d+\.\d{3})")
LIMITS = {"m": (100.0, 1.5, 2.0), "t": (3600.0, 180.0, 360.0)}
HALF = MotionOptions(speed=0.5)


def valid(commands: list[str]) -> list[str]:
    """The commands, each checked against the text protocol and its limits."""
    for text in commands:
        if text == "stop":
            continue
        match = COMMAND.fullmatch(text)
        assert match, text
        d, v, a = (float(match[k]) for k in "dva")
        d_max, v_max, a_max = LIMITS[match["word"]]
        assert abs(d) <= d_max and 0 < v <= v_max and 0 < a <= a_max, text
    return commands


def parts(text: str) -> tuple[str, float, float, float]:
    match = COMMAND.fullmatch(text)
    assert match, text
    return match["word"], float(match["d"]), float(match["v"]), float(match["a"])


def obs(
    t: float = 0.0,
    x: float = 0.0,
    y: float = 0.0,
    theta: float = 0.0,
    v_s: float = 0.0,
    v_theta: float = 0.0,
    move_state: str = "HOLD",
    turn_state: str = "HOLD",
) -> Observation:
    return Observation(t, x, y, theta, v_s, v_theta, move_state, turn_state)


# --- the pieces -------------------------------------------------------------------------


def test_observation_from_a_published_pose() -> None:
    pose = wire.Pose(
        t=1.5,
        x=1.0,
        y=2.0,
        theta=0.3,
        cov=[[0.0] * 3] * 3,
        v_s=0.2,
        v_theta=-0.1,
        move_state="MOVE",
        turn_state="HOLD",
    )
    assert Observation.from_pose(pose) == Observation(1.5, 1.0, 2.0, 0.3, 0.2, -0.1, "MOVE", "HOLD")


# --- GoTo ---------------------------------------------------------------------------------


def test_go_to_turns_toward_the_target_first() -> None:
    go = GoTo(0.0, 2.0, MotionOptions(speed=0.5))
    assert valid(go.step(obs())) == ["t 90.000, 45.000, 45.000"]
    assert go.status is Status.running
    assert "turning 90°" in go.reason


def test_go_to_waits_for_the_turn_to_end_before_moving() -> None:
    go = GoTo(0.0, 2.0, MotionOptions(speed=0.5, accel=0.4))
    go.step(obs())
    assert go.step(obs(t=0.08)) == []  # the turn does not show yet
    assert go.step(obs(t=0.16, theta=0.01, v_theta=0.03, turn_state="ACCEL")) == []
    assert go.step(obs(t=1.0, theta=0.8, v_theta=0.78, turn_state="MOVE")) == []
    assert go.step(obs(t=2.0, theta=1.5, v_theta=0.1, turn_state="DECCEL")) == []
    assert go.step(obs(t=2.2, theta=math.pi / 2, v_theta=0.2)) == []  # held but still turning
    assert valid(go.step(obs(t=2.3, theta=math.pi / 2))) == ["m 2.000, 0.500, 0.400"]


def test_go_to_moves_at_once_when_already_facing_the_target() -> None:
    go = GoTo(3.0, 0.1, MotionOptions(speed=0.5))
    assert valid(go.step(obs())) == ["m 3.000, 0.500, 0.300"]


def test_go_to_refreshes_the_move_every_period() -> None:
    go = GoTo(10.0, 0.0, MotionOptions(speed=0.5, refresh=0.5))
    go.step(obs())
    cycles = [obs(t=0.08 * i, x=0.04 * i, v_s=0.5, move_state="MOVE") for i in range(1, 15)]
    sent = {round(o.t, 2): go.step(o) for o in cycles}
    assert [t for t, commands in sent.items() if commands] == [0.56, 1.12]  # seven cycles apart
    assert sent[0.56] == ["m 9.720, 0.500, 0.300"]  # what is left ahead at t = 0.56
    assert sent[1.12] == ["m 9.440, 0.500, 0.300"]


def test_go_to_corrects_its_heading_at_the_permissible_curvature() -> None:
    go = GoTo(10.0, 0.0, MotionOptions(speed=0.5, max_curvature=0.5))
    go.step(obs())
    drifting = obs(t=1.04, x=0.5, y=0.0, theta=math.radians(10.0), v_s=0.5, move_state="MOVE")
    commands = valid(go.step(drifting))
    assert len(commands) == 2 and commands[0].startswith("m ")
    word, angle, speed, accel = parts(commands[1])
    assert word == "t" and angle == pytest.approx(-10.0, abs=0.001)
    assert speed == pytest.approx(math.degrees(0.5 * 0.5), abs=0.001)  # omega = c_max v_s
    assert accel == 45.0


def test_go_to_heading_corrections_are_bounded_by_the_turn_speed() -> None:
    go = GoTo(10.0, 0.0, MotionOptions(speed=1.5, turn_speed=30.0, max_curvature=2.0))
    go.step(obs())
    commands = go.step(obs(t=1.04, x=1.0, theta=-0.2, v_s=1.5, move_state="MOVE"))
    assert parts(commands[1])[2] == 30.0


def test_go_to_does_not_steer_for_small_errors_or_close_to_the_target() -> None:
    go = GoTo(10.0, 0.0, MotionOptions(speed=0.5))
    go.step(obs())
    assert go.step(obs(t=1.04, x=0.5, theta=math.radians(1.0), v_s=0.5, move_state="MOVE")) == [
        "m 9.499, 0.500, 0.300"
    ]
    near = obs(t=2.08, x=9.7, y=0.05, theta=math.radians(-1.0), v_s=0.3, move_state="DECCEL")
    assert [c[0] for c in go.step(near)] == ["m"]  # 9.5° off, but 0.3 m away


def test_go_to_is_done_only_when_stopped_within_tolerance() -> None:
    go = GoTo(2.0, 0.0, MotionOptions(speed=0.5))
    go.step(obs())
    assert go.step(obs(t=0.5, x=1.9, v_s=0.1, move_state="DECCEL")) == []
    assert go.status is Status.running
    assert go.step(obs(t=0.9, x=1.95)) == []
    assert go.status is Status.done
    assert go.reason == "arrived at (2.00, 0.00)"
    assert go.step(obs(t=4.6, x=1.95)) == []


def test_go_to_aims_again_when_the_move_ends_beside_the_target() -> None:
    go = GoTo(2.0, 0.0, MotionOptions(speed=0.5))
    go.step(obs())
    go.step(obs(t=1.0, x=0.5, y=0.0, theta=0.2, v_s=0.5, move_state="MOVE"))
    commands = valid(go.step(obs(t=5.0, x=2.0, y=0.4, theta=0.2)))
    word, angle, _, _ = parts(commands[0])
    assert word == "t" and angle == pytest.approx(-90.0 - math.degrees(0.2), abs=0.01)


def test_go_to_stops_before_turning_when_moving() -> None:
    go = GoTo(-3.0, 0.0, MotionOptions(speed=0.5))
    assert go.step(obs(v_s=0.4, move_state="MOVE")) == ["stop"]
    assert go.step(obs(t=0.5, x=0.2, v_s=0.1, move_state="DECCEL")) == []
    assert valid(go.step(obs(t=1.0, x=0.3))) == ["t -180.000, 45.000, 45.000"]


def test_go_to_then_faces_the_heading() -> None:
    go = GoTo(1.0, 0.0, MotionOptions(speed=0.5), heading=math.radians(-45.0))
    go.step(obs())
    assert valid(go.step(obs(t=4.0, x=1.0))) == ["t -45.000, 45.000, 45.000"]
    assert go.status is Status.running
    assert go.step(obs(t=4.5, x=1.0, theta=-0.5, v_theta=-0.7, turn_state="MOVE")) == []
    assert go.step(obs(t=5.5, x=1.0, theta=math.radians(-45.0))) == []
    assert go.status is Status.done
    assert "facing -45°" in go.reason


def test_go_to_fails_without_progress() -> None:
    go = GoTo(5.0, 0.0, MotionOptions(speed=0.5))
    go.step(obs())
    for i in range(1, 30):
        go.step(obs(t=float(i), x=0.5, v_s=0.0, move_state="MOVE"))  # blocked, pushing
    assert go.status is Status.running
    assert go.step(obs(t=31.5, x=0.5, move_state="MOVE")) == ["stop"]
    assert go.status is Status.failed
    assert go.reason == "no progress toward (5.00, 0.00) for 30 s: still 4.50 m away"
    assert go.step(obs(t=32.5, x=0.5)) == []


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"speed": 2.0}, r"speed = 2.0: expected 0 < speed <= 1.5 m/s"),
        ({"speed": 0.0}, "speed"),
        ({"speed": 0.5, "accel": -1.0}, "accel"),
        ({"speed": 0.5, "turn_speed": 200.0}, "turn_speed"),
        ({"speed": 0.5, "tolerance": 0.0}, "tolerance"),
        ({"speed": 0.5, "refresh": math.inf}, "refresh"),
    ],
)
def test_go_to_refuses_bad_parameters(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        GoTo(1.0, 1.0, MotionOptions(**kwargs))


def test_go_to_refuses_a_heading_that_is_not_finite() -> None:
    with pytest.raises(ValueError, match="heading = nan: expected a finite number"):
        GoTo(1.0, 1.0, MotionOptions(speed=0.5), heading=math.nan)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("speed", 1.6, "speed = 1.6: expected 0 < speed <= 1.5 m/s"),
        ("speed", -0.1, "speed = -0.1: expected 0 < speed <= 1.5 m/s"),
        ("accel", 2.5, "accel = 2.5: expected 0 < accel <= 2 m/s^2"),
        ("accel", 0.0, "accel = 0.0: expected 0 < accel <= 2 m/s^2"),
        ("turn_speed", 181.0, "turn_speed = 181.0: expected 0 < turn_speed <= 180 deg/s"),
        ("turn_accel", math.nan, "turn_accel = nan: expected 0 < turn_accel <= 360 deg/s^2"),
        ("tolerance", -0.1, "tolerance = -0.1: expected a positive number of metres"),
        ("refresh", 0.0, "refresh = 0.0: expected a positive number of seconds"),
        ("max_curvature", math.inf, "max_curvature = inf: expected a positive number of rad/m"),
        ("timeout", -5.0, "timeout = -5.0: expected a positive number of seconds"),
    ],
)
def test_motion_options_name_a_bad_field_and_its_range(
    field: str, value: float, message: str
) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        MotionOptions(**{field: value})
    with pytest.raises(ValueError, match=re.escape(message)):
        replace(MotionOptions(), **{field: value})


def test_motion_options_move_as_the_vehicle_does_unless_told() -> None:
    motion = MotionOptions()
    assert (motion.speed, motion.accel) == (MOVE_DEFAULTS.speed, MOVE_DEFAULTS.accel)
    assert (motion.turn_speed, motion.turn_accel) == (TURN_DEFAULTS.speed, TURN_DEFAULTS.accel)
    limits = MotionOptions(speed=1.5, accel=2.0, turn_speed=180.0, turn_accel=360.0)
    assert limits.speed == MOVE_LIMITS.speed and limits.turn_accel == TURN_LIMITS.accel


def test_turn_to_turns_by_the_wrapped_error() -> None:
    face = TurnTo(math.radians(-170.0))
    assert face.step(obs(theta=math.radians(170.0))) == ["t 20.000, 45.000, 45.000"]
    assert face.step(obs(t=0.5, theta=math.radians(179.0), v_theta=0.5, turn_state="MOVE")) == []
    assert face.step(obs(t=1.0, theta=math.radians(190.5))) == []
    assert face.status is Status.done


# --- FollowRoute --------------------------------------------------------------------------


def test_straight_route_goes_to_each_point_in_turn() -> None:
    route = FollowRoute([(2.0, 0.0), (2.0, 2.0)], MotionOptions(speed=0.5))
    assert route.step(obs()) == ["m 2.000, 0.500, 0.300"]
    assert "point 1 of 2" in route.reason
    # At the first point and stopped: the second GoTo starts in the same cycle.
    assert valid(route.step(obs(t=6.0, x=2.0))) == ["t 90.000, 45.000, 45.000"]
    assert "point 2 of 2" in route.reason
    route.step(obs(t=8.0, x=2.0, theta=math.pi / 2))
    route.step(obs(t=14.0, x=2.0, y=2.0, theta=math.pi / 2))
    assert route.status is Status.done


def test_clothoid_route_moves_the_whole_run_and_turns_where_the_clothoid_begins() -> None:
    speed = 0.5
    route = FollowRoute([(4.0, 0.0), (4.0, 3.0)], MotionOptions(speed=speed), procedure="clothoid")
    corner = clothoid_turn(math.pi / 2, sharpness_for(math.radians(45.0), speed), 1.0)
    run_length = 4.0 + 3.0 - 2 * corner.tangent_length + corner.length
    word, d, _, _ = parts(route.step(obs())[0])
    assert word == "m" and d == pytest.approx(run_length, abs=0.001)
    begin = 4.0 - corner.tangent_length
    refresh = route.step(obs(t=7.92, x=begin - 0.2, v_s=speed, move_state="MOVE"))
    assert refresh == [f"m {run_length - (begin - 0.2):.3f}, 0.500, 0.300"]
    assert route.step(obs(t=8.0, x=begin - 0.05, v_s=speed, move_state="MOVE")) == []
    # Where the clothoid begins, a cycle ahead:
    commands = valid(route.step(obs(t=8.08, x=begin - 0.02, v_s=speed, move_state="MOVE")))
    word, angle, omega, alpha = parts(commands[0])
    assert (word, angle) == ("t", 90.0)
    assert omega == pytest.approx(math.degrees(corner.peak_curvature * speed), abs=0.001)
    assert alpha == pytest.approx(45.0, abs=0.001)  # k v_s^2 = the turn acceleration


def test_clothoid_route_aims_on_the_spot_before_its_run() -> None:
    route = FollowRoute([(0.0, 4.0), (3.0, 4.0)], MotionOptions(speed=0.5), procedure="clothoid")
    assert route.step(obs()) == ["t 90.000, 45.000, 45.000"]
    assert route.step(obs(t=1.0, theta=0.8, v_theta=0.7, turn_state="MOVE")) == []
    assert route.step(obs(t=2.5, theta=math.pi / 2))[0].startswith("m ")


def test_clothoid_runs_split_at_sharp_corners_and_drop_straight_ones() -> None:
    k = sharpness_for(math.radians(45.0), 0.5)
    points = [(0.1, 0.0), (2.0, 0.0), (4.0, 0.01), (4.0, 4.0), (0.0, 4.2), (4.0, 4.2)]
    runs = plan_runs((0.0, 0.0), points, k, 1.0, tolerance=0.15)
    assert [[leg.end for leg in run.legs] for run in runs] == [
        [(4.0, 0.01), (4.0, 4.0), (0.0, 4.2)],  # (0.1, 0) is the start, (2, 0) no corner
        [(4.0, 4.2)],  # after a 177° corner: stop, turn on the spot
    ]
    assert runs[0].legs[0].start == (0.0, 0.0)


def test_clothoid_turns_shrink_to_fit_short_legs() -> None:
    k = sharpness_for(math.radians(45.0), 0.5)
    (run,) = plan_runs((0.0, 0.0), [(1.0, 0.0), (1.0, 0.8), (3.0, 0.8)], k, 1.0, 0.15)
    assert [t.tangent_length for t in run.turns] == pytest.approx([0.4, 0.4])
    assert clothoid_turn(math.pi / 2, k, 1.0).tangent_length > 0.4


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: FollowRoute([], HALF), "at least one point"),
        (lambda: FollowRoute([(1.0, 0.0)], HALF, "follow-wall"), "procedure 'follow-wall'"),
        (lambda: FollowRoute([(1.0, 0.0)], replace(HALF, accel=3.0), "clothoid"), "accel"),
        (lambda: FollowRoute([(1.0, 0.0), (2.0, math.inf)], HALF, "clothoid"), "point 2 y = inf"),
    ],
)
def test_follow_route_refuses_bad_input(make: Callable[[], object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make()


# --- Hold, Survey, Wait -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Hold(1.0, 1.0, radius=0.0, until=5.0), "radius = 0.0"),
        (lambda: Hold(1.0, math.nan, radius=0.3, until=5.0), "y = nan"),
        (lambda: Hold(1.0, 1.0, 0.3, 5.0, MotionOptions(speed=3.0)), "speed = 3.0"),
        (lambda: Survey(motion=MotionOptions(turn_speed=0.0)), "speed = 0.0"),
        (lambda: Wait(until=math.nan), "until = nan"),
        (lambda: TurnTo(0.0, MotionOptions(turn_accel=400.0)), "turn_accel = 400.0"),
    ],
)
def test_bad_parameters_are_refused_naming_them(make: Callable[[], object], message: str) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        make()


def test_hold_stops_once_and_stays_quiet_inside_its_radius() -> None:
    hold = Hold(1.0, 1.0, radius=0.3, until=10.0)
    assert hold.step(obs(x=1.0, y=1.0)) == ["stop"]
    assert hold.step(obs(t=1.0, x=1.2, y=1.1)) == []
    assert hold.status is Status.running


def test_hold_goes_back_when_pushed_out_and_is_done_at_its_time() -> None:
    hold = Hold(1.0, 1.0, radius=0.3, until=10.0)
    hold.step(obs(x=1.0, y=1.0))
    assert valid(hold.step(obs(t=2.0, x=1.0, y=0.5))) == ["t 90.000, 45.000, 45.000"]
    assert hold.reason.startswith("returning to (1.00, 1.00)")
    assert hold.step(obs(t=10.0, x=1.0, y=0.6, theta=1.0, v_theta=0.5, turn_state="MOVE")) == [
        "stop"
    ]
    assert hold.status is Status.done


def test_a_resting_hold_rests_until_it_is_found_off_its_place_and_then_goes_back() -> None:
    hold = Hold(1.0, 1.0, radius=0.3, until=10.0, rests=True)
    assert hold.step(obs(x=1.0, y=1.0)) == ["stop"] and hold.resting
    # relocalized 1 m away while it rested: woken, it goes back, and steps every cycle
    assert valid(hold.step(obs(t=4.0, x=2.0, y=1.0))) == ["m -1.000, 0.300, 0.300"]  # backs up
    assert not hold.resting and not Hold(1.0, 1.0, radius=0.3, until=10.0).resting


def test_survey_turns_once_around() -> None:
    survey = Survey(motion=MotionOptions(turn_speed=30.0))
    assert survey.step(obs()) == ["t 360.000, 30.000, 45.000"]
    assert survey.step(obs(t=0.08)) == []
    assert survey.step(obs(t=5.0, theta=2.0, v_theta=0.5, turn_state="MOVE")) == []
    assert survey.status is Status.running
    assert survey.step(obs(t=14.0, theta=2 * math.pi)) == []
    assert survey.status is Status.done


def test_survey_without_a_turn_is_done_at_once() -> None:
    survey = Survey(turn=False)
    assert survey.status is Status.done
    assert survey.step(obs()) == []


def test_wait_stops_once_until_its_time() -> None:
    wait = Wait(until=3.0)
    assert wait.step(obs(t=1.0)) == ["stop"]
    assert wait.step(obs(t=2.0)) == []
    assert wait.status is Status.running
    assert wait.step(obs(t=3.0)) == []
    assert wait.status is Status.done


# --- the lifecycle and the sequence -------------------------------------------------------


class Counted(Behaviour):
    """A behaviour that counts its lifecycle calls and is done on its `cycles`-th update."""

    name = "counted"

    def __init__(self, cycles: int) -> None:
        super().__init__("counting")
        self.cycles = cycles
        self.starts = self.updates = 0

    def start(self, obs: Observation) -> list[str]:
        self.starts += 1
        return ["begin"]

    def update(self, obs: Observation) -> list[str]:
        self.updates += 1
        if self.updates == self.cycles:
            self.status = Status.done
        return [f"cycle {self.updates}"]


def test_a_behaviour_starts_on_its_first_step_and_does_nothing_once_over() -> None:
    counted = Counted(cycles=2)
    assert counted.step(obs()) == ["begin", "cycle 1"]
    assert counted.step(obs(t=1.0)) == ["cycle 2"]
    assert counted.status is Status.done
    assert counted.step(obs(t=2.0)) == []
    assert (counted.starts, counted.updates) == (1, 2)


def test_stopping_a_behaviour_fails_it_and_stops_the_vehicle() -> None:
    go = GoTo(5.0, 0.0, HALF)
    go.step(obs())
    assert go.stop("cancelled") == ["stop"]
    assert (go.status, go.reason) == (Status.failed, "cancelled")
    assert go.step(obs(t=1.0)) == []


def test_a_sequence_steps_the_next_child_in_the_cycle_the_last_ends() -> None:
    first, second, third = Wait(until=1.0), TurnTo(math.pi / 2), Wait(until=5.0)
    sequence = Sequence([first, second, third])
    assert sequence.step(obs()) == ["stop"]
    assert sequence.reason == "waiting until t = 1 s"
    assert sequence.step(obs(t=1.0)) == ["t 90.000, 45.000, 45.000"]
    assert (first.status, sequence.current) == (Status.done, 1)
    assert sequence.reason == "turning 90° to 90°"
    assert sequence.step(obs(t=3.0, theta=math.pi / 2)) == ["stop"]  # the last Wait begins
    assert sequence.current == 2 and sequence.status is Status.running
    assert sequence.step(obs(t=5.0, theta=math.pi / 2)) == []
    assert sequence.status is Status.done
    assert sequence.reason == "waited until t = 5 s"


def test_a_sequence_fails_with_its_childs_reason_and_goes_no_further() -> None:
    blocked, after = GoTo(5.0, 0.0, MotionOptions(timeout=2.0)), Wait(until=100.0)
    sequence = Sequence([blocked, after])
    sequence.step(obs())
    sequence.step(obs(t=1.0, move_state="MOVE"))
    assert sequence.step(obs(t=2.5, move_state="MOVE")) == ["stop"]
    assert sequence.status is Status.failed
    assert sequence.reason == "no progress toward (5.00, 0.00) for 2 s: still 5.00 m away"
    assert sequence.current == 0 and not after.started
    assert sequence.step(obs(t=3.0)) == []


def test_stopping_a_sequence_stops_its_current_child() -> None:
    first, second = Wait(until=10.0), Wait(until=20.0)
    sequence = Sequence([first, second])
    sequence.step(obs())
    assert sequence.stop("cancelled") == ["stop"]
    assert (sequence.status, sequence.reason) == (Status.failed, "cancelled")
    assert (first.status, first.reason) == (Status.failed, "cancelled")
    assert not second.started
    assert sequence.step(obs(t=11.0)) == []


def test_an_empty_sequence_is_refused() -> None:
    with pytest.raises(ValueError, match="a sequence needs at least one behaviour"):
        Sequence([])


def test_a_clothoid_route_to_where_it_stands_still_faces_its_heading() -> None:
    """Every point within tolerance of the start leaves no run to drive: the route is the
    GoTo to its end, turning to the heading over as many cycles as that takes."""
    route = FollowRoute([(0.05, 0.0)], HALF, "clothoid", heading=math.pi / 2)
    assert route.step(obs()) == ["t 90.000, 45.000, 45.000"]
    assert route.step(obs(t=1.0, theta=0.8, v_theta=0.7, turn_state="MOVE")) == []
    assert route.step(obs(t=3.0, theta=math.pi / 2)) == []
    assert route.status is Status.done


def test_a_move_hemmed_in_goes_no_further_than_its_room_no_faster_than_it_can_stop() -> None:
    motion = MotionOptions(speed=0.5, accel=0.3)
    assert translate_and_steer(5.0, None, 0.0, motion, room=None) == ["m 5.000, 0.500, 0.300"]
    assert translate_and_steer(5.0, None, 0.0, motion, room=2.0) == ["m 2.000, 0.500, 0.300"]
    # at 0.2 m/s it runs on 8 cm before the move takes effect; from 0.263 m/s it stops in 22 cm
    assert translate_and_steer(5.0, None, 0.2, motion, room=0.3) == ["m 0.220, 0.263, 0.300"]
    assert translate_and_steer(5.0, None, 0.3, motion, room=-0.1) == ["stop"]
    assert translate_and_steer(5.0, None, 0.0, motion, room=-0.1) == []  # it stands: it waits
    assert translate_and_steer(-1.0, None, 0.0, motion, room=-0.1) == []  # behind: no move
    for room in (0.05, 0.5, 3.0):
        v = ahead.stopping_speed(room, 0.3)
        assert v * ahead.LATENCY + v**2 / (2 * 0.3) == pytest.approx(room)
    assert ahead.stopping_speed(0.0, 0.3) == 0.0


def test_the_room_is_the_free_distance_less_the_front_and_the_stop_margin() -> None:
    robot = RobotConfig()
    answer = wire.FreeDistance(t=1.0, distance=3.0, blocked_by=4)
    assert ahead.room(answer, robot) == pytest.approx(3.0 - 0.9 - ahead.STOP_MARGIN)
    obs = Observation(1.0, 2.0, 3.0, 0.5, 0.4, 0.0, "MOVE", "HOLD")
    asked = ahead.query(obs, robot, at=0.8)
    assert (asked.x, asked.y, asked.theta, asked.width, asked.at) == (2.0, 3.0, 0.5, 1.0, 0.8)
    assert asked.obstacles_only and asked.reach == ahead.REACH
