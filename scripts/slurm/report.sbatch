#!/usr/bin/env bash
#SBATCH --job-name=mctspo-report
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
# The final job of a Slurm sweep (submit.sh makes it depend on the whole array with
# afterok): writes Table 1 and Figure 2 of the merged output directory,
#   DIR/table.md, DIR/table.csv (`mctspo table`) and DIR/figure2.svg (`mctspo plot`).
# Arguments: DIR. MCTSPO_BIN as for sweep.sbatch.
set -euo pipefail
out=${1:?usage: report.sbatch DIR}
bin=${MCTSPO_BIN:-${SLURM_SUBMIT_DIR:-$PWD}/target/release/mctspo}
echo "mctspo-slurm report dir=$out host=$(hostname -s) start=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
# Each file appears whole or not at all (write beside it, then rename).
"$bin" table "$out" --format md >"$out/table.md.$$.tmp"
mv -f "$out/table.md.$$.tmp" "$out/table.md"
"$bin" table "$out" --format csv >"$out/table.csv.$$.tmp"
mv -f "$out/table.csv.$$.tmp" "$out/table.csv"
"$bin" plot "$out" --out "$out/figure2.svg"
cat "$out/table.md"
echo "mctspo-slurm report wrote $out/table.md $out/table.csv $out/figure2.svg"
