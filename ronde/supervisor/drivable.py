"""What the supervisor can drive in a building (docs/files.md §2): the checks of a place network
that depend on how the robot is driven, on top of the building's own geometry
(ronde.places.geometry), as pure functions; and `load_building`, the loader with both,
which every command that reads a building uses.

- A route's procedure is one the supervisor drives (straight or clothoid): follow-wall
  routes are refused, the robot would fail to take them.
- A route's speed is within the vehicle protocol's translation limit.
- Where two clothoid routes at one speed meet and the robot can take one after the other,
  it does not stop but cuts the corner on the clothoid pair the clothoid route behaviour
  draws there (§4.9). That curve's corridor keeps clear of walls and closed doors as a
  route's does, and its angular speed and acceleration stay within the protocol's
  rotation limits.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ronde.motion import DEFAULT_MOTION
from ronde.places.geometry import (
    Fault,
    Lines,
    clearance,
    meets,
    obstacles,
    position,
    sweep,
    ways,
)
from ronde.places.load import load_network
from ronde.places.model import PlaceNetwork, Point, Procedure
from ronde.robot import RobotConfig
from ronde.supervisor.behaviours.clothoid_route import plan_runs
from ronde.supervisor.behaviours.follow_route import PROCEDURES
from ronde.supervisor.clothoid import ClothoidTurn, sharpness_for
from ronde.vehicle.protocol import MOVE_LIMITS, TURN_LIMITS

SAMPLE = 0.05  # m: arc length between two sampled points of a clothoid turn

Corner = tuple[str, str, str, int, int]  # a, b, c, first route, second route


def load_building(path: Path) -> PlaceNetwork:
    """Read and validate the place network in the YAML file at `path`: its structure, its
    geometry and what the supervisor can drive in it, every fault at once."""
    return load_network(path, checks=(driving_faults,))


def driving_faults(network: PlaceNetwork, robot: RobotConfig, lines: Lines) -> list[Fault]:
    """Every route the supervisor cannot drive (see the module's docstring); `lines` gives
    the line a field is written on, for messages that name a wall or another route."""
    faults = []
    for i, route in enumerate(network.routes):
        if route.speed > MOVE_LIMITS.speed:
            faults.append(
                Fault(
                    ("routes", i, "speed"),
                    f"speed {route.speed:g} m/s is beyond the vehicle's limit of"
                    f" {MOVE_LIMITS.speed:g} m/s",
                )
            )
        if route.procedure not in PROCEDURES:
            faults.append(
                Fault(
                    ("routes", i, "procedure"),
                    f"the supervisor drives {' and '.join(PROCEDURES)} routes, not"
                    f" {route.procedure}: the robot would fail to take this route",
                )
            )
    return faults + _corner_faults(network, robot, lines)


def turn_path(a: Point, b: Point, c: Point, speed: float) -> tuple[np.ndarray, ClothoidTurn] | None:
    """The clothoid turn at b from a to c as the clothoid route behaviour draws it, moving
    as the supervisor's behaviours do (DEFAULT_MOTION) at `speed` m/s: sharpness
    k = a / v_s^2 from the turn acceleration (§4.9), curvature capped by the maximum and by
    the turn speed at v_s. Sampled every SAMPLE metres in the building's frame; None where
    the robot stops at b instead (a corner sharper than the behaviour smooths) or drives on
    straight (one too slight to turn)."""
    motion = DEFAULT_MOTION
    sharpness = sharpness_for(math.radians(motion.turn_accel), speed)
    curvature = min(motion.max_curvature, math.radians(motion.turn_speed) / speed)
    runs = plan_runs(a, [b, c], sharpness, curvature, motion.tolerance)
    if len(runs) != 1 or not runs[0].turns:
        return None
    run = runs[0]
    leg, turn = run.legs[0], run.turns[0]
    local = turn.points(max(2, math.ceil(turn.length / SAMPLE)))
    cos, sin = math.cos(leg.direction), math.sin(leg.direction)
    start = np.array(leg.start) + run.straight_end(0) * np.array([cos, sin])
    return start + local @ np.array([[cos, sin], [-sin, cos]]), turn


def corners(network: PlaceNetwork) -> list[Corner]:
    """Where two clothoid routes at one speed meet and the robot can take one after the
    other: (a, b, c, first, second), the turn at b between the routes `first` (to a) and
    `second` (to c), first written first. Once each, whichever way the robot turns: the
    clothoid pair is symmetric, the same curve both ways."""
    arriving: dict[str, list[tuple[str, int]]] = {}  # place -> (place it comes from, route)
    leaving: dict[str, list[tuple[str, int]]] = {}  # place -> (place it goes to, route)
    for j, route in enumerate(network.routes):
        if route.procedure == Procedure.clothoid:
            for start, end in ways(route):
                arriving.setdefault(end, []).append((start, j))
                leaving.setdefault(start, []).append((end, j))
    found: dict[tuple[str, int, int], Corner] = {}
    for b, ins in arriving.items():
        for a, into in ins:
            for c, out in leaving.get(b, []):
                same_speed = network.routes[out].speed == network.routes[into].speed
                if out != into and c != a and same_speed:
                    ends = (a, c) if into < out else (c, a)
                    first, second = sorted((into, out))
                    found.setdefault((b, first, second), (ends[0], b, ends[1], first, second))
    return list(found.values())


def _corner_faults(network: PlaceNetwork, robot: RobotConfig, lines: Lines) -> list[Fault]:
    found = obstacles(network, lines)
    faults = []
    for a, b, c, first, second in corners(network):
        speed = network.routes[first].speed
        if speed > MOVE_LIMITS.speed:  # never driven: the route's speed is refused
            continue
        drawn = turn_path(position(network, a), position(network, b), position(network, c), speed)
        if drawn is None:
            continue
        points, turn = drawn
        what = (
            f"the clothoid turn at {b}, from {a} to {c} with the route at"
            f" line {lines(('routes', second))},"
        )
        for contact in sweep(points, clearance(robot), found):
            faults.append(Fault(("routes", first), meets(what, contact, found, robot)))
        rates = _beyond_turn_limits(turn, speed)
        if rates:
            drawn_for = sharpness_for(math.radians(DEFAULT_MOTION.turn_accel), speed)
            full = math.sqrt(drawn_for / turn.sharpness)
            faults.append(
                Fault(
                    ("routes", first),
                    f"{what} needs {rates}: drawn at {full:.2f} of its size to fit in half"
                    " the shorter route, it is too tight to drive",
                )
            )
    return faults


def _beyond_turn_limits(turn: ClothoidTurn, speed: float) -> str:
    """The turn's angular speed and acceleration at `speed` (§4.9: c_peak v_s and k v_s^2)
    that exceed what the vehicle accepts, in words; '' when none does."""
    needs = []
    omega = math.degrees(turn.angular_speed(speed))
    if omega > TURN_LIMITS.speed:
        needs.append(
            f"an angular speed of {omega:.0f} deg/s (the vehicle's limit:"
            f" {TURN_LIMITS.speed:g} deg/s)"
        )
    alpha = math.degrees(turn.angular_accel(speed))
    if alpha > TURN_LIMITS.accel:
        needs.append(
            f"an angular acceleration of {alpha:.0f} deg/s^2 (the vehicle's limit:"
            f" {TURN_LIMITS.accel:g} deg/s^2)"
        )
    return " and ".join(needs)
