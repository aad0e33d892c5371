#!/usr/bin/env bash
# Set up .venv (scripts/setup-venv.sh), lint with ruff (configured in pyproject.toml), then run the
# whole test suite. ROS 2 tests start every ROS process inside a private network namespace
# themselves (tests/ros_harness.py); extra arguments go to pytest.
# The suite runs on PYTEST_WORKERS processes (pytest-xdist; default: one per core, 0 = in this
# process), each test file on one worker (--dist loadfile: module fixtures such as a ROS scenario
# run once).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-venv.sh
.venv/bin/ruff check .
WORKERS=${PYTEST_WORKERS:-$(nproc)}
if [ "$WORKERS" = "0" ]; then
  exec .venv/bin/python -m pytest -q "$@"
fi
exec .venv/bin/python -m pytest -q -n "$WORKERS" --dist loadfile "$@"
