"""The sim core: the robot in its building, advanced one lockstep tick at a time.

The robot is one of its kind: its wheels' true radii and wheel base are drawn from its
seed within the tolerances of `SimConfig.tolerances` (sim.drive), so every seed is another
robot whose odometry needs calibrating. Each 4 ms physics step runs the motors, turns the
wheels (the motors servo rotation at the nominal radius), lets each wheel slip on its own
and pymunk move the body and find its collisions. When no obstacle or intruder is within reach
of the robot for a whole tick, pymunk has nothing to find: the steps of that tick move the
body by pymunk's own integration (p += v dt, theta += omega dt) without it, which gives the
same world bit for bit at a fraction of the cost. Sonars fire one at a time every
`sonar_period`; the beacon sensor reads on the ticks the robot reports on
(`report_every`). Randomness comes from the seed,
split into one stream per source so that, say, turning the sonars off leaves the slip
alone: the wheels from the seed alone, and slip, sonar and beacon noise from the seed and
the trial, so that trials 0, 1, 2, ... of one seed are drives of the same robot. A world
script's events (sim.script) apply before the first step at or after their time; intruders
use no randomness, so the same seed, trial and script give the same world.

The script's faults: a sonar dropout silences some sensors for a while (they fire and draw
their noise as ever, and hear nothing); a slip scales what the wheels roll on the ground
(the encoders count the turns); a kidnap moves the true pose at once. Each is reported as
a "fault" event as it starts and, for those that last, as it ends; a kill or a stall is
only reported: the sim node and whoever holds the processes carry it out.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import msgspec
import numpy as np

from ronde.angles import wrap
from ronde.diagnostics import did_you_mean
from ronde.places.model import PlaceNetwork
from ronde.robot import RobotConfig
from ronde.sim.beacons import BeaconSensor
from ronde.sim.drive import (
    EncoderCounter,
    WheelMotors,
    Wheels,
    WheelTolerances,
    draw_wheels,
    slip,
    wheel_motion,
)
from ronde.sim.intruders import Intruders, Walk
from ronde.sim.script import (
    BoxEvent,
    DoorEvent,
    DropoutEvent,
    IntruderEvent,
    KidnapEvent,
    KillEvent,
    SlipEvent,
    StallEvent,
    WorldEvent,
    WorldScript,
)
from ronde.sim.sonar import SonarRing
from ronde.sim.world import BUMPER_MARGIN, Contact, Pose, World, robot_outline
from ronde.wire import BeaconBatch, Clock, Encoders, SimEvent, SonarBatch, SonarRange, Truth

STEP_SLACK = 1e-9  # s: how far a period may be from a whole number of physics steps
REACH_SLACK = 0.1  # m beyond the farthest the robot's outline or an intruder comes in a tick
SPEED_MARGIN = 1.2  # the true wheels may outrun their orders a little (radii, slip)


class SimConfig(msgspec.Struct, frozen=True, kw_only=True):
    """How the world is simulated: step lengths, the robots' wheel tolerances and slip,
    which sensors run."""

    physics_dt: float = 0.004
    tick: float = 0.080  # one lockstep tick = 20 physics steps
    tolerances: WheelTolerances = WheelTolerances()  # the true wheels are drawn within these
    slip: float = 1.4e-5  # m^2 of ground-travel variance per m a wheel rolls: (3.7 mm)^2
    sonars_on: bool = True
    beacons_on: bool = True
    watchdog: float = 0.5  # s without an order before the motors stop


DEFAULT_CONFIG = SimConfig()


@dataclass
class TickOutput:
    """Everything one tick produced, stamped with the sim time at its end."""

    clock: Clock
    encoders: Encoders
    truth: Truth
    sonar: SonarBatch
    beacons: BeaconBatch | None
    events: list[SimEvent]


def whole_steps(period: float, dt: float, what: str) -> int:
    """How many physics steps of dt make up `period`; a ValueError unless a whole number."""
    steps = round(period / dt)
    if steps < 1 or abs(steps * dt - period) > STEP_SLACK:
        raise ValueError(f"{what} of {period} s is not a whole number of {dt} s physics steps")
    return steps


def start_pose(network: PlaceNetwork, place_name: str) -> Pose:
    """(x, y, heading in radians) of a place, heading 0 when the place has none."""
    place = network.places.get(place_name)
    if place is None:
        hint = did_you_mean(place_name, list(network.places))
        raise ValueError(f"unknown place {place_name!r} in {network.name}{hint}")
    heading = 0.0 if place.heading is None else math.radians(place.heading)
    return place.x, place.y, heading


class SimCore:
    """A simulated robot in a building; `tick()` advances it and returns what it sensed.

    When the robot's bumper touches a wall, door, box or intruder the motors stop at once and
    a "collision" event (x, y where the bumper touched, "with" what) is reported, one per
    obstacle kind per contact begun; while the contact lasts, wheel motion pressing into the
    obstacle is blocked (the wheels stall, the encoders stand still) and motion away is free.

    `wheels` gives the true wheels instead of drawing them from the seed.
    """

    def __init__(
        self,
        network: PlaceNetwork,
        robot: RobotConfig,
        start: Pose,
        seed: int = 0,
        config: SimConfig = DEFAULT_CONFIG,
        trial: int = 0,
        wheels: Wheels | None = None,
    ) -> None:
        if not all(math.isfinite(v) for v in start):
            raise ValueError(f"start pose {start}: x, y and theta must be finite numbers")
        if trial < 0:
            raise ValueError(f"trial {trial}: must be 0 or more")
        if not config.slip >= 0:
            raise ValueError(f"slip {config.slip}: must be 0 or more")
        self.network = network
        self.robot = robot
        self.config = config
        self._steps_per_tick = whole_steps(config.tick, config.physics_dt, "tick")
        self._steps_per_sonar = whole_steps(robot.sonar_period, config.physics_dt, "sonar_period")
        if wheels is None:
            robot_seed = np.random.SeedSequence(seed, spawn_key=(0,))
            wheels = draw_wheels(robot, config.tolerances, np.random.default_rng(robot_seed))
        self.wheels = wheels
        trial_seed = np.random.SeedSequence(seed, spawn_key=(1, trial))
        slip_seed, sonar_seed, beacon_seed = trial_seed.spawn(3)
        self._slip_rng = np.random.default_rng(slip_seed)
        self.world = World(network)
        self.body = self.world.add_robot(robot, start)
        self._pose: Pose = self.pose_of_body()  # the body's pose, kept by the steps
        self._placed = True  # whether the pymunk body stands at `_pose` (free steps move
        # `_pose` alone; the body is put there before pymunk steps it)
        outline = robot_outline(robot)
        self._radius = max(math.hypot(x, y) for x, y in outline) + BUMPER_MARGIN
        self.motors = WheelMotors(robot.max_wheel_speed, robot.max_wheel_accel, config.watchdog)
        self.encoders = EncoderCounter(robot.encoder_counts * robot.gear_ratio / (2 * math.pi))
        self.sonars = SonarRing(robot, np.random.default_rng(sonar_seed))
        self.beacons = BeaconSensor(robot, network.beacons, np.random.default_rng(beacon_seed))
        self.tick_count = 0
        self._step_count = 0
        self._speed = (0.0, 0.0)  # true v_s, v_theta over the last step
        self._events: list[SimEvent] = []
        self._script: deque[WorldEvent] = deque()  # events to come, in time order
        self._intruders = Intruders(self.world)
        self._dropouts: list[tuple[float, frozenset[int]]] = []  # (end, sensors) in force
        self._slips: list[tuple[float, float]] = []  # (end, factor) in force

    @property
    def t(self) -> float:
        """Sim time (s)."""
        return self._step_count * self.config.physics_dt

    def pose(self) -> Pose:
        """The body's true pose, heading unwrapped."""
        return self._pose

    def pose_of_body(self) -> Pose:
        """Where the pymunk body stands (after a pymunk step, the robot's pose)."""
        x, y = self.body.position
        return x, y, self.body.angle

    def truth(self) -> Truth:
        """The true pose (heading wrapped to [-pi, pi)) and speeds, for scoring only."""
        x, y, theta = self.pose()
        v_s, v_theta = self._speed
        return Truth(t=self.t, x=x, y=y, theta=wrap(theta), v_s=v_s, v_theta=v_theta)

    def set_motors(self, left: float, right: float) -> None:
        """Wheel rim speed orders (m/s), stamped with the current sim time for the watchdog."""
        self.motors.order(left, right, self.t)

    def set_door(self, door: str, open: bool) -> None:
        """Open or close a door; reported as a "door" event in the next tick's output."""
        self.world.set_door(door, open)
        self._events.append(SimEvent(t=self.t, kind="door", detail={"door": door, "open": open}))

    def add_box(self, x: float, y: float, width: float, height: float) -> None:
        """A box appears, centred on (x, y); reported as a "box" event in the next tick's output."""
        self.world.add_box(x, y, width, height)
        detail = {"x": x, "y": y, "width": width, "height": height}
        self._events.append(SimEvent(t=self.t, kind="box", detail=detail))

    def schedule(self, script: WorldScript) -> None:
        """Play a world script: each event applies before the first physics step at or after
        its time (the next step, for a time already past). Doors and boxes change as
        `set_door` and `add_box` change them; an intruder walks its path (sim.intruders),
        reported as "intruder" events: "enter", then "move" at the end of every tick, then
        "leave"."""
        doors = list(self.network.doors)
        for event in script.events:
            if isinstance(event, DoorEvent) and event.door not in doors:
                raise ValueError(f"unknown door {event.door!r}{did_you_mean(event.door, doors)}")
        events = sorted([*self._script, *script.events], key=lambda event: event.at)
        self._script = deque(events)

    def current(self) -> TickOutput:
        """The clock, encoders and truth of this instant, without advancing: what the sim
        announces while lockstep members gather before the first tick."""
        t = self.t
        left, right = self.encoders.counts
        return TickOutput(
            clock=Clock(t=t, tick=self.tick_count, dt=self.config.tick),
            encoders=Encoders(t=t, left=left, right=right),
            truth=self.truth(),
            sonar=SonarBatch(t=t, ranges=[]),
            beacons=None,
            events=[],
        )

    def tick(self) -> TickOutput:
        """Advance one tick of physics steps and return the tick's sensor readings and events."""
        config = self.config
        ranges: list[SonarRange] = []
        draws = self._slip_rng.standard_normal((self._steps_per_tick, 2)).tolist()
        world = self.world
        heard: set[str] = set()
        free = self._free()
        for z_left, z_right in draws:
            free = self._step(z_left, z_right, free)
            if config.sonars_on and self._step_count % self._steps_per_sonar == 0:
                segments, circles = world.segments(), world.circles()
                deaf = self._deaf()
                ranges.append(
                    self.sonars.fire(self.t, self.pose(), segments, world.clear, circles, deaf)
                )
                if self.sonars.heard is not None:
                    heard.add(self.sonars.heard)
        self.tick_count += 1
        t = self.t
        left, right = self.encoders.counts
        beacons = None
        if config.beacons_on and self.tick_count % self.robot.report_every == 0:
            beacons = self.beacons.read(t, self.pose(), world.clear)
        self._events += self._intruders.moves(t, heard)
        events, self._events = self._events, []
        return TickOutput(
            clock=Clock(t=t, tick=self.tick_count, dt=config.tick),
            encoders=Encoders(t=t, left=left, right=right),
            truth=self.truth(),
            sonar=SonarBatch(t=t, ranges=ranges),
            beacons=beacons,
            events=events,
        )

    def _velocity(self, ds: float, dtheta: float) -> tuple[float, float, float]:
        """The body velocity (vx, vy, omega) moving it by (ds, dtheta) in one physics step,
        as docs/design.md §3.1 integrates odometry: along the heading theta + dtheta/2."""
        dt = self.config.physics_dt
        heading = self._pose[2] + dtheta / 2
        return ds / dt * math.cos(heading), ds / dt * math.sin(heading), dtheta / dt

    def _free(self) -> bool:
        """Whether nothing can touch the robot within the next tick: no obstacle or
        intruder within its outline's reach, what it and the intruders can travel in a
        tick, and some slack."""
        travel = self.robot.max_wheel_speed * SPEED_MARGIN + self._intruders.top_speed()
        reach = self._radius + travel * self.config.tick + REACH_SLACK
        x, y, _ = self._pose
        return not self.world.within((x, y), reach)

    def _place(self) -> None:
        """Put the pymunk body where the steps have moved it."""
        if not self._placed:
            x, y, angle = self._pose
            self.body.position = x, y
            self.body.angle = angle
            self._placed = True

    def _deaf(self) -> frozenset[int]:
        """The sonars a dropout silences now."""
        deaf: frozenset[int] = frozenset()
        for _, sensors in self._dropouts:
            deaf |= sensors
        return deaf

    def _fault(self, detail: dict[str, object]) -> None:
        self._events.append(SimEvent(t=self.t, kind="fault", detail=detail))

    def _end_faults(self, t: float) -> None:
        """End the dropouts and slips whose time is up, reporting each."""
        for name, kept in (("sonar-dropout", self._dropouts), ("slip", self._slips)):
            ended = [item for item in kept if item[0] <= t + STEP_SLACK]
            kept[:] = [item for item in kept if item[0] > t + STEP_SLACK]
            for _ in ended:
                self._fault({"fault": name, "state": "end"})

    def _kidnap(self, dx: float, dy: float, dtheta: float) -> None:
        """Carry the robot: its true pose moved by (dx, dy, dtheta), nothing else told."""
        x, y, angle = self._pose
        self._pose = x + dx, y + dy, angle + dtheta
        self._placed = False
        self._place()

    def _play_fault(self, event: WorldEvent, t: float) -> None:
        """Start a fault of the script, reported as a "fault" event."""
        if isinstance(event, KillEvent):
            self._fault({"fault": "kill", "node": event.kill})
        elif isinstance(event, StallEvent):
            self._fault({"fault": "stall", "node": event.stall.node, "for": event.stall.for_})
        elif isinstance(event, DropoutEvent):
            dropout = event.sonar_dropout
            sensors = dropout.sensors or range(len(self.robot.sonars))
            self._dropouts.append((t + dropout.for_, frozenset(sensors)))
            detail = {"for": dropout.for_, "sensors": sorted(sensors)}
            self._fault({"fault": "sonar-dropout", "state": "start", **detail})
        elif isinstance(event, SlipEvent):
            self._slips.append((t + event.slip.for_, event.slip.factor))
            detail = {"for": event.slip.for_, "factor": event.slip.factor}
            self._fault({"fault": "slip", "state": "start", **detail})
        elif isinstance(event, KidnapEvent):
            kidnap = event.kidnap
            self._kidnap(kidnap.dx, kidnap.dy, math.radians(kidnap.dtheta))
            detail = {"dx": kidnap.dx, "dy": kidnap.dy, "dtheta": kidnap.dtheta}
            self._fault({"fault": "kidnap", **detail})

    def _play(self) -> bool:
        """Apply the script's events due by now, and move the intruders for the next step;
        whether the world changed (an obstacle or an intruder appeared, a fault began or
        ended)."""
        t = self.t
        appeared = False
        if self._dropouts or self._slips:
            ending = len(self._dropouts) + len(self._slips)
            self._end_faults(t)
            appeared = len(self._dropouts) + len(self._slips) < ending
        while self._script and self._script[0].at <= t + STEP_SLACK:
            event = self._script.popleft()
            appeared = True
            if isinstance(event, DoorEvent):
                self.set_door(event.door, event.open)
            elif isinstance(event, BoxEvent):
                box = event.box
                self.add_box(box.x, box.y, box.width, box.height)
            elif isinstance(event, IntruderEvent):
                self._events.append(self._intruders.enter(Walk(event), t))
            else:
                self._play_fault(event, t)
        if self._intruders.walking:
            self._events += self._intruders.step(t, self.config.physics_dt)
        return appeared

    def _step(self, z_left: float, z_right: float, free: bool) -> bool:
        """One physics step; z_left, z_right are the step's standard normal slip draws. With
        `free`, nothing is within reach: the body moves as pymunk would move it, without
        pymunk. Whether the next step is still free."""
        busy = self._script or self._intruders.walking or self._dropouts or self._slips
        if busy and self._play() and free:
            free = False  # the world changed: pymunk steps the rest of the tick
        if not free:
            self._place()  # pymunk steps the body from where the free steps left it
        dt, robot, body, wheels = self.config.physics_dt, self.robot, self.body, self.wheels
        left, right = self.motors.step(self.t, dt)
        turn_left, turn_right = left / robot.wheel_radius, right / robot.wheel_radius  # rad
        rolled_left, rolled_right = turn_left * wheels.left_radius, turn_right * wheels.right_radius
        for _, factor in self._slips:  # the floor gives way under both wheels
            rolled_left, rolled_right = rolled_left * factor, rolled_right * factor
        if not free and self.world.touching:  # free: nothing to press into
            rolled = wheel_motion(rolled_left, rolled_right, wheels.wheel_base)
            if self.world.pushing(body, *self._velocity(*rolled)):
                self.motors.stall()  # the wheels are blocked: no turn, no slip
                turn_left = turn_right = rolled_left = rolled_right = 0.0
        rate = self.config.slip
        ds, dtheta = wheel_motion(
            slip(rolled_left, rate, z_left), slip(rolled_right, rate, z_right), wheels.wheel_base
        )
        vx, vy, v_theta = self._velocity(ds, dtheta)
        self.encoders.turn(turn_left, turn_right)
        self._step_count += 1
        self._speed = (ds / dt, v_theta)
        if free:
            x, y, angle = self._pose
            self._pose = x + vx * dt, y + vy * dt, angle + v_theta * dt  # pymunk's p += v dt
            self._placed = False
            if self._intruders.walking:
                self.world.drift(dt)
            return True
        body.velocity = vx, vy
        body.angular_velocity = v_theta
        self.world.step(dt)
        self._pose = self.pose_of_body()
        contacts = self.world.take_contacts()
        if contacts:
            self.motors.stop()
            first: dict[str, Contact] = {}
            for contact in contacts:
                first.setdefault(contact.label, contact)
            for label, contact in first.items():
                detail = {"x": contact.x, "y": contact.y, "with": label}
                self._events.append(SimEvent(t=self.t, kind="collision", detail=detail))
        return False
