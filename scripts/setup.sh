#!/usr/bin/env bash
# Install explicable into ./.venv (created if missing). `--test` adds the test extras and
# the headless browser the browser tests use (Debian's chromium).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
if [ "${1:-}" = "--test" ]; then
  .venv/bin/python -m pip install --quiet -e '.[test]'
  bash scripts/install-browser.sh || echo "warning: chromium could not be installed; browser tests will be skipped" >&2
else
  .venv/bin/python -m pip install --quiet -e .
fi
# compile the relaxation's numba kernels once (cached on disk; ~20 s), so that the first
# large planning task does not pay for it
.venv/bin/python -c "from explicable.heuristics import compiled; compiled.warm()"
