"""Drive ronde's robot by its wire contract alone: zenoh and json, no ronde import.

Start a simulated robot (the sim hosts its vehicle controller), then run this client
against the sim's endpoint (paced on the wall clock: nothing else steps its lockstep):

    ronde sim --places tests/data/robot/arena.yaml --start centre --realtime \\
        --listen tcp/127.0.0.1:7447 &
    python examples/zenoh_client.py tcp/127.0.0.1:7447

(with `ronde sim --vehicle external`, start `ronde vehicle --connect tcp/127.0.0.1:7447` too).

It follows `ronde/r1/sim/truth` and `ronde/r1/vehicle/pose`, sends text commands to the
`ronde/r1/vehicle/cmd` queryable (a 2 m move, a 90 deg turn), then sends malformed commands
and checks that each is refused and changes nothing. It prints one JSON object of results.
"""

from __future__ import annotations

import json
import math
import sys
import threading
import time
from typing import Any

import zenoh

ROBOT = "ronde/r1"
GARBAGE = [
    "",
    "fly 2",
    "m x",
    "m 1,2,3,4",
    "t nan",
    "m 1e999",
    "m 1, -1",
    "ResetPos [1], [[1]]",
    "m " + "9" * 600,
    "\u0000",
]

lock = threading.Condition()
state: dict[str, Any] = {"truth": None, "pose": None, "poses": 0}


def session_config(endpoint: str) -> zenoh.Config:
    """A zenoh peer on loopback that connects to `endpoint`, multicast scouting off."""
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("listen/endpoints", '["tcp/127.0.0.1:0"]')
    config.insert_json5("scouting/multicast/enabled", "false")
    return config


def on_truth(sample: zenoh.Sample) -> None:
    with lock:
        state["truth"] = json.loads(sample.payload.to_bytes())


def on_pose(sample: zenoh.Sample) -> None:
    with lock:
        state["pose"] = json.loads(sample.payload.to_bytes())
        state["poses"] += 1
        lock.notify_all()


def send(session: zenoh.Session, text: str) -> dict[str, Any] | None:
    """One text command to the vehicle; its JSON reply, or None if none came."""
    for reply in session.get(f"{ROBOT}/vehicle/cmd", payload=text.encode(), timeout=2.0):
        if reply.ok is not None:
            return json.loads(reply.ok.payload.to_bytes())
    return None


def wait_motion() -> dict[str, Any]:
    """Wait for the motion to start, then for both machines to hold at rest; the truth."""

    def busy() -> bool:
        pose = state["pose"]
        return pose["move_state"] != "HOLD" or pose["turn_state"] != "HOLD"

    def rest() -> bool:
        pose = state["pose"]
        return not busy() and abs(pose["v_s"]) < 1e-3 and abs(pose["v_theta"]) < 1e-3

    with lock:
        assert lock.wait_for(lambda: state["pose"] and busy(), 20), "motion never started"
        assert lock.wait_for(rest, 60), "motion never ended"
        count = state["poses"]
        lock.wait_for(lambda: state["poses"] >= count + 3, 10)
        return dict(state["truth"])


def main(endpoint: str) -> dict[str, Any]:
    results: dict[str, Any] = {"ronde_imported": "ronde" in sys.modules}
    session = zenoh.open(session_config(endpoint))
    subscribers = [
        session.declare_subscriber(f"{ROBOT}/sim/truth", on_truth),
        session.declare_subscriber(f"{ROBOT}/vehicle/pose", on_pose),
    ]
    try:
        deadline = time.monotonic() + 30  # zenoh retries a first failed connection slowly
        while time.monotonic() < deadline:  # until the vehicle answers and both topics spoke
            if send(session, "GetEstSpeed") and state["pose"] and state["truth"]:
                break
            time.sleep(0.1)
        start = dict(state["truth"])
        results["move_reply"] = send(session, "m 2, 0.4, 0.4")
        moved = wait_motion()
        results["moved"] = math.hypot(moved["x"] - start["x"], moved["y"] - start["y"])
        results["turn_reply"] = send(session, "t 90, 45, 45")
        turned = wait_motion()
        turn = math.remainder(turned["theta"] - moved["theta"], math.tau)
        results["turned_deg"] = math.degrees(turn)
        settings = [send(session, "m 0"), send(session, "t 0")]
        before = send(session, "GetEstPos")
        results["garbage"] = [send(session, text) for text in GARBAGE]
        after = send(session, "GetEstPos")
        results["settings_kept"] = [send(session, "m 0"), send(session, "t 0")] == settings
        assert before is not None and after is not None, "GetEstPos went unanswered"
        results["pose_kept"] = all(abs(after[k] - before[k]) < 1e-3 for k in ("x", "y", "theta"))
    finally:
        for subscriber in subscribers:
            subscriber.undeclare()
        session.close()
    return results


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python zenoh_client.py ENDPOINT")
    print(json.dumps(main(sys.argv[1])))
