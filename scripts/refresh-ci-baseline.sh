#!/usr/bin/env bash
# Re-records ci/baseline, the CI sweep's run records that `.ci/run` compares a fresh CI
# sweep against (`mctspo compare ci/baseline NEW --stat success`). Run it in the commit
# that is meant to change results, and commit ci/baseline with that change.
# Only the run records (trial-<k>.json) are kept: compare and table read nothing else.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
bash scripts/ci-sweep.sh "$tmp/ci"
rm -rf ci/baseline
(cd "$tmp/ci" && find . -path ./.sweep -prune -o -name 'trial-*.json' -print) | sort |
  while read -r f; do
    mkdir -p "ci/baseline/$(dirname "$f")"
    cp "$tmp/ci/$f" "ci/baseline/$f"
  done
target/release/mctspo table "$tmp/ci" --stat success
echo "ci/baseline refreshed from $(git rev-parse --short HEAD): commit it with the change"
