"""Following a route through a list of points by the route's procedure (§2.2).

"straight" goes to each point in turn with a GoTo, stopping at each; "clothoid" keeps
moving through the corners, each turned on a clothoid pair (§4.9, see clothoid_route).
"""

from __future__ import annotations

from ronde.checks import check_finite
from ronde.motion import DEFAULT_MOTION, MotionOptions
from ronde.supervisor.behaviours.behaviour import Behaviour, Observation, Status, at
from ronde.supervisor.behaviours.clothoid_route import ClothoidRoute, Point
from ronde.supervisor.behaviours.go_to import GoTo
from ronde.supervisor.behaviours.sequence import Sequence

PROCEDURES = ("straight", "clothoid")


class StraightRoute(Sequence):
    """The straight procedure: a sequence of GoTos, one to each point in turn."""

    name = "follow-route"

    def __init__(self, goals: list[GoTo]) -> None:
        super().__init__(goals)
        self.reason = f"following a route of {len(goals)} points"
        self.end = goals[-1]

    def update(self, obs: Observation) -> list[str]:
        commands = super().update(obs)
        if self.status is Status.done:
            self.reason = f"route done at {at(self.end.x, self.end.y)}"
        else:
            self.reason = f"point {self.current + 1} of {len(self.children)}: {self.reason}"
        return commands


class FollowRoute(Behaviour):
    """Drive through `points` in order by `procedure` as `motion` says, ending stopped at
    the last one (facing `heading`, radians, if given). A clothoid's sharpness comes from
    the motion's `turn_accel` at its `speed` (§4.9: k = a / v_s^2) and its curvature is
    capped by `max_curvature` and by `turn_speed` at `speed`. A turn drawn smaller to fit a
    short leg is sharper and faster than that, up to the protocol's limits."""

    name = "follow-route"

    def __init__(
        self,
        points: list[Point],
        motion: MotionOptions = DEFAULT_MOTION,
        procedure: str = "straight",
        heading: float | None = None,
    ) -> None:
        if not points:
            raise ValueError("a route needs at least one point")
        for i, (x, y) in enumerate(points, 1):
            check_finite(f"point {i} x", x)
            check_finite(f"point {i} y", y)
        self._driver: StraightRoute | ClothoidRoute
        if procedure == "straight":
            last = len(points) - 1
            self._driver = StraightRoute(
                [
                    GoTo(x, y, motion, heading if i == last else None)
                    for i, (x, y) in enumerate(points)
                ]
            )
        elif procedure == "clothoid":
            self._driver = ClothoidRoute(list(points), motion, heading)
        else:
            raise ValueError(f"procedure {procedure!r}: expected one of {', '.join(PROCEDURES)}")
        super().__init__(self._driver.reason)

    def update(self, obs: Observation) -> list[str]:
        commands = self._driver.step(obs)
        self.status = self._driver.status
        self.reason = self._driver.reason
        return commands

    def stop(self, reason: str) -> list[str]:
        commands = self._driver.stop(reason)
        self.status, self.reason = self._driver.status, reason
        return commands
