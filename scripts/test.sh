#!/usr/bin/env bash
# Install explicable with its test extras and run the tests. Extra arguments go to pytest
# (`--slow` also runs the slow tests, as CI does).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --test
.venv/bin/ruff check src tests benchmarks
exec .venv/bin/python -m pytest -q "$@"
