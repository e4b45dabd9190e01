#!/usr/bin/env bash
# Board side: builds the Nucleo firmware for thumbv7em-none-eabihf (with and without the
# compiled-in calibration) and checks its flash image is under 128 KiB; runs the no_std
# crates' self-test on a Cortex-M4 under QEMU (mps2-an386, semihosting) and checks its
# transcript equals the host's, bit for bit. QEMU is skipped with a message when
# qemu-system-arm is missing, unless GYROCAL_REQUIRE_QEMU=1 (CI).
set -euo pipefail
cd "$(dirname "$0")/.."
rustup target add thumbv7em-none-eabihf >/dev/null 2>&1 || true

for d in firmware/nucleo-l476rg firmware/qemu-selftest; do
  echo "== $d: fmt and clippy"
  ( cd "$d" && cargo fmt -- --check && cargo clippy --release --quiet -- -D warnings )
done

echo "== firmware/nucleo-l476rg (release, thumbv7em-none-eabihf)"
( cd firmware/nucleo-l476rg && cargo build --release --quiet && \
  python3 ../../scripts/flash_size.py target/thumbv7em-none-eabihf/release/gyrocal-firmware-nucleo-l476rg 128 && \
  cargo build --release --quiet --features calibrate && \
  python3 ../../scripts/flash_size.py target/thumbv7em-none-eabihf/release/gyrocal-firmware-nucleo-l476rg 128 )

echo "== no_std self-test: host vs Cortex-M4 under QEMU"
cargo run --quiet --release -p gyrocal-selftest --example transcript > target/selftest-host.txt
( cd firmware/qemu-selftest && cargo build --release --quiet )
if command -v qemu-system-arm >/dev/null 2>&1; then
  timeout 120 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
    -semihosting-config enable=on,target=native \
    -kernel firmware/qemu-selftest/target/thumbv7em-none-eabihf/release/gyrocal-qemu-selftest \
    > target/selftest-qemu.txt
  diff -u target/selftest-host.txt target/selftest-qemu.txt
  echo "QEMU Cortex-M4 transcript equals the host's ($(tail -1 target/selftest-qemu.txt))"
elif [ "${GYROCAL_REQUIRE_QEMU:-0}" = 1 ]; then
  echo "GYROCAL_REQUIRE_QEMU=1 but qemu-system-arm is not installed" >&2
  exit 1
else
  echo "skipped: qemu-system-arm not installed (Debian: apt-get install qemu-system-arm)"
fi
