#!/usr/bin/env bash
# Checks that this tree's runs of the algorithms BASE_COMMIT has write the same curves and
# records as BASE_COMMIT's build: the same `mctspo run` lines with both binaries, then
# `cmp` of every curve (CSV without its wall_s column), record (JSON without wall_s and
# git_commit, the two wall-clock/build fields) and TRPO side file, file by file.
# MCTSPO records are compared without their three safe-mutation counters
# (`safe_mutations`, `safe_mutation_tries`, `safe_mutation_failures`): they count the
# work done, which issue 37 cut to the candidates that become children (it computes a
# candidate when widening first takes it); what the work gave is all compared.
# SAME_WORK=1 compares those counters too (two builds that do the same work). REUSE_BASE=1
# reuses the base outputs of an earlier complete call with the same WORK-DIR.
#
# Usage: scripts/check-identical.sh BASE_COMMIT [WORK-DIR]
# Lines: mctspo, deep-ga and trpo on acrobot, mountain-car, bipedal-walker and hopper at
# 2e4 steps with --threads 1 and 2; openai-es and novelty-search on acrobot, mountain-car
# and hopper at 3e4 steps with --threads 1 and 2; MCTSPO's window search (--parallel-leaves 2); MCTSPO
# at each Table 1 k = alpha (0.3, 0.5, 0.8) on the four tasks, sequential and with
# --parallel-leaves 4 (--threads 1 and 2); a checkpoint at every safe point; and runs
# stopped by SIGTERM mid-way and resumed (MCTSPO also with --parallel-leaves 4).
# Prints one `same|DIFFERENT <file>` line per file and `identical=<n>/<total>`; exit 1 if
# any file differs or is missing.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 BASE_COMMIT [WORK-DIR]" >&2; exit 2; }
here=$(cd "$(dirname "$0")/.." && pwd)
base=$(git -C "$here" rev-parse --verify "$1^{commit}")
work=${2:-$(mktemp -d)}
mkdir -p "$work"

# The base build: a worktree of BASE_COMMIT with its own target directory.
if [ ! -d "$work/base" ]; then
  git -C "$here" worktree add -q --detach "$work/base" "$base"
fi
(cd "$work/base" && cargo build --release -q)
(cd "$here" && cargo build --release -q)
base_bin=$work/base/target/release/mctspo
new_bin=$here/target/release/mctspo

# Every line: ARGS for `mctspo run` (the --out is added).
lines=()
for algo in mctspo deep-ga trpo; do
  for env in acrobot mountain-car bipedal-walker hopper; do
    for threads in 1 2; do
      lines+=("--env $env --algo $algo --steps 2e4 --seed 1 --trial 1$threads --threads $threads")
    done
    lines+=("--env $env --algo $algo --steps 2e4 --seed 2 --trial 20 --threads 2 --checkpoint-every 0.000001")
  done
done
# The ES family: a generation is 100 episodes, so 3e4 steps give several updates.
for algo in openai-es novelty-search; do
  for env in acrobot mountain-car hopper; do
    for threads in 1 2; do
      lines+=("--env $env --algo $algo --steps 3e4 --seed 1 --trial 1$threads --threads $threads")
    done
  done
done
for env in acrobot hopper; do
  lines+=("--env $env --algo mctspo --parallel-leaves 2 --steps 2e4 --seed 3 --trial 30 --threads 2")
done
# Table 1's MCTSPO grid (k = alpha, as the table1 preset sets them), long enough on the
# classic tasks for nodes to be revisited many times.
for env in acrobot mountain-car bipedal-walker hopper; do
  case $env in hopper) steps=5e4 ;; *) steps=1e5 ;; esac
  for k in 0.3 0.5 0.8; do
    lines+=("--env $env --algo mctspo --k $k --alpha $k --steps $steps --seed 5 --trial 50 --threads 1")
    for threads in 1 2; do
      lines+=("--env $env --algo mctspo --k $k --alpha $k --parallel-leaves 4 --steps $steps --seed 5 --trial 5$threads --threads $threads")
    done
  done
done

