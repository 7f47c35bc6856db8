#!/bin/bash
# After the array of dataset.slurm: rebuild summary.csv, summary.md and
# report.html from every record in OUTDIR, running no mesh. Exits 1 when
# a mesh failed or has no record (a shard that never finished). See
# docs/cluster.md.
#
#   sbatch --dependency=afterany:$jid docs/cluster/dataset-summary.slurm /shared/meshes /shared/runs/today
#SBATCH --job-name=rbfskel-summary
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:15:00
#SBATCH --output=rbfskel-summary-%j.log

set -u
DIR=${1:?usage: sbatch dataset-summary.slurm DIR OUTDIR}
OUT=${2:?usage: sbatch dataset-summary.slurm DIR OUTDIR}
XTASK=${XTASK:-$HOME/rbfskel/target/release/xtask}

exec "$XTASK" dataset "$DIR" -o "$OUT" --summary-only
