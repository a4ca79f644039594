#!/usr/bin/env bash
# Checks that two `hil` binaries give the same results: for a change that moves code and must not
# change physics or control. Usage:
#
#   tools/ci/same_results.sh BASE_HIL NEW_HIL [--full]
#
# Compared, each as bytes:
# - the default `hil run` (the README's main job): digest and timeseries.csv;
# - the same run on the thrusters under the PID with a thruster trip (allocation, faults, alarms);
# - the same run with the frame log (`--record`): the log files;
# - the two-process lockstep run over iceoryx2 against the one-process run of the same binary;
# - the firmware in QEMU (if qemu-system-arm is installed and the firmware is built);
# - with --full, every summary.csv of `hil campaign --preset validation` (all columns but the
#   wall time, which is the only one that may differ), and its results.md.
# Exits 1 on the first difference, naming it.
set -euo pipefail
if [ $# -lt 2 ]; then
  sed -n 2,15p "$0"
  exit 2
fi
base=$(realpath "$1")
new=$(realpath "$2")
full=${3:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$(dirname "$0")/../.."

digest() { grep -o '"digest": "[0-9a-f]*"' "$1/summary.json"; }
fail() {
  echo "DIFFERENT: $*"
  exit 1
}

run_both() {
  local name=$1
  shift
  "$base" run "$@" --out "$work/base-$name" >/dev/null 2>&1
  "$new" run "$@" --out "$work/new-$name" >/dev/null 2>&1
  [ "$(digest "$work/base-$name")" = "$(digest "$work/new-$name")" ] || fail "$name: digest"
  cmp -s "$work/base-$name/timeseries.csv" "$work/new-$name/timeseries.csv" ||
    fail "$name: timeseries.csv"
  echo "same: $name ($(digest "$work/new-$name"))"
}

run_both default --no-plots
run_both pid-thrusters-trip --no-plots --controller pid --actuation thrusters \
  --fault thruster-trip:3@700 --duration 1200
run_both obrc-thrusters-noise --no-plots --actuation thrusters --heading 135 \
  --position-noise-m 0.05 --heading-noise-deg 0.02 --wind-gusts --duration 1200

"$base" run --no-plots --duration 900 --record "$work/base.log" --out "$work/base-rec" >/dev/null 2>&1
"$new" run --no-plots --duration 900 --record "$work/new.log" --out "$work/new-rec" >/dev/null 2>&1
cmp -s "$work/base.log" "$work/new.log" || fail "frame log of --record"
echo "same: frame log of --record"

"$new" run --no-plots --duration 900 --out "$work/new-inproc" >/dev/null 2>&1
"$new" run --no-plots --duration 900 --transport iceoryx2 --out "$work/new-ipc" >/dev/null 2>&1
[ "$(digest "$work/new-inproc")" = "$(digest "$work/new-ipc")" ] || fail "two-process lockstep"
cmp -s "$work/new-inproc/timeseries.csv" "$work/new-ipc/timeseries.csv" ||
  fail "two-process lockstep timeseries.csv"
"$base" run --no-plots --duration 900 --transport iceoryx2 --out "$work/base-ipc" >/dev/null 2>&1
[ "$(digest "$work/base-ipc")" = "$(digest "$work/new-ipc")" ] || fail "two-process: base vs new"
echo "same: two-process lockstep = one-process ($(digest "$work/new-ipc"))"

if command -v qemu-system-arm >/dev/null && [ -f firmware/target/thumbv7em-none-eabihf/release/firmware ]; then
  run_both qemu --no-plots --transport qemu --duration 120
else
  echo "skipped: qemu (qemu-system-arm or the firmware build missing)"
fi

if [ "$full" = "--full" ]; then
  # Both into the same directory (results.md names it), moved aside after each run.
  "$base" campaign --preset validation --jobs 2 --out "$work/val" >/dev/null 2>&1
  mv "$work/val" "$work/base-val"
  "$new" campaign --preset validation --jobs 2 --out "$work/val" >/dev/null 2>&1
  mv "$work/val" "$work/new-val"
  python3 - "$work/base-val" "$work/new-val" <<'EOF' || fail "validation campaign summary.csv"
import csv, pathlib, sys
base, new = map(pathlib.Path, sys.argv[1:])
files = sorted(p.relative_to(base) for p in base.rglob("summary.csv"))
if not files:
    sys.exit("no summary.csv in the base campaign")
bad = 0
for rel in files:
    rows = [list(csv.DictReader(open(d / rel))) for d in (base, new)]
    strip = lambda rs: [{k: v for k, v in r.items() if "wall" not in k} for r in rs]
    if strip(rows[0]) != strip(rows[1]):
        print(f"  {rel}: differs")
        bad += 1
    else:
        print(f"same: validation {rel} ({len(rows[0])} runs)")
sys.exit(1 if bad else 0)
EOF
  cmp -s "$work/base-val/results.md" "$work/new-val/results.md" || fail "validation results.md"
  echo "same: validation results.md"
fi
echo "OK: the two binaries give the same results"
