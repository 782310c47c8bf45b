"""The supervisor's reaction to what perception sees, through real processes: `ronde sim`
and `ronde supervisor` on the demo, and a plain zenoh session in perception's place (a
lockstep member that answers `perception/free` as the contract says and reports a closed
door once the robot's estimate comes within sight of it). The robot stops short, the route
is replanned through the other lab door from where the robot stands (back along the
corridor), it touches nothing, and the supervisor asked the free distance ahead once a
cycle, naming its tick's time, so that every answer came from the model of then. The
stand-in corrects no pose, so the run is cut after the robot has turned back: a whole
mission needs the real perception (the scenarios)."""

from __future__ import annotations

import json
import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import zenoh

from ronde import wire
from ronde.demo import DEMO_BUILDING
from ronde.launch import Launch
from ronde.perception.queries import crossing
from ronde.recording import read_recording
from ronde.supervisor import ahead

pytestmark = pytest.mark.processes

MISSION = "be at lab-vision during 00:02:30-00:03:00\n"  # from corridor-2: by d-vision
DURATION = 30.0  # sim s flown
DOOR = ((17.95, 6.0), (19.55, 6.0))  # d-vision, closed from the start
SEEN_FROM = 5.0  # m from the door's middle at which the stand-in perception sees it closed
EVERY = 3  # ticks: the stand-in perception's cadence, the real one's (report_every)


class StandIn:
    """Perception's part, played by a plain zenoh session: it joins the lockstep for the
    vehicle's estimates, reports "door-closed" on corridor-3 → vision-door once, and answers
    the free distance along a ray to the closed door, from its latest batch at or before the
    time the question names, once it has had every batch by then."""

    def __init__(self, hub: str) -> None:
        config = zenoh.Config.from_json5(
            json.dumps(
                {
                    "mode": "peer",
                    "connect": {"endpoints": [hub]},
                    "scouting": {"multicast": {"enabled": False}},
                }
            )
        )
        self.session = zenoh.open(config)
        self.keys = wire.Keys("r1")
        self.lock = threading.Condition()
        self.t = -1.0  # the time of its last batch: its model's
        self.told: float | None = None  # when it reported the door
        self.asked: list[tuple[tuple[float, float, float], float | None, float]] = []  # (the
        # pose asked from, the time named, the distance answered), in order
        self.session.declare_queryable(self.keys.free, self._on_free)
        self.session.declare_subscriber(self.keys.batch("perception"), self._on_batch)

    def join(self) -> None:
        request = wire.LockstepRequest(
            op="join", node="perception", every=EVERY, lag=EVERY, wants=["poses"]
        )
        for _ in range(200):
            replies = list(self.session.get(self.keys.lockstep, payload=wire.encode(request)))
            if any(r.ok is not None for r in replies):
                return
            time.sleep(0.05)
        raise AssertionError("the sim never answered the join")

    def _on_batch(self, sample: zenoh.Sample) -> None:
        batch = wire.decode(sample.payload.to_bytes(), wire.Batch)
        percepts = []
        pose = batch.poses[-1] if batch.poses else None
        middle = np.mean(DOOR, axis=0)
        if pose and self.told is None and math.dist((pose.x, pose.y), middle) < SEEN_FROM:
            self.told = batch.t
            detail = {"door": "d-vision", "route": ["corridor-3", "vision-door"]}
            percepts.append(
                wire.PerceptionEvent(
                    t=batch.t,
                    kind="door-closed",
                    x=float(middle[0]),
                    y=float(middle[1]),
                    detail=detail,
                )
            )
        with self.lock:
            self.t = batch.t
            self.lock.notify_all()
        ack = wire.Ack(node="perception", tick=batch.tick, percepts=percepts)
        self.session.put(self.keys.ack("perception"), wire.encode(ack))

    def _on_free(self, query: zenoh.Query) -> None:
        asked = wire.decode(query.payload.to_bytes(), wire.FreeDistanceQuery)
        c, s = math.cos(asked.theta), math.sin(asked.theta)
        R = np.array([[c, s], [-s, c]])
        a, b = (R @ (np.array(end) - (asked.x, asked.y)) for end in DOOR)
        u = crossing(a, b, asked.width / 2)
        distance = asked.reach if u is None else min(float(u), asked.reach)
        at = asked.at if asked.at is not None else self.t
        with self.lock:  # its next batch comes after `at`: it has all it will have by then
            self.lock.wait_for(lambda: self.t + EVERY * 0.08 > at + 1e-6, timeout=10.0)
            t = EVERY * 0.08 * math.floor(at / (EVERY * 0.08) + 1e-6)  # its batch by then
            self.asked.append(((asked.x, asked.y, asked.theta), asked.at, distance))
        answer = wire.FreeDistance(t=t, distance=distance)
        query.reply(query.key_expr, wire.encode(answer))

    def close(self) -> None:
        self.session.close()


