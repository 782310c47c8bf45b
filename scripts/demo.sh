#!/usr/bin/env bash
# Set up the environment, then run ronde's main job on the bundled demo: check and draw the
# building, then fly the night-round mission (sim, vehicle, perception and supervisor as
# processes on loopback zenoh), leaving out/run/report.json, run.png and run.mcap.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ronde check
.venv/bin/ronde show --out out/map.png
.venv/bin/ronde run --out out/run
