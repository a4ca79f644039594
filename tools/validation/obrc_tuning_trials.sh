#!/usr/bin/env bash
# The trial runs behind `hil_harness::thruster_study::tuned_obrc` (docs/VALIDATION.md, "Tuning"):
# standby, β = 90°, Tp = 7 s, seed 1, thrusters, 3000 s (600 s initialisation), one line per
# (Λ, ρ1 cap, k_b). Prints a Markdown table. Run from the repository root after
# `cargo build --release -p hil-harness`.
set -euo pipefail
hil=${HIL:-./target/release/hil}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "| Λ (s⁻²) | ρ1 cap (s⁻¹) | k_b (s⁻³) | max offset (m) | RMS offset (m) | max heading err (°) | max utilisation |"
echo "|---|---:|---|---:|---:|---:|---:|"
trial() {
  local lam=$1 cap=$2 kb=$3
  local args=(--obrc-lambda "$lam" --obrc-disturbance-gain "$kb")
  [ "$cap" != none ] && args+=(--obrc-rho1-max "$cap")
  "$hil" run --actuation thrusters --heading 90 --tp 7 --seed 1 --duration 3000 --no-plots \
    --out "$out/run" "${args[@]}" > /dev/null 2>&1 || true
  python3 - "$out/run/summary.json" "$lam" "$cap" "$kb" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
print(f"| {sys.argv[2]} | {sys.argv[3]} | {sys.argv[4]} | {d['max_offset_m']:.3f} | "
      f"{d['rms_offset_m']:.3f} | {d['max_heading_error_deg']:.2f} | {d['max_thrust_utilisation']:.3f} |")
PY
}
trial 1,1,1 none 0,0,0
trial 0.004,0.004,0.004 0.2 2e-5,2e-5,2e-5
trial 0.01,0.01,0.01 0.2 1e-4,1e-4,1e-4
trial 0.01,0.01,0.01 none 1e-4,1e-4,1e-4
trial 0.02,0.02,0.02 0.2 2e-4,2e-4,2e-4
trial 0.01,0.01,0.004 0.2 1e-4,1e-4,2e-5
trial 0.01,0.01,0.004 0.1 1e-4,1e-4,2e-5
trial 0.01,0.01,0.004 0.05 1e-4,1e-4,2e-5
trial 0.01,0.01,0.004 0 1e-4,1e-4,2e-5
trial 0.01,0.01,0.002 0.2 1e-4,1e-4,1e-5
trial 0.01,0.01,0.008 0.1 1e-4,1e-4,4e-5
trial 0.01,0.01,0.008 0.05 1e-4,1e-4,4e-5
trial 0.015,0.015,0.008 0.05 1.5e-4,1.5e-4,4e-5
trial 0.02,0.02,0.008 0.1 2e-4,2e-4,4e-5
