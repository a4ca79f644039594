#!/usr/bin/env bash
# The stern pair's loss in the worst-case-failure scenario (docs/VALIDATION.md, docs/MODEL.md
# §5.3): both laws (the PID and the tuned OBRC), the wave filter, the six thrusters, beam sea
# β = 90°, Hs 2 m, Tp 7 s, wind 15 m/s, current 1 m/s (collinear), thrusters 1+2 tripped at
# 1800 s, 5400 s, seeds 8-10. Prints per law the maxima after the loss (over the rows of
# timeseries.csv with t >= 1800 s, one a second) and their mean ± sample standard deviation over
# the seeds.
#
#   tools/studies/wcf_seeds.sh OUT        HIL: the binary [target/release/hil]
set -euo pipefail
out=${1:?usage: $0 OUT}
hil=${HIL:-target/release/hil}
tuned=(--obrc-lambda 0.01,0.01,0.008 --obrc-rho1-max 0.05 --obrc-disturbance-gain 1e-4,1e-4,4e-5)
for law in pid obrc; do
    for seed in 8 9 10; do
        extra=()
        [ "$law" = obrc ] && extra=("${tuned[@]}")
        "$hil" run --controller "$law" --actuation thrusters --estimator passive-observer \
            "${extra[@]}" --heading 90 --hs 2 --tp 7 --wind 15 --current 1 \
            --fault thruster-trip:1+2@1800 --duration 5400 --seed "$seed" --no-plots --force \
            --out "$out/$law-$seed" >/dev/null
    done
    for seed in 8 9 10; do
        awk -F, -v law="$law" -v seed="$seed" '
            NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "t_s") t = i; if ($i == "offset_m") o = i; if ($i == "heading_error_deg") h = i }; next }
            $t >= 1800 { if ($o > mo) mo = $o; a = ($h < 0 ? -$h : $h); if (a > mh) mh = a }
            END { printf "%s %s %.3f %.3f\n", law, seed, mo, mh }' "$out/$law-$seed/timeseries.csv"
    done
done | awk '
    { print "  " $1 " seed " $2 ": max offset " $3 " m, max heading error " $4 " deg after the loss"
      n[$1]++; so[$1] += $3; qo[$1] += $3 * $3; sh[$1] += $4; qh[$1] += $4 * $4 }
    END { for (l in n) { mo = so[l] / n[l]; mh = sh[l] / n[l]
            printf "%s: %.1f ± %.1f m, %.2f ± %.2f deg (mean ± sample sd over %d seeds)\n", l, mo,
                sqrt((qo[l] - n[l] * mo * mo) / (n[l] - 1)), mh, sqrt((qh[l] - n[l] * mh * mh) / (n[l] - 1)), n[l] } }'
