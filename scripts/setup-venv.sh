#!/usr/bin/env bash
# Create (or reuse) the project's virtual environment in .venv and install rotor_hht into it
# with the ROS 2 client libraries and the test tools, from the package registries.
# A real (non-editable) install, so the ament index entries and lib/rotor_hht/ executables
# that `ros2 run` needs are in place.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet ".[ros,test]"
