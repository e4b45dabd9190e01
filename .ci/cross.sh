#!/usr/bin/env bash
# Windows and macOS: the workspace checks for x86_64-apple-darwin and aarch64-unknown-linux-gnu;
# the Python wheel for Windows (abi3, cross-built with maturin, checked to link python3.dll);
# the Windows binary (x86_64-pc-windows-gnu, Debian's mingw-w64) runs under Wine on the demo and
# on allan, noise, fit, apply and export of the demo's files, and its outputs must equal the
# Linux binary's (text equal, numbers to 1e-12: the platforms' exp and log differ by an ulp). Run from the repository root after a Linux release build: bash .ci/cross.sh
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$PWD"

SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
need=()
command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1 || need+=(gcc-mingw-w64-x86-64)
command -v wine >/dev/null 2>&1 || [ -x /usr/lib/wine/wine64 ] || need+=(wine64 wine)
if [ ${#need[@]} -gt 0 ]; then
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
rustup target add x86_64-pc-windows-gnu x86_64-apple-darwin aarch64-unknown-linux-gnu 2>&1 | grep -v 'is up to date' || true

echo "== cargo check: macOS and 64-bit ARM Linux"
cargo check --quiet --workspace --all-targets --target x86_64-apple-darwin
cargo check --quiet --workspace --all-targets --target aarch64-unknown-linux-gnu

echo "== the Windows binary under Wine"
cargo build --quiet --release -p gyrocal-cli --target x86_64-pc-windows-gnu \
  --config 'target.x86_64-pc-windows-gnu.linker="x86_64-w64-mingw32-gcc"'
win_dir=target/x86_64-pc-windows-gnu/release
x86_64-w64-mingw32-gcc -shared -O2 -o "$win_dir/bcryptprimitives.dll" \
  .ci/windows/bcryptprimitives.c -ladvapi32
cargo build --quiet --release -p gyrocal-cli
lin="$PWD/target/release/gyrocal"
win="$PWD/$win_dir/gyrocal.exe"
wine=$(command -v wine || echo /usr/lib/wine/wine64)
export WINEDEBUG=-all WINEPREFIX="${WINEPREFIX:-$PWD/target/wineprefix}"
same="$PWD/.ci/windows/same_numbers.py"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
run_both() { # name, then the arguments: both binaries, outputs compared
  local name=$1; shift
  "$lin" "$@" > "lin_$name.out"
  "$wine" "$win" "$@" > "win_$name.out"
  echo -n "gyrocal $*: "
  python3 "$same" "lin_$name.out" "win_$name.out"
}
"$lin" demo --out lin --no-png > /dev/null
"$wine" "$win" demo --out win --no-png > /dev/null
tables=$(cd lin && ls report/tables/*.csv)
for f in cal.json cal_lab.json gyro_cal.h gyro_cal.rs $tables; do
  echo -n "demo's $f: "
  python3 "$same" "lin/$f" "win/$f"
done
cp -r lin/campaign campaign
cp lin/static_long.csv static_long.csv
run_both allan allan static_long.csv --stat oadev --json -
run_both noise noise static_long.csv --json -
run_both fit fit campaign/campaign.toml --out cal.json
"$lin" apply --cal cal.json campaign/rot_x_13.6dps_40c.csv --out lin_apply.csv 2>/dev/null
"$wine" "$win" apply --cal cal.json campaign/rot_x_13.6dps_40c.csv --out win_apply.csv 2>/dev/null
echo -n "apply's calibrated CSV: "
python3 "$same" lin_apply.csv win_apply.csv
run_both export export --cal cal.json --format c --out -

echo "== the Python wheel for Windows (abi3, cross-built; it must link the stable-ABI python3.dll)"
cd "$repo"
maturin="target/python/build-venv/bin/maturin"
if [ ! -x "$maturin" ]; then
  python3 -m venv target/python/build-venv
  target/python/build-venv/bin/pip install --quiet --disable-pip-version-check "maturin>=1.5,<2"
fi
rm -rf target/python/wheels-windows
"$maturin" build --release --quiet -m crates/gyrocal-py/Cargo.toml --target x86_64-pc-windows-gnu \
  --out target/python/wheels-windows
whl=$(ls target/python/wheels-windows/gyrocal-*-cp39-abi3-win_amd64.whl)
pyd_dir=$(mktemp -d)
python3 -m zipfile -e "$whl" "$pyd_dir"
imports=$(x86_64-w64-mingw32-objdump -p "$pyd_dir/gyrocal/_native.pyd")
grep -q "DLL Name: python3.dll" <<<"$imports" \
  || { echo "error: $whl does not link python3.dll (not an abi3 module)" >&2; exit 1; }
for f in __init__.py allantools/__init__.py allantools/ci.py allantools/realtime.py; do
  [ -f "$pyd_dir/gyrocal/$f" ] || { echo "error: $whl lacks gyrocal/$f" >&2; exit 1; }
done
echo "built $(basename "$whl"): abi3, links python3.dll, with the Python package"
