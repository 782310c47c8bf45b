#!/usr/bin/env bash
# Set up the environment, then run ruff and the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# the browser the web view's test drives: Debian's chromium, installed when missing
if ! command -v chromium >/dev/null && command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
    echo "installing chromium for the web view's browser test" >&2
    apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium \
        >/dev/null
fi
.venv/bin/ruff check ronde tests bench examples
.venv/bin/ruff format --check ronde tests bench examples
.venv/bin/python -m pytest -q "$@"
