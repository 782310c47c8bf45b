#!/usr/bin/env bash
# Set up the environment, then run ronde's main job on the bundled demo building.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ronde check
.venv/bin/ronde show --out out/map.png
echo "map written to out/map.png"
