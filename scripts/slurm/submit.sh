#!/usr/bin/env bash
# Submits a mctspo sweep to Slurm: a job array with one task per run (sweep.sbatch, task
# I runs `mctspo sweep ARGS --only I`), then a final job (report.sbatch) that waits for
# the whole array with afterok and writes DIR/table.md, DIR/table.csv, DIR/figure2.svg.
#
# Usage: scripts/slurm/submit.sh SWEEP-ARGS... --out DIR
#   SWEEP-ARGS are those of `mctspo sweep` (--preset, --envs, --algos, --trials, --scale,
#   --param, --threads, --count, --checkpoint-every ...), passed on to every task, without
#   --only/--shard/--list/--dry-run/--estimate (run --estimate on the submit host).
#   Example: scripts/slurm/submit.sh --preset table1 --out /shared/mctspo/table1
#
# Environment:
#   MCTSPO_BIN          the binary; the compute nodes must see it at the same path
#                       (default: target/release/mctspo in this repository)
#   MCTSPO_SBATCH_ARGS  extra sbatch options for both jobs, split on spaces
#                       (e.g. "--partition=cpu --time=1-00:00:00 --account=me")
#   MCTSPO_ARRAY_LIMIT  run at most this many array tasks at once (--array=0-N%LIMIT)
#   sbatch's own SBATCH_* variables (SBATCH_PARTITION, SBATCH_TIMELIMIT, ...) apply too.
#
# Prints one line: array=<job id> report=<job id> runs=<n> out=<DIR> logs=<DIR>/.sweep/logs
# Per-task logs: DIR/.sweep/logs/<array id>_<index>.log; the report's: <id>-report.log.
# Resume: run the same command again; runs already complete are skipped in seconds.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
bin=${MCTSPO_BIN:-$repo/target/release/mctspo}
die() {
  echo "error: $*" >&2
  exit 2
}
[ -x "$bin" ] || die "MCTSPO_BIN=$bin is not an executable (build it: cargo build --release)"
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
command -v sbatch >/dev/null || die "sbatch not found: run this on a Slurm submit host"

out=""
threads=1
args=()
while [ $# -gt 0 ]; do
  case $1 in
    --out) [ $# -ge 2 ] || die "--out needs a directory"; out=$2; shift 2 ;;
    --out=*) out=${1#--out=}; shift ;;
    --threads) [ $# -ge 2 ] || die "--threads needs a number"; threads=$2; args+=("$1" "$2"); shift 2 ;;
    --threads=*) threads=${1#--threads=}; args+=("$1"); shift ;;
    --only | --only=* | --shard | --shard=* | --list | --dry-run)
      die "$1: submit.sh chooses the runs itself (one array task per run)" ;;
    --estimate)
      die "--estimate: run 'mctspo sweep ... --estimate' on this host; submit.sh submits real runs" ;;
    *) args+=("$1"); shift ;;
  esac
done
[ -n "$out" ] || die "--out DIR is required (a directory every compute node can write)"
case $threads in '' | *[!0-9]* | 0) die "--threads $threads: expected a whole number >= 1" ;; esac
mkdir -p "$out"
out=$(cd "$out" && pwd)
logs=$out/.sweep/logs
mkdir -p "$logs"

# The run count, from the same plan every task will see (also validates the arguments).
total=$("$bin" sweep "${args[@]}" --list --out "$out" | tail -n 1)
n=$(sed -n 's/^total runs=\([0-9][0-9]*\) .*/\1/p' <<<"$total")
[ -n "$n" ] && [ "$n" -gt 0 ] || die "unexpected --list summary: $total"

read -r -a extra <<<"${MCTSPO_SBATCH_ARGS:-}"
range="0-$((n - 1))${MCTSPO_ARRAY_LIMIT:+%$MCTSPO_ARRAY_LIMIT}"
export MCTSPO_BIN=$bin
array=$(sbatch --parsable --job-name=mctspo-sweep --array="$range" \
  --cpus-per-task="$threads" --output="$logs/%A_%a.log" "${extra[@]}" \
  "$here/sweep.sbatch" "${args[@]}" --out "$out")
array=${array%%;*}
# afterok: only once every task succeeded; a failed task cancels the report job
# (--kill-on-invalid-dep) instead of leaving it pending forever.
report=$(sbatch --parsable --job-name=mctspo-report --dependency="afterok:$array" \
  --kill-on-invalid-dep=yes --output="$logs/%j-report.log" "${extra[@]}" \
  "$here/report.sbatch" "$out")
report=${report%%;*}
echo "array=$array report=$report runs=$n out=$out logs=$logs"
