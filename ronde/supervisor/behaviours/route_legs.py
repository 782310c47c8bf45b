"""A route goal's behaviour: the sequence of its stretches, knowing the leg it is on.

A route of places is cut into stretches travelled alike (a straight leg alone, consecutive
clothoid legs at one speed together), each a FollowRoute; RouteLegs runs them in sequence.
When one fails, the leg of its stretch nearest the robot is the route that was blocked,
which the rules raise the cost of and replan around (§2.2).
"""

from __future__ import annotations

from itertools import pairwise

from ronde.places.model import Point
from ronde.places.regions import distance_to_segment
from ronde.supervisor.behaviours.behaviour import Observation, Status
from ronde.supervisor.behaviours.follow_route import FollowRoute
from ronde.supervisor.behaviours.sequence import Sequence


class RouteLegs(Sequence):
    """`stretches`: the places of each stretch and its FollowRoute, in order; `positions`:
    where each place is. `leg` is the leg it failed on."""

    name = "follow-route"

    def __init__(
        self, stretches: list[tuple[list[str], FollowRoute]], positions: dict[str, Point]
    ) -> None:
        super().__init__([behaviour for _, behaviour in stretches])
        self.stretches = stretches
        self.leg: tuple[str, str] | None = None
        self._positions = positions

    def update(self, obs: Observation) -> list[str]:
        commands = super().update(obs)
        if self.status is Status.failed:
            self.leg = self._nearest_leg(self.stretches[self.current][0], (obs.x, obs.y))
        return commands

    def current_leg(self, at: Point) -> tuple[str, str] | None:
        """The leg of the stretch it is on nearest to `at`."""
        return self._nearest_leg(self.stretches[self.current][0], at)

    def _nearest_leg(self, places: list[str], at: Point) -> tuple[str, str] | None:
        legs = list(pairwise(places))
        if not legs:
            return None
        where = self._positions
        return min(legs, key=lambda leg: distance_to_segment(at, where[leg[0]], where[leg[1]]))
