#!/usr/bin/env bash
# Run every benchmark and print its figures: bash bench/run.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
for bench in bench/bench_*.py; do
    echo "== $bench"
    .venv/bin/python "$bench"
done
