#!/usr/bin/env bash
# Creates .venv/ and installs the project in editable mode with its dev extras.
# Idempotent: re-runs only when pyproject.toml changed since the last successful set-up.
set -euo pipefail
cd "$(dirname "$0")/.."

PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null || PY=python3
stamp=.venv/.setup-stamp

if [ -f "$stamp" ] && [ "$stamp" -nt pyproject.toml ] && [ -x .venv/bin/pyright ] \
    && .venv/bin/python -c 'import cv2, sapien' 2>/dev/null; then
    exit 0
fi

[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
# compat mode puts the checkout on sys.path, so packages added later import without a reinstall;
# the dev extra brings pyright with node as a PyPI wheel (pyright[nodejs]): no download at run time
.venv/bin/python -m pip install -q -e '.[dev,bench]' --config-settings editable_mode=compat

# sapien depends on opencv-python, which shares the cv2 module with the headless build we
# chose: remove it and reinstall the headless build over it, so exactly one cv2 imports.
headless=$(.venv/bin/python -m pip show opencv-python-headless | awk '/^Version:/ {print $2}')
if .venv/bin/python -m pip show opencv-python >/dev/null 2>&1; then
    .venv/bin/python -m pip uninstall -q -y opencv-python
fi
.venv/bin/python -m pip install -q --force-reinstall --no-deps "opencv-python-headless==${headless}"
.venv/bin/python -c 'import cv2; cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)'
touch "$stamp"
