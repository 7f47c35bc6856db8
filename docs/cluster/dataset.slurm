#!/bin/bash
# One shard of `xtask dataset` per task of a Slurm job array, all writing
# into one OUTDIR on a shared filesystem. See docs/cluster.md.
#
#   jid=$(sbatch --parsable --array=0-15 docs/cluster/dataset.slurm /shared/meshes /shared/runs/today)
#   sbatch --dependency=afterany:$jid docs/cluster/dataset-summary.slurm /shared/meshes /shared/runs/today
#
# The array must be 0..N-1 without a step (0-15, or 0-15%4 to run at most
# 4 at once): task I does the meshes at positions I, I+N, I+2N... of the
# sorted list.
#SBATCH --job-name=rbfskel-dataset
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --output=rbfskel-dataset-%A_%a.log

set -u
DIR=${1:?usage: sbatch --array=0-N-1 dataset.slurm DIR OUTDIR}
OUT=${2:?usage: sbatch --array=0-N-1 dataset.slurm DIR OUTDIR}
# The binary of one `cargo build --release -p xtask`, on the shared filesystem.
XTASK=${XTASK:-$HOME/rbfskel/target/release/xtask}

I=${SLURM_ARRAY_TASK_ID:?not in a job array}
N=${SLURM_ARRAY_TASK_COUNT:?not in a job array}
if [ "${SLURM_ARRAY_TASK_MIN:-0}" -ne 0 ] || [ "${SLURM_ARRAY_TASK_MAX:-$((N - 1))}" -ne $((N - 1)) ]; then
    echo "the array must be 0-$((N - 1)) (got ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?})" >&2
    exit 2
fi

# --resume always: a requeued task (its node died) or a resubmitted array
# skips the meshes already done and redoes only the unfinished ones.
# --jobs 1: one mesh at a time, using every core of the task, so the
# task's memory is one mesh's.
"$XTASK" dataset "$DIR" -o "$OUT" --shard "$I/$N" --resume --jobs 1 --timeout 3600
rc=$?
# 1 means some meshes failed: they are rows of the summary, the shard is
# finished (or the run itself failed, e.g. OUTDIR not writable: the
# summary step then reports this shard's meshes without a record).
# 2 (bad arguments) or death by a signal stays a failure.
[ "$rc" -eq 1 ] && rc=0
exit "$rc"
