#!/bin/bash
# A Slurm job array that renders a dataset: every scene listed in scenes.txt, 36 views each,
# with depth and normals and camera sidecars, split into 16 shards (one per array task).
#   mkdir -p logs && sbatch examples/pipelines/slurm.sbatch
# (Slurm opens --output before the script runs, so logs/ must exist when the job is submitted;
# halfway creates the folders its own outputs name, out/<scene>/ and the --log file's.)
# Rerunning the same array redoes only what is missing (outputs are written atomically, and a
# job whose files all exist is skipped); `grep '"failed"' logs/*.jsonl` lists what failed.
#SBATCH --job-name=halfway
#SBATCH --array=0-15
#SBATCH --cpus-per-task=8
#SBATCH --output=logs/%A_%a.out
set -euo pipefail
halfway render @scenes.txt -o 'out/{scene}/{view:03}.png' --views 36 --size 512x512 \
    --aov depth,normal --sidecar --shard "${SLURM_ARRAY_TASK_ID}/16" \
    --log "logs/shard-${SLURM_ARRAY_TASK_ID}.jsonl"
