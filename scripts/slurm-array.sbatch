#!/bin/bash
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=slurm-%A_%a.out
# One shard of the sweep per array task (indices 0..N-1), in the directory
# sbatch was called from; a requeued task resumes from its run directory.
set -euo pipefail
i=$SLURM_ARRAY_TASK_ID n=$SLURM_ARRAY_TASK_COUNT
export RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK
sweep=(bifurcation --vary f 0:1.4:2400 --transient 200 --samples 50
       --backend cpu --precision f64 --chunk-lanes 25 --quiet)
resume=""; [ -f run-$i/run.json ] && resume=--resume   # a requeued task goes on
echo "task $i/$n restart ${SLURM_RESTART_COUNT:-0} on $(hostname -s) ${resume}" >&2
sdsweep "${sweep[@]}" --summary summary-$i.csv --out samples-$i.npy \
  --shard $i/$n --run-dir run-$i $resume