run_all() {
  local bin=$1 out=$2
  rm -rf "$out" "$out.resume.log"
  for args in "${lines[@]}"; do
    # shellcheck disable=SC2086
    "$bin" run $args --quiet --out "$out" >/dev/null
  done
  # Stopped by SIGTERM after 1.5 s (a checkpoint every 0.3 s), then resumed to the end.
  for algo in mctspo deep-ga trpo; do
    for env in mountain-car hopper; do
      local args="--env $env --algo $algo --steps 1.5e5 --seed 4 --trial 40 --threads 2 --checkpoint-every 0.3"
      # shellcheck disable=SC2086
      timeout -s TERM 1.5 "$bin" run $args --quiet --out "$out" >/dev/null 2>&1 || true
      # shellcheck disable=SC2086
      "$bin" run $args --quiet --out "$out" >/dev/null 2>>"$out.resume.log" || {
        cat "$out.resume.log" >&2
        exit 1
      }
    done
  done
  # MCTSPO at budgets that outlast the stop, sequential and with --parallel-leaves 4.
  for args in "--env mountain-car --steps 1e6" "--env acrobot --steps 1e6 --parallel-leaves 4" \
    "--env bipedal-walker --steps 2e5 --k 0.8 --alpha 0.8" "--env hopper --steps 2e6 --parallel-leaves 4"; do
    args="$args --algo mctspo --seed 4 --trial 41 --threads 2 --checkpoint-every 0.3"
    # shellcheck disable=SC2086
    timeout -s TERM 1.5 "$bin" run $args --quiet --out "$out" >/dev/null 2>&1 || true
    # shellcheck disable=SC2086
    "$bin" run $args --quiet --out "$out" >/dev/null 2>>"$out.resume.log" || {
      cat "$out.resume.log" >&2
      exit 1
    }
  done
  echo "$(basename "$out"): $(grep -c 'resumed .* from checkpoint' "$out.resume.log" || true) of 10 stopped runs resumed from a checkpoint"
}

# REUSE_BASE=1 keeps WORK-DIR's base outputs from an earlier complete call (the base build
# is the same commit, so its runs are the same bytes).
if [ "${REUSE_BASE:-0}" = 1 ] && [ -f "$work/out-base.complete" ]; then
  echo "out-base: reused from an earlier call"
else
  rm -f "$work/out-base.complete"
  run_all "$base_bin" "$work/out-base"
  touch "$work/out-base.complete"
fi
run_all "$new_bin" "$work/out-new"

# Drops the wall-clock column of a curve, and the wall-clock/build lines of a record
# (top-level keys of the pretty-printed JSON, one a line); side files stay as they are.
# Curves written before 2026-12-22 end with their last row twice (the recorder no longer
# repeats it): a base curve's repeated final row is read once, as every reader reads it.
normalise() {
  case "$1" in
    *.csv) sed 's/,[^,]*$//' "$1" | awk 'NR > 1 && $0 == prev { next } { print; prev = $0 }' >"$2" ;;
    */mctspo-k*/trial-*.json) if [ "${SAME_WORK:-0}" = 1 ]; then
      grep -v '^  "wall_s": \|^  "git_commit": ' "$1" >"$2"
    else
      grep -v '^  "wall_s": \|^  "git_commit": \|^  "safe_mutation\(s\|_tries\|_failures\)": ' "$1" >"$2"
    fi ;;
    *.json) grep -v '^  "wall_s": \|^  "git_commit": ' "$1" >"$2" ;;
    *) cp "$1" "$2" ;;
  esac
}

total=0 same=0
while IFS= read -r rel; do
  total=$((total + 1))
  if [ -f "$work/out-new/$rel" ]; then
    normalise "$work/out-base/$rel" "$work/a.tmp"
    normalise "$work/out-new/$rel" "$work/b.tmp"
    if cmp -s "$work/a.tmp" "$work/b.tmp"; then
      same=$((same + 1))
      echo "same $rel"
      continue
    fi
  fi
  echo "DIFFERENT $rel"
done < <(cd "$work/out-base" && find . -name '*.csv' -o -name '*.json' -o -name '*.params.bin' | sort)
new_files=$(cd "$work/out-new" && find . -name '*.csv' -o -name '*.json' -o -name '*.params.bin' | wc -l)
echo "identical=$same/$total new_files=$new_files"
[ "$same" -eq "$total" ] && [ "$new_files" -eq "$total" ]