@pytest.mark.timeout(300)
def test_a_door_seen_closed_stops_the_robot_short_and_it_goes_round(tmp_path: Path) -> None:
    mission = tmp_path / "vision.mission"
    mission.write_text(MISSION)
    record = tmp_path / "run.mcap"
    places = ["--places", str(DEMO_BUILDING), "--start", "corridor-2"]
    world = tmp_path / "world.yaml"
    world.write_text("- {at: 0, door: d-vision, open: false}\n")
    with Launch(log_dir=tmp_path) as launch:
        sim = ["sim", *places, "--world", str(world), "--record", str(record)]
        sim += ["--expect", "perception", "--expect", "supervisor", "--duration", str(DURATION)]
        launch.start("sim", sim, hub=True)
        stand_in = StandIn(launch.hub)
        try:
            stand_in.join()
            launch.start("supervisor", ["supervisor", *places, "--mission", str(mission)])
            deadline = time.monotonic() + 240.0
            while launch.processes["sim"].poll() is None:
                assert time.monotonic() < deadline, "the sim did not stop"
                time.sleep(0.2)
        finally:
            stand_in.close()
    events, truths, collisions, ticks = [], [], [], {}
    for key, payload, _ in read_recording(record):
        topic = key.split("/", 2)[2]
        if topic == "vehicle/pose":
            pose = wire.decode(payload, wire.Pose)
            ticks.setdefault((pose.x, pose.y, pose.theta), set()).add(round(pose.t / 0.08))
        elif topic == "supervisor/events":
            events.append(wire.decode(payload, wire.SupervisorEvent))
        elif topic == "sim/truth":
            truths.append(wire.decode(payload, wire.Truth))
        elif topic == "sim/events":
            event = wire.decode(payload, wire.SimEvent)
            if event.kind == "collision":
                collisions.append(event)
    assert stand_in.told is not None
    replan = next(e for e in events if e.kind == "replan")
    assert replan.detail == {"goal": "g1", "blocked": "corridor-3→vision-door"}
    delay = replan.t - stand_in.told
    print(f"door-closed percept at {stand_in.told:.2f} s, replan {delay:.2f} s later")
    assert 0.0 < delay <= 0.5  # forwarded after perception's lag, taken on the next cycle
    goals = {e.detail["goal"]: e.detail for e in events if e.kind == "goal"}
    assert goals["g1"]["reason"] == "stopped short: route corridor-3→vision-door seen blocked"
    assert goals["g1-2"]["status"] == "dispatched"  # from here: back to corridor-2
    stopped = next(s for s in truths if s.t >= replan.t + 3.0)
    print(f"stood at x = {stopped.x:.2f} m, {18.75 - stopped.x:.2f} m short of corridor-3")
    assert max(s.x for s in truths) < 18.75 - 3.0  # never near corridor-3 and the door
    assert truths[-1].x < 12.5 and truths[-1].t >= DURATION - 0.1  # back west, to corridor-2
    assert collisions == []
    # asked once a cycle while driving, from the estimate of the tick it acted on, naming it
    assert len(stand_in.asked) > 50
    named = [at for _, at, _ in stand_in.asked]
    assert all(at is not None for at in named) and len(set(named)) == len(named)
    assert all(round(at / 0.08) in ticks[pose] for pose, at, _ in stand_in.asked)
    assert max(d for _, _, d in stand_in.asked) == ahead.REACH
