"""CPU cost of one zenoh delivery between two Python processes, as ronde's nodes exchange
them every 80 ms tick (express, blocking congestion control, a Python callback).

Run: .venv/bin/python bench/bench_delivery.py
A publisher puts MESSAGES samples of 200 bytes, one every PERIOD seconds, to a subscriber in
another process; each process reports the CPU time (user + system, all its threads) it spent
per sample. The same publisher with no subscriber gives the cost of its own loop, taken off.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import threading
import time

import zenoh

from ronde.bus import hub_options, open_session, peer_options
from ronde.launch import free_port

MESSAGES = 5000
PERIOD = 0.0005  # s between two samples: about the pace of a lockstep run
KEY = "bench/delivery"


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def subscribe(endpoint: str) -> None:
    """Count MESSAGES samples; print the CPU seconds spent from the first to the last."""
    heard, first = [0], [0.0]
    done = threading.Event()

    def on_sample(sample: zenoh.Sample) -> None:
        if heard[0] == 0:
            first[0] = _cpu()
        heard[0] += 1
        if heard[0] == MESSAGES:
            done.set()

    with open_session(hub_options(listen=(endpoint,))) as session:
        subscriber = session.declare_subscriber(KEY, on_sample)
        print("ready", flush=True)
        done.wait(timeout=120)
        print(f"{(_cpu() - first[0]) / max(heard[0] - 1, 1)}", flush=True)
        subscriber.undeclare()


def publish(session: zenoh.Session) -> float:
    """CPU seconds per sample put, paced at PERIOD."""
    publisher = session.declare_publisher(
        KEY, congestion_control=zenoh.CongestionControl.BLOCK, express=True
    )
    payload = b"x" * 200
    start = _cpu()
    for _ in range(MESSAGES):
        publisher.put(payload)
        time.sleep(PERIOD)
    cost = (_cpu() - start) / MESSAGES
    publisher.undeclare()
    return cost


def main() -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    with open_session(peer_options(connect=(f"tcp/127.0.0.1:{free_port()}",))) as alone:
        baseline = publish(alone)
    listener = subprocess.Popen(
        [sys.executable, __file__, "subscribe", endpoint], stdout=subprocess.PIPE, text=True
    )
    assert listener.stdout is not None
    listener.stdout.readline()  # ready
    with open_session(peer_options(connect=(endpoint,))) as session:
        time.sleep(1.0)  # the subscription reaches the publisher
        sending = publish(session)
    receiving = float(listener.stdout.readline())
    listener.wait(timeout=30)
    print(f"zenoh delivery between two Python processes, {MESSAGES} samples of 200 bytes")
    print(
        f"  publisher CPU per sample:   {(sending - baseline) * 1e6:6.1f} us (its loop alone "
        f"{baseline * 1e6:.1f} us, taken off)"
    )
    print(f"  subscriber CPU per sample:  {receiving * 1e6:6.1f} us")
    print(f"  one delivery:               {(sending - baseline + receiving) * 1e6:6.1f} us of CPU")


if __name__ == "__main__":
    if sys.argv[1:2] == ["subscribe"]:
        subscribe(sys.argv[2])
    else:
        main()
