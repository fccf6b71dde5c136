#!/usr/bin/env bash
# Tests the Slurm scripts for real on this machine: installs Debian's Slurm and munge if
# missing, starts a one-node cluster on localhost (munged, slurmctld, slurmd, all as
# root, every file under one temporary directory), submits a tiny sweep with submit.sh,
# waits by polling squeue, and checks that the table of the merged output equals the
# table of a local `mctspo sweep` of the same grid. Then it submits the array again and
# checks that every task skips its complete run (resume).
#
# Prints `SLURM TEST PASSED`, or `SLURM TEST SKIPPED: <reason>` (exit 0) when Slurm cannot
# be installed or a daemon does not come up within 60 s. Any failure once the cluster is
# up exits non-zero. The daemons it started are stopped by pid on exit.
#
# Environment: MCTSPO_BIN (default target/release/mctspo, built if missing),
# MCTSPO_SLURM_KEEP=1 keeps the temporary directory (logs, outputs) for inspection.
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$PWD
started=$SECONDS

say() { echo "slurm-test: $*" >&2; }
skip() {
  echo "SLURM TEST SKIPPED: $*"
  exit 0
}
fail() {
  echo "SLURM TEST FAILED: $*"
  dump_logs
  exit 1
}

tmp=""
pids=()
created_policy=0
cluster_up=0
dump_logs() {
  [ -n "$tmp" ] || return 0
  local f
  for f in "$tmp"/log/* "$tmp"/out-slurm/.sweep/logs/*; do
    [ -f "$f" ] || continue
    echo "----- $f (last 15 lines)" >&2
    tail -n 15 "$f" >&2
  done
}

cleanup() {
  local rc=$? pid i
  set +e
  if [ "$cluster_up" = 1 ]; then
    # No job may outlive the cluster (its slurmstepd would keep running).
    scancel --quiet --full --user=root 2>/dev/null
    for i in $(seq 1 30); do
      [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
      sleep 1
    done
  fi
  if [ -n "$tmp" ] && [ -d "$tmp/spool" ]; then
    # A job's slurmstepd lingers a moment after squeue drops the job; it keeps a socket
    # in the spool directory until it exits. Let them finish before stopping slurmd.
    for i in $(seq 1 100); do
      [ -z "$(find "$tmp/spool" -type s 2>/dev/null)" ] && break
      sleep 0.2
    done
  fi
  # Stop the daemons in reverse start order: slurmd, slurmctld, munged.
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    pid=${pids[i]}
    kill -TERM "$pid" 2>/dev/null || continue
    for _ in $(seq 1 100); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -KILL "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
  done
  [ "$created_policy" = 1 ] && rm -f /usr/sbin/policy-rc.d
  if [ -n "$tmp" ]; then
    if [ "${MCTSPO_SLURM_KEEP:-0}" = 1 ] || [ "$rc" -ne 0 ]; then
      say "kept $tmp"
    else
      rm -rf "$tmp"
    fi
  fi
  say "took $((SECONDS - started)) s"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# ---- the binary (a build failure is a real failure, not a skip) ----
if [ -z "${MCTSPO_BIN:-}" ]; then
  cargo build --release --bin mctspo -q
  MCTSPO_BIN=$repo/target/release/mctspo
fi
export MCTSPO_BIN
[ -x "$MCTSPO_BIN" ] || fail "MCTSPO_BIN=$MCTSPO_BIN is not an executable"

# ---- Slurm and munge, installed when missing ----
[ "$(id -u)" -eq 0 ] || skip "not root (the one-node cluster runs its daemons as root)"
need=(slurmctld slurmd sbatch squeue scontrol scancel sinfo munged munge unmunge)
missing=0
for c in "${need[@]}"; do command -v "$c" >/dev/null || missing=1; done
if [ "$missing" = 1 ]; then
  command -v apt-get >/dev/null || skip "Slurm is not installed and apt-get is missing"
  # Keep the packages' maintainer scripts from starting system daemons of their own.
  if [ ! -e /usr/sbin/policy-rc.d ]; then
    printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d
    chmod +x /usr/sbin/policy-rc.d
    created_policy=1
  fi
  say "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  timeout 300 apt-get update -qq >/dev/null 2>&1 || skip "apt-get update failed"
  timeout 600 apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null 2>&1 ||
    skip "apt-get install slurm-wlm munge failed"
  if [ "$created_policy" = 1 ]; then
    rm -f /usr/sbin/policy-rc.d
    created_policy=0
  fi
  for c in "${need[@]}"; do command -v "$c" >/dev/null || skip "$c missing after installing"; done
fi

# ---- a private one-node cluster under a temporary directory ----
tmp=$(mktemp -d /tmp/mctspo-slurm.XXXXXX)
chmod 700 "$tmp"
mkdir -p "$tmp"/{munge,state,spool,log}
chmod 700 "$tmp/munge"

# munged checks that its key is private and its directories are not writable by others.
key=$tmp/munge/munge.key
if command -v mungekey >/dev/null; then
  mungekey --create --keyfile="$key" --force >/dev/null 2>&1 || true
fi
[ -s "$key" ] || dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
chmod 400 "$key"
sock=$tmp/munge/munge.socket
munged --foreground --force --key-file="$key" --socket="$sock" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" \
  --seed-file="$tmp/munge/munged.seed" >"$tmp/log/munged.out" 2>&1 &
pids+=($!)

wait_for() { # wait_for SECONDS DESCRIPTION COMMAND...: polls COMMAND every 0.5 s
  local limit=$1 what=$2 end
  shift 2
  end=$((SECONDS + limit))
  until "$@" >/dev/null 2>&1; do
    [ "$SECONDS" -lt "$end" ] || return 1
    sleep 0.5
  done
}
alive() { kill -0 "$1" 2>/dev/null; }
munge_ok() { munge --socket="$sock" -n | unmunge --socket="$sock"; }
wait_for 60 munged munge_ok || { dump_logs; skip "munged did not start within 60 s"; }

host=$(hostname -s)
cpus=$(nproc)
# Two free TCP ports, preferring Slurm's defaults.
port_busy() { command -v ss >/dev/null && [ -n "$(ss -Hltn "sport = :$1" 2>/dev/null)" ]; }
pick_port() {
  local p=$1
  while port_busy "$p" || [ "$p" = "${2:-}" ]; do p=$((20000 + RANDOM % 40000)); done
  echo "$p"
}
ctld_port=$(pick_port 6817)
slurmd_port=$(pick_port 6818 "$ctld_port")

conf=$tmp/slurm.conf
cat >"$conf" <<CONF
ClusterName=mctspo-ci
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig=$tmp/plugstack.conf
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
MailProg=/bin/true
ReturnToService=2
MinJobAge=3600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
: >"$tmp/plugstack.conf"
export SLURM_CONF=$conf
# Nothing of the caller's Slurm environment may leak into the test's jobs.
unset SBATCH_PARTITION SBATCH_ACCOUNT SBATCH_TIMELIMIT SBATCH_QOS MCTSPO_SBATCH_ARGS MCTSPO_ARRAY_LIMIT

slurmctld -D -c -f "$conf" >"$tmp/log/slurmctld.out" 2>&1 &
pids+=($!)
ctld_pid=$!
ctld_ok() { alive "$ctld_pid" && scontrol ping | grep -q 'UP'; }
wait_for 60 slurmctld ctld_ok || { dump_logs; skip "slurmctld did not start within 60 s"; }

slurmd -D -f "$conf" >"$tmp/log/slurmd.out" 2>&1 &
pids+=($!)
slurmd_pid=$!
node_idle() { alive "$slurmd_pid" && [ "$(sinfo -h -n "$host" -o %t)" = idle ]; }
wait_for 60 slurmd node_idle || { dump_logs; skip "slurmd did not bring node $host to idle within 60 s"; }
cluster_up=1
say "cluster up after $((SECONDS - started)) s: node $host, $cpus CPU(s), ports $ctld_port/$slurmd_port"

# ---- from here on, anything wrong fails ----
grid=(--preset quick --envs mountain-car --algos mctspo,deep-ga --trials 2 --scale 0.02)
expected_runs=4

wait_queue_empty() { # wait_queue_empty SECONDS
  local end=$((SECONDS + $1)) q
  while :; do
    q=$(squeue -h -o '%i %T %r') || fail "squeue failed"
    [ -z "$q" ] && return 0
    [ "$SECONDS" -lt "$end" ] || fail "jobs still queued after $1 s: $(tr '\n' ';' <<<"$q")"
    sleep 2
  done
}
job_states() { # every JobState of a job (one per array task)
  scontrol show job "$1" | grep -o 'JobState=[A-Z_]*' | sed 's/JobState=//'
}
check_completed() { # check_completed JOBID COUNT WHAT
  local states
  states=$(job_states "$1") || fail "scontrol show job $1 failed"
  [ "$(grep -c . <<<"$states")" = "$2" ] || fail "$3: expected $2 task(s), got: $states"
  [ -z "$(grep -v '^COMPLETED$' <<<"$states")" ] || fail "$3 did not complete: $(tr '\n' ' ' <<<"$states")"
}

slurm_out=$tmp/out-slurm
line=$(scripts/slurm/submit.sh "${grid[@]}" --out "$slurm_out") || fail "submit.sh failed"
say "submitted: $line"
array=$(sed -n 's/.*array=\([0-9]*\).*/\1/p' <<<"$line")
report=$(sed -n 's/.*report=\([0-9]*\).*/\1/p' <<<"$line")
runs=$(sed -n 's/.*runs=\([0-9]*\).*/\1/p' <<<"$line")
[ -n "$array" ] && [ -n "$report" ] || fail "cannot read job ids from: $line"
[ "$runs" = "$expected_runs" ] || fail "expected $expected_runs runs, submit.sh says $runs"
wait_queue_empty 600
check_completed "$array" "$expected_runs" "array $array"
check_completed "$report" 1 "report job $report"

logs=$slurm_out/.sweep/logs
for i in $(seq 0 $((expected_runs - 1))); do
  f=$logs/${array}_$i.log
  [ -f "$f" ] || fail "missing per-task log $f"
  grep -q "ran=1 skipped_complete=0 failed=0" "$f" || fail "task $i did not run its run: $(cat "$f")"
done
[ -f "$logs/$report-report.log" ] || fail "missing report log"
svg=$slurm_out/figure2.svg
[ -s "$svg" ] || fail "the report job wrote no $svg"
head -c 100 "$svg" | grep -q '<svg\|<?xml' || fail "$svg is not an SVG"
grep -q mountain-car "$svg" || fail "$svg has no mountain-car panel"

# The same grid, locally, into another directory.
local_out=$tmp/out-local
"$MCTSPO_BIN" sweep "${grid[@]}" --jobs "$cpus" --out "$local_out" >"$tmp/log/local-sweep.log" 2>&1 ||
  fail "local sweep failed: $(tail -n 3 "$tmp/log/local-sweep.log")"
for fmt in md csv; do
  "$MCTSPO_BIN" table "$slurm_out" --format "$fmt" >"$tmp/table-slurm.$fmt" 2>/dev/null
  "$MCTSPO_BIN" table "$local_out" --format "$fmt" >"$tmp/table-local.$fmt" 2>/dev/null
  [ -s "$tmp/table-local.$fmt" ] || fail "empty local $fmt table"
  diff -u "$tmp/table-local.$fmt" "$tmp/table-slurm.$fmt" >&2 ||
    fail "the $fmt table of the Slurm sweep differs from the local one"
  cmp -s "$tmp/table-local.$fmt" "$slurm_out/table.$fmt" ||
    fail "the report job's table.$fmt differs from the local table"
done
cmp -s "$slurm_out/.sweep/plan.txt" "$local_out/.sweep/plan.txt" ||
  fail ".sweep/plan.txt of the Slurm sweep differs from the local one"

# Resume: the same submission again skips every complete run.
line2=$(scripts/slurm/submit.sh "${grid[@]}" --out "$slurm_out") || fail "second submit.sh failed"
array2=$(sed -n 's/.*array=\([0-9]*\).*/\1/p' <<<"$line2")
report2=$(sed -n 's/.*report=\([0-9]*\).*/\1/p' <<<"$line2")
wait_queue_empty 300
check_completed "$array2" "$expected_runs" "resubmitted array $array2"
check_completed "$report2" 1 "second report job $report2"
for i in $(seq 0 $((expected_runs - 1))); do
  grep -q "ran=0 skipped_complete=1 failed=0" "$logs/${array2}_$i.log" ||
    fail "resubmitted task $i did not skip its complete run"
done
"$MCTSPO_BIN" table "$slurm_out" --format md >"$tmp/table-slurm2.md" 2>/dev/null
cmp -s "$tmp/table-local.md" "$tmp/table-slurm2.md" || fail "the table changed after resubmitting"

say "table (identical for Slurm and local):"
cat "$tmp/table-slurm.md" >&2
echo "SLURM TEST PASSED"
