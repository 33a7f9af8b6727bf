#!/bin/bash
# Trains several policies side by side on a Slurm cluster: one array task
# per line of a plan file (one task and action source each), every one
# `sail train --resume` into its own checkpoint folder. A task that is
# preempted, requeued (`scontrol requeue`) or cancelled gets SIGTERM; sail
# train then saves its state after the current step, and the requeued task
# continues from there (the first run starts afresh: --resume without a
# saved state is a fresh start).
#
#   sbatch --array=0-<lines - 1> scripts/slurm/train.sbatch <plan> [<sail>]
#
# A plan line (blank lines and '#' comments skipped; paths on the shared
# file system):
#   <dataset.hdf5> <config.yaml> <checkpoint dir> [further sail train options]
# scripts/slurm/train-plan.example lists the shipped checkpoints' trainings.
# <sail> defaults to build/release/cli/sail of the submitting directory.
# Each task's output: slurm-train-<job>_<task>.out in the submitting
# directory (appended across requeues).
#SBATCH --job-name=sail-train
#SBATCH --cpus-per-task=1
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=slurm-train-%A_%a.out
set -euo pipefail
plan=${1:?usage: sbatch --array=0-N scripts/slurm/train.sbatch <plan> [<sail>]}
sail=${2:-$SLURM_SUBMIT_DIR/build/release/cli/sail}
task=${SLURM_ARRAY_TASK_ID:?run it as a Slurm array job (sbatch --array)}
line=$({ grep -v '^[[:space:]]*\(#\|$\)' "$plan" || true; } | sed -n "$((task + 1))p")
[ -n "$line" ] || { echo "train.sbatch: $plan has no line for array task $task" >&2; exit 2; }
read -r dataset config out extra <<<"$line"
echo "train.sbatch: task $task (restart ${SLURM_RESTART_COUNT:-0}) on $(hostname): $line"
export OPENBLAS_NUM_THREADS=1
# exec: the signals Slurm sends reach sail train itself.
# shellcheck disable=SC2086
exec "$sail" train --dataset "$dataset" --config "$config" --out "$out" --resume $extra
