"""The recording's CPU a tick and its file size on the demo's traffic, with the writer as the
sim has it (zstd at ronde.recording.ZSTD_LEVEL) beside zstd at its default level, lz4 and
no compression, in the same run.

Run: .venv/bin/python bench/bench_recording.py [--repeat N]
The demo is run once (`ronde run`); its traffic, read back, is recorded again in the order
and at the sim times it was, through the Recording the sim writes (the Foxglove scene
beside it), each writer in turn, N times each; the least CPU of each is shown, per 80 ms
tick of the run, with the size of the file it wrote.
"""

from __future__ import annotations

import argparse
import functools
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from foxglove.mcap import MCAPCompression, MCAPWriteOptions

from ronde import recording
from ronde.demo import DEMO_BUILDING
from ronde.foxglove.scene import Scene
from ronde.places.load import load_network
from ronde.recording import Recording, read_recording
from ronde.sim.core import DEFAULT_CONFIG

WRITERS = {  # name -> the options the writer is given beside the sim's
    f"zstd level {recording.ZSTD_LEVEL} (the sim's)": {},
    "zstd, default level": {"compression_level": 0},
    "lz4": {"compression": MCAPCompression.Lz4},
    "none": {"compression": None},
}


def _traffic(folder: Path) -> list[tuple[str, bytes, float]]:
    """The demo run's messages: key, payload, sim time."""
    command = [sys.executable, "-m", "ronde", "run", "--listen", "tcp/127.0.0.1:0"]
    subprocess.run([*command, "--quiet", "--out", str(folder)], check=True, capture_output=True)
    return [(key, payload, ns / 1e9) for key, payload, ns in read_recording(folder / "run.mcap")]


def _record(traffic: list[tuple[str, bytes, float]], path: Path, options: dict) -> float:
    """The CPU seconds of recording the traffic with the writer given `options`."""
    made = recording.MCAPWriteOptions
    recording.MCAPWriteOptions = lambda **sims: MCAPWriteOptions(**(sims | options))
    try:
        scene = functools.partial(Scene, load_network(DEMO_BUILDING))
        start = time.process_time()
        with Recording(path, beside=scene) as written:
            for key, payload, t in traffic:
                written.add(key, payload, t, checked=True)
        return time.process_time() - start
    finally:
        recording.MCAPWriteOptions = made


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="recordings with each writer")
    repeat = parser.parse_args().repeat
    with tempfile.TemporaryDirectory() as folder:
        traffic = _traffic(Path(folder) / "demo")
        ticks = round(traffic[-1][2] / DEFAULT_CONFIG.tick)
        cpu = {name: [] for name in WRITERS}
        sizes = {}
        for _ in range(repeat):  # the writers in turn, so that the machine's load is shared
            for name, options in WRITERS.items():
                path = Path(folder) / "again.mcap"
                cpu[name].append(_record(traffic, path, options))
                sizes[name] = path.stat().st_size
    ours = next(iter(WRITERS))
    print(f"the demo's recording: {len(traffic)} messages over {ticks} ticks, best of {repeat}")
    for name in WRITERS:
        per_tick = min(cpu[name]) / ticks * 1e6
        ratio = min(cpu[name]) / min(cpu[ours])
        print(
            f"  {name:24s} {per_tick:6.1f} us a tick ({ratio:4.2f} of the sim's)  "
            f"{sizes[name] / 1e6:6.2f} MB ({sizes[name] / sizes[ours]:4.2f} of the sim's)"
        )


if __name__ == "__main__":
    main()
