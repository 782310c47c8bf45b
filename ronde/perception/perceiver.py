"""One robot's perception with the composite local model (§2.4, §3, §5); pure and
deterministic.

Fed in time order the vehicle's estimates (every cycle), sonar batches and beacon batches,
it keeps the pose window (ronde.perception.window), places every reading from the estimate
of its instant, maintains the composite model (ronde.perception.model) and turns readings of
pre-stored surfaces and beacon sightings into corrections of the current estimate
(ronde.perception.localization, ronde.perception.corrections). What it returns for a batch
are typed values: the corrections tested, in order, each accepted one with the
`CorrectPos Y, K` the vehicle is to apply before the next cycle, and perception events.
The vehicle's answer to each correction goes back through `on_correction`.

When the kidnap watch reports a kidnap, perception searches for the pose that explains
the last RELOCALIZE_TURNS ring turns of sonar ranges (ronde.perception.relocalize). Found
and accepted, the batch asks the vehicle to `ResetPos` there and reports "relocalized"
(detail: from, to, score, estimate's score); until the vehicle's estimate comes back from
that pose, perception makes no correction and builds no model, then it starts its model
afresh (the vehicle's answer taken, its next estimate that does not follow from the last
is the reset one; without them for RESET_WAIT it goes on afresh all the same). Not
accepted, it reports "lost" (detail: why, score) when the ranges refute the estimate too,
and carries on.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np

from ronde import wire
from ronde.perception import corrections, detection, echoes, queries, relocalize, walls
from ronde.perception.beacons import MIN_RANGE
from ronde.perception.core import REACH, check_beacons, check_pose, check_sonar
from ronde.perception.corrections import Correction, Observation
from ronde.perception.detection import DoorWatch, KidnapWatch, RouteWatch
from ronde.perception.localization import CONFIDENT, WallReadings
from ronde.perception.model import CompositeModel, Primitive
from ronde.perception.readings import Reading, again, place
from ronde.perception.tracks import Firing, Tracker
from ronde.perception.window import PoseWindow, moved, step
from ronde.places.model import PlaceNetwork, Point
from ronde.robot import RobotConfig

DEFAULT_ROBOT = RobotConfig()
TRACK_SIGMA = 0.02  # m: how far the estimate drifts, relative to itself, over a track's echoes
TRACK_MARGIN = 0.1  # m short of the map's ranges, beyond 3 sigma, that an echo is unexpected
WINDOW = 10.0  # s at most that a reading's estimate is kept: a reading waits for a partner in
# the pool, then for its segment to become confident (CONFIDENT ring turns), then at most
# localization.HOLD
RELOCALIZE_TURNS = 2  # ring turns of firings a relocalization explains
RESET_WAIT = 2.0  # s a ResetPos may take to come back in the vehicle's estimates


@dataclass(frozen=True)
class Settings:
    """What perception uses: which sources correct the pose, and the beacon sensor's form."""

    walls: bool = True
    beacons: bool = True
    beacon_form: str = "range-bearing"  # or "bearing", "range" (ronde.perception.beacons)


DEFAULT_SETTINGS = Settings()


@dataclass
class Percepts:
    """What one batch gave: every correction tested, and events."""

    corrections: list[Correction] = field(default_factory=list)
    events: list[wire.PerceptionEvent] = field(default_factory=list)
    cycle: bool = False  # a turn of the sonar ring, the model's cycle, ended with it
    reset: relocalize.Found | None = None  # the pose the vehicle is to be reset to


