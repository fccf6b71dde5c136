#!/usr/bin/env bash
# Preemption soak: runs a sweep uninterrupted, then the same sweep into another directory
# killed with SIGKILL every MIN..MAX seconds (uniform, from $RANDOM) and started again
# until it exits 0, and compares the two tables byte for byte.
#
# Usage: scripts/soak-kill.sh OUT-DIR [MIN MAX] -- SWEEP-ARGS...
#   e.g. scripts/soak-kill.sh /tmp/soak 2 5 -- --preset quick --envs acrobot,mountain-car \
#          --trials 1 --scale 4 --jobs 2 --checkpoint-every 1
# Prints: soak kills=<n> restarts=<n> uninterrupted_s=<s> killed_s=<s> ratio=<killed/uninterrupted> tables=same|DIFFERENT
# MCTSPO_BIN: the binary (default target/release/mctspo).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${MCTSPO_BIN:-$here/target/release/mctspo}
[ $# -ge 2 ] || { echo "usage: $0 OUT-DIR [MIN MAX] -- SWEEP-ARGS..." >&2; exit 2; }
out=$1
shift
min=2 max=5
if [ "$1" != "--" ]; then
  min=$1 max=$2
  shift 2
fi
[ "${1:-}" = "--" ] || { echo "error: expected -- before the sweep arguments" >&2; exit 2; }
shift
rm -rf "$out"
mkdir -p "$out"

t0=$(date +%s.%N)
"$bin" sweep "$@" --out "$out/uninterrupted" >"$out/uninterrupted.log" 2>&1
t1=$(date +%s.%N)

kills=0 restarts=0
while :; do
  restarts=$((restarts + 1))
  "$bin" sweep "$@" --out "$out/killed" >>"$out/killed.log" 2>&1 &
  pid=$!
  # Wait MIN..MAX seconds (in tenths), or until the sweep ends.
  span=$(((max - min) * 10 + 1))
  tenths=$((min * 10 + RANDOM % span))
  for _ in $(seq "$tenths"); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$pid" 2>/dev/null; then
    kill -KILL "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
    kills=$((kills + 1))
  else
    rc=0
    wait "$pid" || rc=$?
    [ "$rc" -eq 0 ] && break
    echo "error: the sweep exited $rc (see $out/killed.log)" >&2
    exit 1
  fi
done
t2=$(date +%s.%N)

"$bin" table "$out/uninterrupted" >"$out/uninterrupted.md"
"$bin" table "$out/killed" >"$out/killed.md"
same=same
cmp -s "$out/uninterrupted.md" "$out/killed.md" || same=DIFFERENT
resumed=$(grep -c '^resumed ' "$out/killed.log" || true)
awk -v k="$kills" -v r="$restarts" -v res="$resumed" -v a="$t0" -v b="$t1" -v c="$t2" -v s="$same" \
  'BEGIN { printf "soak kills=%d restarts=%d resumed_from_checkpoint=%d uninterrupted_s=%.1f killed_s=%.1f ratio=%.2f tables=%s\n", k, r, res, b - a, c - b, (c - b) / (b - a), s }'
[ "$same" = same ]
