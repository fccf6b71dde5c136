#!/usr/bin/env bash
# Installs what is missing, then runs the default benchmark: the quick sweep (every
# algorithm family on every task at a small budget), its table and its plot.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
out="${1:-out/quick}"
cargo build --release
bin=target/release/mctspo
"$bin" sweep --preset quick --out "$out"
"$bin" table "$out" | tee "$out/table1.md"
"$bin" plot "$out" --out "$out/figure2.svg"
echo "curves: $out/<env>/<algo>-<config>/trial-<k>.csv  table: $out/table1.md  plot: $out/figure2.svg"