class Perceiver:
    """Perception for one robot in one building."""

    def __init__(
        self,
        network: PlaceNetwork,
        robot: RobotConfig = DEFAULT_ROBOT,
        settings: Settings = DEFAULT_SETTINGS,
    ) -> None:
        self.network = network
        self.robot = robot
        self.settings = settings
        self.surfaces = walls.surfaces(network)
        self._candidates = walls.Surfaces(self.surfaces)
        self.expected = [s for s in self.surfaces if s.expected]
        self._expected = {s.name: s for s in self.expected}
        self.window = PoseWindow(WINDOW)
        self.echo_surfaces = echoes.expected_surfaces(network)
        self.scorer = relocalize.Scorer(self.echo_surfaces, robot)
        self.tracker = Tracker(robot.sonar_half_angle)
        self.ring = len(robot.sonars) * robot.sonar_period  # the model's cycle: one ring turn
        self._cycle: int | None = None
        self._fresh()
        self._resetting: float | None = None  # when a ResetPos was asked for
        self._reset_told = False  # and the vehicle took it

    def _fresh(self) -> None:
        """The model and what is built on it, empty: at the start, and from a new pose."""
        self.model = CompositeModel(self.robot)
        self.wall_readings = WallReadings(self.expected, self.robot)
        self.doors = DoorWatch(self.surfaces, self.network)
        self.routes = RouteWatch(self.network, self.robot.width)
        self.kidnap = KidnapWatch()
        self.firings: deque[tuple[int, float | None, tuple[float, float, float]]] = deque(
            maxlen=RELOCALIZE_TURNS * len(self.robot.sonars)
        )  # the last firings: sensor, range, the estimate at the firing
        self._predicted_at: int | None = None  # the window estimate the model was carried to

    def check_sonar(self, batch: wire.SonarBatch) -> None:
        check_sonar(batch, len(self.robot.sonars), REACH * self.robot.sonar_max_range)

    def check_beacons(self, batch: wire.BeaconBatch) -> None:
        check_beacons(batch, REACH * self.robot.beacon_max_range)

    def on_pose(self, pose: wire.Pose, checked: bool = False) -> None:
        """The vehicle's estimate at pose.t (WireError when malformed; `checked`: the
        caller has checked it with check_pose)."""
        if not checked:
            check_pose(pose)
        restarts = self.window.restarts
        self.window.add(pose)
        if self._resetting is None or not self._reset_told:
            return
        if self.window.restarts != restarts:  # the first estimate from the reset pose
            self._resetting, self._reset_told = None, False
            self._fresh()

    def on_correction(self, reply: wire.Reply) -> None:
        """The vehicle's answer to a CorrectPos, in the order they were sent: the window
        takes it (ronde.perception.window: its figures replace the current estimate when
        no later correction is outstanding; refused, the next estimate restarts the
        window)."""
        if reply.command == "ResetPos" and self._resetting is not None:
            if reply.ok:
                self._reset_told = True
            else:
                self._resetting = None
            return
        if not len(self.window):
            return
        if not reply.ok:
            self.window.answered(None)
            return
        if reply.x is None or reply.y is None or reply.theta is None or reply.cov is None:
            return
        self.window.answered(np.array([reply.x, reply.y, reply.theta]), np.array(reply.cov))

    def on_beacons(self, batch: wire.BeaconBatch, checked: bool = False) -> list[Correction]:
        """The corrections from a batch of beacon sightings at the current estimate
        (WireError when malformed; `checked`: the caller has checked it with
        check_beacons)."""
        if not checked:
            self.check_beacons(batch)
        if not (self.settings.beacons and len(self.window)) or self._resetting is not None:
            return []
        instant = self.window.instant(batch.t)
        if instant is None or instant.index != self.window.last or instant.dS or instant.dth:
            return []
        return self._correct(self._sightings(batch))

    def _sightings(self, batch: wire.BeaconBatch) -> Iterator[Observation]:
        """Each sighting of a known beacon as an observation of the current estimate, made
        from the estimate as the sightings before it left it."""
        for sighting in batch.sightings:
            landmark = self.network.beacons.get(sighting.beacon)
            X = self.window.current
            if landmark is None or math.hypot(landmark.x - X[0], landmark.y - X[1]) < MIN_RANGE:
                continue
            yield corrections.beacon(
                X,
                self.window.last,
                batch.t,
                sighting,
                landmark,
                self.robot,
                self.settings.beacon_form,
            )

    def on_sonar(self, batch: wire.SonarBatch, checked: bool = False) -> Percepts:
        """Interpret a batch of sonar ranges: the model updated, the corrections of the
        current estimate from readings of pre-stored surfaces, and events (WireError when
        malformed; `checked`: the caller has checked it with check_sonar)."""
        if not checked:
            self.check_sonar(batch)
        percepts = Percepts()
        if self._resetting is not None and batch.t - self._resetting > RESET_WAIT:
            self._resetting, self._reset_told = None, False  # never came back: go on afresh
            self._fresh()
        if not len(self.window) or self._resetting is not None:
            return percepts
        self._carry()
        C = self.window.now[1]
        for r in sorted(batch.ranges, key=lambda r: r.t):
            self._fired(r)
            if r.range is None:
                continue
            reading = place(self.window, r.t, r.sensor, r.range, self.robot)
            if reading is None:
                continue
            matched = self.model.observe(reading)
            if matched is not None and self.settings.walls:
                self._wall_reading(reading, matched, C)
            if matched is None or matched.explained is None:
                self._track(reading)
        self.model.pair(batch.t, self.window)
        if self.settings.walls:
            due = self.wall_readings.due(batch.t, self.window)
            percepts.corrections += self._correct(due)
        cycle = math.floor(batch.t / self.ring + 1e-9)
        if self._cycle is not None and cycle != self._cycle:
            self._end_cycle()
            X, C = self.window.now
            percepts.events += self.doors.update(self.model.primitives, X[:2], C, batch.t)
            percepts.events += self.routes.update(self.model.primitives, batch.t)
            kidnap = self.kidnap.update(batch.t, float(X[0]), float(X[1]))
            percepts.events += kidnap
            if kidnap:
                percepts.events += self._relocalize(batch.t, percepts)
            percepts.cycle = True
        self._cycle = cycle
        percepts.events += [e for e in self.tracker.update(batch.t) if e.kind == "intruder"]
        self.window.retain(self._needed())
        return percepts

    def _relocalize(self, t: float, percepts: Percepts) -> list[wire.PerceptionEvent]:
        """After a kidnap: the search for the pose the last firings explain; found, the
        batch's reset to it and "relocalized", else "lost" when the firings refute the
        estimate, else nothing (the estimate stands)."""
        X = self.window.current
        firings = [
            relocalize.firing(X, at, sensor, range_, self.robot)
            for sensor, range_, at in self.firings
        ]
        found = relocalize.search(X, firings, self.scorer)
        where = [float(v) for v in X]
        scores = {"score": found.score, "estimate_score": found.estimate_score}
        if not found.accepted:
            if not found.refuted:
                return []
            detail = {"from": where, "why": found.why} | scores
            return [wire.PerceptionEvent(t=t, kind="lost", x=where[0], y=where[1], detail=detail)]
        percepts.reset = found
        self.window.withdraw()  # the reset goes instead of the batch's corrections
        self._resetting = t
        detail = {"from": where, "to": list(found.pose), "second_score": found.second_score}
        x, y, _ = found.pose
        return [wire.PerceptionEvent(t=t, kind="relocalized", x=x, y=y, detail=detail | scores)]

    def _correct(self, observations: Iterable[Observation]) -> list[Correction]:
        """Test the observations against the window (ronde.perception.corrections), and
        carry the model with the estimate that the accepted ones moved; none while
        corrections made before the window restarted are still to land."""
        if not self.window.settled:
            return []
        before, C = self.window.now
        tested = corrections.apply(self.window, observations)
        gains = [(c.pose.Y, c.pose.K) for c in tested if c.accepted and c.pose is not None]
        if gains:
            self.window.corrected(before, C, gains)
            self.model.move(before, self.window.current)
        gated = sum(1 for c in tested if c.reason == "gate")
        self.kidnap.tested(gated, sum(1 for c in tested if c.accepted))
        return tested

    def _fired(self, r: wire.SonarRange) -> None:
        """Every firing, heard or not, placed from the estimate of its instant, for the
        tracks' misses."""
        instant = self.window.instant(r.t)
        if instant is None:
            return
        X = moved(tuple(self.window.estimate(instant.index).tolist()), instant.dS, instant.dth)
        self.firings.append((r.sensor, r.range, X))
        sx, sy, axis = echoes.sensor_pose(X, self.robot.sonars[r.sensor])
        self.tracker.fire(Firing(r.t, (sx, sy), axis, r.range, self.robot.sonar_max_range))

    def _track(self, reading: Reading) -> None:
        """An echo the map does not expect goes to the tracks of moving things. The model
        has already kept back those of segments the map explains, so the margin beyond the
        map's predicted ranges is small (echoes.ECHO_MARGIN is for an echo judged alone)."""
        X = step(self.window.estimate(reading.index), reading.dS, reading.dth)
        C = self.window.covariance([reading.index])
        pose = (float(X[0]), float(X[1]), float(X[2]))
        echo = echoes.interpret(
            reading.t,
            reading.sensor,
            reading.range,
            pose,
            C,
            self.echo_surfaces,
            self.robot,
            TRACK_MARGIN,
        )
        if echo.unexpected:  # its sigma, the pose's relative error over a track's seconds
            self.tracker.add(dataclasses.replace(echo, sigma=TRACK_SIGMA))

    def route_blocked(
        self, path: list[Point], width: float, ahead: float
    ) -> wire.PerceptionEvent | None:
        """ "route-blocked" when a confident unexplained model segment lies across `path`
        (from the robot onward) within `ahead` metres, for a body `width` wide."""
        found = detection.route_blocked(self.model.primitives, path, width, ahead)
        if found is None:
            return None
        detail = {"segment": found.primitive, "along": found.along}
        t = self.window.times[-1] if len(self.window) else 0.0
        return wire.PerceptionEvent(t=t, kind="route-blocked", x=found.x, y=found.y, detail=detail)

    def free_distance(
        self,
        pose: tuple[float, float, float],
        width: float,
        reach: float,
        obstacles_only: bool = False,
    ) -> queries.FreeDistance:
        """The interface procedure: free distance along a ray (ronde.perception.queries),
        to any model segment or, `obstacles_only`, to one no map surface explains."""
        primitives = self.model.primitives
        if obstacles_only:
            primitives = [p for p in primitives if p.explained is None]
        return queries.free_distance(primitives, pose, width, reach)

    def view(self) -> queries.ModelView:
        """The model as it is now, frozen for the interface procedures to answer from."""
        t = self.window.times[-1] if len(self.window) else 0.0
        return queries.ModelView.of(t, self.model.primitives)

    def model_message(self) -> wire.PerceptionModel:
        """The composite model as it is published on `perception/model`."""
        return self.view().message()

    def _needed(self) -> set[int]:
        """The estimates that readings still waiting were placed from."""
        waiting = [r for p in self.model.primitives for r in p.waiting]
        waiting += self.model.pool
        waiting += [r for readings in self.wall_readings.pending.values() for r in readings]
        return {r.index for r in waiting}

    def _carry(self) -> None:
        """Carry the model along with the estimate's error gained since it was last carried."""
        last = self.window.last
        Q = (
            self.window.gained(self._predicted_at)
            if self._predicted_at is not None
            else np.zeros((3, 3))
        )
        X = self.window.current
        self.model.predict(self.window.times[-1], X[:2], Q)
        self._predicted_at = last

    def _wall_reading(self, reading: Reading, matched: Primitive, C: np.ndarray) -> None:
        """A reading of a model segment: one of a pre-stored surface when the segment is
        confident and explained by one, else it waits with the segment until it is."""
        if matched.confidence < CONFIDENT or matched.explained is None:
            matched.waiting.append(reading)
            return
        self._wall_readings(matched, [reading], C)

    def _wall_readings(self, matched: Primitive, readings: list[Reading], C: np.ndarray) -> None:
        explaining = self._expected.get(matched.explained or "")
        if explaining is None:
            return
        for reading in readings:
            if not self.window.holds(reading.index):
                continue
            reading = again(reading, self.window, self.robot)
            surface = self.wall_readings.surface_of(reading, explaining, C)
            if surface is not None:
                self.wall_readings.add(reading, surface)

    def _end_cycle(self) -> None:
        X, C = self.window.now
        self.model.end_cycle(X[:2])
        for p in self.model.primitives:
            C_match = p.line.C + walls.pose_covariance(p.line, X[:2], C)
            found = walls.explaining(p.segment, C_match, self._candidates)
            p.explained = None if found is None else found.name
            p.waiting = [r for r in p.waiting if self.window.holds(r.index)]
            if self.settings.walls and p.confidence >= CONFIDENT and p.explained is not None:
                waiting, p.waiting = p.waiting, []
                self._wall_readings(p, waiting, C)
