#!/usr/bin/env bash
# A campaign as a HyperQueue task array (docs/CLUSTER.md), with a running HQ server and workers:
#
#   tools/cluster/hq_array.sh PRESET N OUT [hil campaign options...]
#   tools/cluster/hq_array.sh capability N OUT [hil capability options...]   # the Level 3 rose
#
# HQ gives each task its HQ_TASK_ID from the array submitted, here 0..N-1; the script waits for
# the tasks and then merges. Every node must see OUT.
set -euo pipefail
if [ $# -lt 3 ]; then
    echo "usage: $0 PRESET N OUT [hil campaign options...]" >&2
    exit 2
fi
preset=$1 n=$2 out=$3
shift 3
here=$(cd "$(dirname "$0")" && pwd)
hq submit --array "0-$((n - 1))" --cpus "${CPUS:-4}" --wait -- \
    "$here/run_shard.sh" "$preset" "$n" "$out" --jobs "${CPUS:-4}" "$@"
dirs=()
for ((m = 0; m < n; m++)); do dirs+=("$out/shard-$m-of-$n"); done
. "$here/campaign_command.sh"
campaign_command "$preset"
"${campaign[@]}" --out "$out" "$@" --merge "${dirs[@]}"
