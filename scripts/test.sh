#!/usr/bin/env bash
# The test command README.md gives. Sets up the allantools oracle venv if missing, then runs
# every test of the workspace, then the board side (scripts/firmware.sh: firmware build and
# flash size, the no_std self-test on a Cortex-M4 under QEMU), then the Python package
# (scripts/python.sh). Oracle tests skip with a message when no Python is found, QEMU when
# qemu-system-arm is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${GYROCAL_PYTHON:-}" ]; then
  if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c "import allantools, scipy, numpy" 2>/dev/null; then
    python3 -m venv .venv && .venv/bin/pip install --quiet --disable-pip-version-check allantools==2024.6 numpy scipy \
      || echo "warning: could not create the allantools venv; oracle tests will be skipped" >&2
  fi
  [ -x .venv/bin/python ] && export GYROCAL_PYTHON="$PWD/.venv/bin/python"
fi
cargo test --workspace --release
bash scripts/firmware.sh
# the Python package: wheel, fresh venv, its tests and allantools' own suite through it
if python3 -m venv --help >/dev/null 2>&1; then
  bash scripts/python.sh
else
  echo "warning: python3 with venv not found; the Python package's tests were skipped" >&2
  [ -z "${GYROCAL_REQUIRE_PYTHON:-}" ] || exit 1
fi
