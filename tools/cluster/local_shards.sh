#!/usr/bin/env bash
# Runs a campaign as N shards in N separate processes on this machine, as a cluster would run
# them (docs/CLUSTER.md), then merges them, and prints the sharding overhead.
#
#   tools/cluster/local_shards.sh PRESET N OUT [hil campaign options...]
#   e.g. tools/cluster/local_shards.sh validation 3 /tmp/val3 --duration 700 --jobs 1
#        tools/cluster/local_shards.sh capability 3 /tmp/cap3 --level3-headings 0,90 --jobs 1
#   (PRESET `capability`: the capability Level 3 rose, `hil capability --level3`)
#
# Every shard writes OUT/shard-M-of-N/ (log: OUT/logs/shard-M-of-N.log). A shard waiting for the
# others' results of an earlier stage is started again after POLL_S seconds [1] and skips what
# it has finished. The merge writes the campaign's tables and
# figures into OUT. The options after OUT go to every shard and to the merge (the merge checks
# that every record was run with the same scenario). HIL: the binary [target/release/hil].
#
# The last line: the time the shards and the merge spent on sharding (assigning cases, writing,
# checking and reading records), summed over every process and round, over the time they spent
# in the runs: the overhead as a fraction of the campaign's CPU time.
set -euo pipefail

if [ $# -lt 3 ]; then
    echo "usage: $0 PRESET N OUT [hil campaign options...]" >&2
    exit 2
fi
preset=$1 n=$2 out=$3
shift 3
hil=${HIL:-target/release/hil}
poll=${POLL_S:-1}
case $n in '' | *[!0-9]* | 0) echo "$0: N = '$n': must be a whole number >= 1" >&2; exit 2 ;; esac
mkdir -p "$out/logs"

# Each shard a process of tools/cluster/run_shard.sh, the script a cluster's task runs, its
# index in INDEX_VAR [SLURM_ARRAY_TASK_ID] as the scheduler would set it.
var=${INDEX_VAR:-SLURM_ARRAY_TASK_ID}
here=$(dirname "$0")
pids=()
for ((m = 0; m < n; m++)); do
    env "$var=$m" HIL="$hil" POLL_S="$poll" "$here/run_shard.sh" "$preset" "$n" "$out" "$@" \
        >"$out/logs/shard-$m-of-$n.log" 2>&1 &
    pids+=("$!")
done
failed=0
for ((m = 0; m < n; m++)); do
    if ! wait "${pids[$m]}"; then
        echo "$0: shard $m/$n failed; its log: $out/logs/shard-$m-of-$n.log" >&2
        tail -n 5 "$out/logs/shard-$m-of-$n.log" >&2
        failed=1
    fi
done
[ "$failed" -eq 0 ] || exit 1

dirs=()
for ((m = 0; m < n; m++)); do dirs+=("$out/shard-$m-of-$n"); done
HIL=$hil . "$here/campaign_command.sh"
HIL=$hil campaign_command "$preset"
"${campaign[@]}" --out "$out" "$@" --merge "${dirs[@]}" | tee "$out/logs/merge.log"

# "... X s in runs, Y s in sharding ..." from every shard round and the merge.
cat "$out"/logs/shard-*-of-"$n".log "$out/logs/merge.log" |
    sed -n 's/.* \([0-9.]*\) s in runs, \([0-9.]*\) s in sharding.*/\1 \2/p' |
    awk '{ runs += $1; sharding += $2 }
         END { printf "sharding overhead: %.3f s over %.1f s in runs = %.3f %%\n",
                      sharding, runs, (runs > 0 ? 100 * sharding / runs : 0) }'
