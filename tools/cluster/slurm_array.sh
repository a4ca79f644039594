#!/usr/bin/env bash
# A campaign as a Slurm job array (docs/CLUSTER.md). Submit from the repository root:
#
#   N=8 PRESET=validation OUT=/scratch/$USER/val8
#   jid=$(sbatch --parsable --array=0-$((N-1)) --export=ALL,PRESET=$PRESET,SHARDS=$N,OUT=$OUT \
#         tools/cluster/slurm_array.sh --duration 700)
#   sbatch --dependency=afterok:$jid --wrap \
#       "hil campaign --preset $PRESET --out $OUT --duration 700 --merge $OUT/shard-*-of-$N"
#
# The options after the script (here --duration 700) go to every shard; give the merge the same.
# PRESET=capability runs the capability Level 3 rose (`hil capability --level3`), e.g.
#   jid=$(sbatch --parsable --array=0-63 --export=ALL,PRESET=capability,SHARDS=64,OUT=$OUT \
#         tools/cluster/slurm_array.sh --controller pid --seeds 5)
#   sbatch --dependency=afterok:$jid --wrap \
#       "hil capability --level3 --out $OUT --controller pid --seeds 5 --merge $OUT/shard-*-of-64"
# Array indices are the shard indices, from 0 (--array=0-$((N-1))).
#SBATCH --job-name=hil-campaign
#SBATCH --cpus-per-task=4
#SBATCH --time=12:00:00
#SBATCH --output=hil-campaign-%A_%a.log
set -euo pipefail
: "${PRESET:?PRESET: the campaign, e.g. validation}" "${SHARDS:?SHARDS: the array size}"
: "${OUT:?OUT: the campaign directory on a file system every node sees}"
# Slurm runs a copy of this script; the tools are where it was submitted from.
exec "${SLURM_SUBMIT_DIR:-.}/tools/cluster/run_shard.sh" "$PRESET" "$SHARDS" "$OUT" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" "$@"
