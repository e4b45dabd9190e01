#!/usr/bin/env bash
# The Python package: builds the wheel with maturin (abi3, one wheel for every CPython ≥
# 3.9), installs it into a fresh venv, runs the package's own tests (gyrocal.allantools
# against allantools 2024.6 in the same interpreter, and the native API), then allantools'
# own test suite with `import allantools` resolved to gyrocal.allantools, and prints how
# many of its tests passed. Needs python3 with venv and PyPI (maturin, numpy, scipy,
# pytest, matplotlib, dask[distributed], the allantools sdist). Run from anywhere: bash scripts/python.sh
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
py="${PYTHON:-python3}"
work="$root/target/python"
mkdir -p "$work"

echo "== build the wheel (maturin)"
if [ ! -x "$work/build-venv/bin/maturin" ]; then
  "$py" -m venv "$work/build-venv"
  "$work/build-venv/bin/pip" install --quiet --disable-pip-version-check "maturin>=1.5,<2"
fi
rm -rf "$work/wheels"
"$work/build-venv/bin/maturin" build --release --quiet -m crates/gyrocal-py/Cargo.toml --out "$work/wheels"
wheel=$(ls "$work"/wheels/gyrocal-*.whl)
echo "built $(basename "$wheel")"

echo "== pip install into a fresh venv"
rm -rf "$work/venv"
"$py" -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet --disable-pip-version-check "$wheel" pytest scipy matplotlib allantools==2024.6 "dask[distributed]"

echo "== the package's tests"
cargo build --release --quiet -p gyrocal-cli
cd "$work"  # not the source tree: the installed wheel is what is tested
GYROCAL_BIN="$root/target/release/gyrocal" MPLBACKEND=Agg "$work/venv/bin/python" -m pytest -q -p no:cacheprovider "$root/crates/gyrocal-py/tests"

echo "== allantools 2024.6's own test suite through gyrocal.allantools"
rm -rf "$work/sdist" "$work/suite"
"$work/venv/bin/pip" download --quiet --disable-pip-version-check --no-binary :all: --no-deps allantools==2024.6 -d "$work/sdist"
tar -xzf "$work"/sdist/allantools-2024.6.tar.gz -C "$work/sdist"
cp -r "$work/sdist/allantools-2024.6/tests" "$work/suite"
cp "$work/sdist/allantools-2024.6/pytest.ini" "$work/suite/"
cp "$root/crates/gyrocal-py/tests/allantools_suite/conftest.py" "$work/suite/"
cd "$work/suite"
MPLBACKEND=Agg "$work/venv/bin/python" -m pytest -q -p no:cacheprovider -rs . | tee "$work/suite.log" | tail -n 12
summary=$(tail -n 1 "$work/suite.log")
echo "allantools 2024.6 test suite through gyrocal.allantools: $summary"
