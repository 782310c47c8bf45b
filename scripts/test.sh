#!/usr/bin/env bash
# Set up the environment, then run ruff and the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ruff check ronde tests bench examples
.venv/bin/ruff format --check ronde tests bench examples
.venv/bin/python -m pytest -q "$@"
