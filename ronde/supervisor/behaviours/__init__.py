"""The behaviour level (§2.1): pure behaviours that speak to the vehicle through its text
protocol. Each cycle a behaviour is given an Observation and returns commands to send;
every one has the lifecycle of `Behaviour`, moves as its MotionOptions say, and a Sequence
runs several in turn. The factory turns the rules' dispatches into behaviours."""

from ronde.motion import MotionOptions
from ronde.supervisor.behaviours.behaviour import Behaviour, Observation, Status
from ronde.supervisor.behaviours.follow_route import FollowRoute
from ronde.supervisor.behaviours.go_to import GoTo
from ronde.supervisor.behaviours.hold import Hold
from ronde.supervisor.behaviours.sequence import Sequence
from ronde.supervisor.behaviours.survey import Survey
from ronde.supervisor.behaviours.turn_to import TurnTo
from ronde.supervisor.behaviours.wait import Wait

__all__ = [
    "Behaviour",
    "FollowRoute",
    "GoTo",
    "Hold",
    "MotionOptions",
    "Observation",
    "Sequence",
    "Status",
    "Survey",
    "TurnTo",
    "Wait",
]
