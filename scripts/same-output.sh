#!/usr/bin/env bash
# Byte-identical outputs before and after a refactor: runs two gyrocal binaries on the demo
# and on the Allan/noise corpus (refdata's PHASE.DAT with every statistic, the demo's long
# static log with allan and noise) and compares every output file.
# Usage: scripts/same-output.sh OLD_GYROCAL NEW_GYROCAL
# (build the old one from a worktree: git worktree add /tmp/old <rev> && cargo build
#  --release --manifest-path /tmp/old/Cargo.toml -p gyrocal-cli)
set -euo pipefail
old=$(realpath "$1"); new=$(realpath "$2")
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cd "$work"
for b in old new; do
  bin=${!b}
  "$bin" demo --out "$b" --no-png > /dev/null 2>&1
  for st in adev oadev mdev tdev hdev ohdev totdev mtotdev ttotdev htotdev theo1 mtie tierms; do
    "$bin" allan "$root/refdata/phasedat/PHASE.DAT" --phase --rate 1 --stat "$st" --json - > "$b.phase_$st.json"
  done
  # the same input file for both: its path is in the JSON
  "$bin" allan old/static_long.csv --json - > "$b.allan.json" 2>/dev/null
  "$bin" noise old/static_long.csv --json - > "$b.noise.json" 2>/dev/null
done
status=0
for f in old.*.json; do
  cmp -s "$f" "new${f#old}" || { echo "differs: ${f#old.}"; status=1; }
done
for f in cal.json cal_lab.json gyro_cal.h gyro_cal.rs $(cd old && ls report/tables/*.csv); do
  cmp -s "old/$f" "new/$f" || { echo "differs: demo's $f"; status=1; }
done
[ $status -eq 0 ] && echo "same output: demo files, 13 statistics on PHASE.DAT, allan and noise JSON"
exit $status
