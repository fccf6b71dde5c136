#!/usr/bin/env bash
#SBATCH --job-name=mctspo-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --requeue
#SBATCH --signal=B:TERM@120
# One task of a mctspo sweep job array: it runs the sweep's run number
# $SLURM_ARRAY_TASK_ID (the index `mctspo sweep --list` prints) into the shared output
# directory. A run whose record already says `complete` is skipped, so submitting the
# same array again resumes a sweep. submit.sh submits this script; by hand:
#
#   n=$(target/release/mctspo sweep --preset table1 --list --out DIR | tail -1 | sed 's/.*runs=\([0-9]*\).*/\1/')
#   mkdir -p DIR/.sweep/logs
#   sbatch --array=0-$((n-1)) --output=DIR/.sweep/logs/%A_%a.log \
#     scripts/slurm/sweep.sbatch --preset table1 --out DIR
#
# Preemption: --requeue puts a preempted task back in the queue, and the run goes on
# from its checkpoint (trial-<k>.ckpt, written every --checkpoint-every seconds and on
# SIGTERM). --signal=B:TERM@120 sends this script SIGTERM two minutes before the time
# limit; it is passed on to mctspo, which checkpoints and exits 143 (resubmit to go on).
#
# Arguments: the `mctspo sweep` arguments, `--out DIR` included (never --only/--shard).
# MCTSPO_BIN: the binary (default: target/release/mctspo under the submit directory).
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?run this as a Slurm array task (sbatch --array=0-N)}"
bin=${MCTSPO_BIN:-${SLURM_SUBMIT_DIR:-$PWD}/target/release/mctspo}
echo "mctspo-slurm task=$SLURM_ARRAY_TASK_ID array_job=${SLURM_ARRAY_JOB_ID:-?}" \
  "job=${SLURM_JOB_ID:-?} host=$(hostname -s) start=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
echo "mctspo-slurm command: $bin sweep $* --only $SLURM_ARRAY_TASK_ID --jobs 1"
rc=0
# In the background with the signals passed on, so SIGTERM sent to this shell alone
# (--signal=B:...) reaches mctspo too.
"$bin" sweep "$@" --only "$SLURM_ARRAY_TASK_ID" --jobs 1 &
child=$!
trap 'kill -TERM "$child" 2>/dev/null' TERM
trap 'kill -INT "$child" 2>/dev/null' INT
while :; do
  wait "$child" && rc=0 || rc=$?
  # wait returns early (> 128) when a trapped signal arrives; wait again for the exit.
  kill -0 "$child" 2>/dev/null || break
done
echo "mctspo-slurm task=$SLURM_ARRAY_TASK_ID exit=$rc end=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
exit "$rc"
