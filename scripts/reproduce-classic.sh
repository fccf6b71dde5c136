#!/usr/bin/env bash
# The classic columns of the paper's Table 1 (Acrobot, MountainCar) at the paper's budget
# (5e6 env steps a run, 8 settings, TRIALS trials), run or resumed into OUT, then the
# files docs/reproduction.md quotes: OUT/table.md (mean final best return
# +- standard error), OUT/success.md (trials reaching the goal), OUT/figure2.svg.
# Killing it loses at most a checkpoint interval of each run in flight; run it again to
# go on.
#
# Usage: scripts/reproduce-classic.sh [OUT]   (default results/table1-classic)
# Environment: TRIALS (default 10; the paper used 20), JOBS (default: all cores).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/table1-classic}
trials=${TRIALS:-10}
jobs=${JOBS:-$(nproc)}
scripts/setup.sh
cargo build --release -q
bin=target/release/mctspo
"$bin" sweep --preset table1 --envs acrobot,mountain-car --trials "$trials" --jobs "$jobs" --out "$out"
"$bin" table "$out" --stderr >"$out/table.md"
"$bin" table "$out" --stat success >"$out/success.md"
"$bin" plot "$out" --out "$out/figure2.svg"
echo "wrote $out/table.md $out/success.md $out/figure2.svg"
