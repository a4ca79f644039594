#!/usr/bin/env bash
# One shard of a campaign, as a scheduler's task runs it (docs/CLUSTER.md): the shard's index
# comes from the scheduler (HQ_TASK_ID, JOB_COMPLETION_INDEX or SLURM_ARRAY_TASK_ID, 0-based),
# the count from N.
#
#   tools/cluster/run_shard.sh PRESET N OUT [hil campaign options...]
#   tools/cluster/run_shard.sh capability N OUT [hil capability options...]   # the Level 3 rose
#
# The shard writes OUT/shard-M-of-N/. While it waits for the other shards' results of an earlier
# stage (`hil campaign` exits 75) it is started again every POLL_S seconds [60]; a rerun skips
# the cases it has finished. Any other exit status is the script's. HIL: the binary [hil].
set -euo pipefail
if [ $# -lt 3 ]; then
    echo "usage: $0 PRESET N OUT [hil campaign options...]" >&2
    exit 2
fi
preset=$1 n=$2 out=$3
shift 3
. "$(dirname "$0")/campaign_command.sh"
campaign_command "$preset"
while :; do
    rc=0
    "${campaign[@]}" --out "$out" --shards "$n" "$@" || rc=$?
    [ "$rc" -eq 75 ] || exit "$rc"
    sleep "${POLL_S:-60}"
done
