"""Drive ronde's simulated robot by the wire contract alone: zenoh and json, no ronde.

Usage: python raw_client.py ENDPOINT   (prints one JSON object of results)
"""

import json
import math
import sys
import threading
import time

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

config = zenoh.Config()
config.insert_json5("mode", '"peer"')
config.insert_json5("connect/endpoints", json.dumps([sys.argv[1]]))
config.insert_json5("listen/endpoints", '["tcp/127.0.0.1:0"]')
config.insert_json5("scouting/multicast/enabled", "false")

lock = threading.Condition()
state = {"truth": None, "pose": None, "poses": 0}


def on_truth(sample):
    with lock:
        state["truth"] = json.loads(sample.payload.to_bytes())


def on_pose(sample):
    with lock:
        state["pose"] = json.loads(sample.payload.to_bytes())
        state["poses"] += 1
        lock.notify_all()


def send(session, text):
    for reply in session.get(f"{ROBOT}/vehicle/cmd", payload=text.encode(), timeout=2.0):
        if reply.ok is not None:
            return json.loads(reply.ok.payload.to_bytes())
    return None


def wait_motion(moving):
    """Wait for the motion to start, then for both machines to hold at rest."""

    def busy():
        p = state["pose"]
        return p["move_state"] != "HOLD" or p["turn_state"] != "HOLD"

    def rest():
        p = state["pose"]
        return not busy() and abs(p["v_s"]) < 1e-3 and abs(p["v_theta"]) < 1e-3

    with lock:
        assert lock.wait_for(lambda: state["pose"] and busy(), 20), "motion never started"
        assert lock.wait_for(lambda: rest(), 60), "motion never ended"
        count = state["poses"]
        lock.wait_for(lambda: state["poses"] >= count + 3, 10)
        return dict(state["truth"])


def main():
    results = {"ronde_imported": "ronde" in sys.modules}
    session = zenoh.open(config)
    subs = [
        session.declare_subscriber(f"{ROBOT}/sim/truth", on_truth),
        session.declare_subscriber(f"{ROBOT}/vehicle/pose", on_pose),
    ]
    try:
        for _ in range(100):
            if send(session, "GetEstSpeed") and state["pose"] and state["truth"]:
                break
            time.sleep(0.1)
        start = dict(state["truth"])
        results["move_reply"] = send(session, "m 2, 0.4, 0.4")
        moved = wait_motion(True)
        results["moved"] = math.hypot(moved["x"] - start["x"], moved["y"] - start["y"])
        results["turn_reply"] = send(session, "t 90, 45, 45")
        turned = wait_motion(True)
        results["turned_deg"] = math.degrees(
            math.remainder(turned["theta"] - moved["theta"], math.tau)
        )
        settings = [send(session, "m 0"), send(session, "t 0")]
        before = send(session, "GetEstPos")
        results["garbage"] = [send(session, text) for text in GARBAGE]
        after = send(session, "GetEstPos")
        results["settings_kept"] = [send(session, "m 0"), send(session, "t 0")] == settings
        results["pose_kept"] = all(abs(after[k] - before[k]) < 1e-3 for k in ("x", "y", "theta"))
    finally:
        for sub in subs:
            sub.undeclare()
        session.close()
    print(json.dumps(results))


main()
