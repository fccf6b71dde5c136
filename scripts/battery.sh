#!/usr/bin/env bash
# shellcheck disable=SC2054 # the commas inside flag values (--envs a,b) are meant
# Adversarial battery (issue 27, the second reliability round): tries the binary as an
# adversarial user would and counts the cases that break the contract of docs/design.md
# §5-6: bad input gives exit 2 with exactly one `error:` line on stderr, the first line
# (clap's usage text may follow) or the last one (a sweep's `not overwritten ...` lines,
# one per run, come first), never a panic, abort, signal death or hang, and nothing lost
# or torn (a `complete` record always has its whole curve and its side file), and no
# number on stderr hundreds of digits long. Exit 1 is allowed where the design gives it
# (check, compare, replay, a sweep with failed runs or runs it left undone).
#
# Usage: scripts/battery.sh [--bin PATH] [--out DIR] [--kinds K1,K2] [--timeout S]
#   --bin      the binary (default target/release/mctspo of this tree)
#   --out      work directory (default: a new /tmp/mctspo-battery.XXXXXX); emptied first
#   --kinds    only these kinds: args,env,flags,records,curves,params,ckpt,thresholds,
#              actions,model,pipes,signals,concurrent (default: all)
#   --timeout  seconds each plain case may take (default 30; a hang is a failure)
#
# Kinds:
#   args        command-line structure: no subcommand, unknown ones, missing required,
#               repeated flags, flags given a value they do not take
#   env         bad RAYON_NUM_THREADS / MCTSPO_SIMD
#   flags       every value-taking flag of every subcommand (read from `<cmd> -h`) and every
#               positional, with a list of bad values, on a tiny budget
#   records, curves, params
#               a damaged run record / curve csv / params.bin in a copy of a small sweep,
#               then table, table csv, plot, export, check, compare (both ways), replay
#               and a resumed sweep (which must end whole and give the reference table)
#   ckpt        a damaged mid-run checkpoint, then the run again: it must warn, start over
#               and give the uninterrupted run's curve
#   thresholds  damaged thresholds files for `check`
#   actions     damaged action files for `rollout`
#   model       damaged MJCF files for `rollout --model` / `run --model`
#   pipes       closed or full stdout/stderr (| head -c0, 2>&1 | head -1, >&-, >/dev/full)
#   signals     SIGTERM/SIGINT once and twice (and SIGKILL, SIGSTOP) to a sweep or a run
#               mid-run; the resume must exit 0 and give the same curves (wall_s aside),
#               side files and table as an uninterrupted sweep
#   concurrent  two or three sweeps of one grid into one --out at once, a run beside a
#               sweep of the same run, two runs of one run, shards side by side, readers
#               beside a writer: every run once, tables and curves as the reference
#
# Output: one `FAIL <kind> <id>: <why>` line per failing case followed by `  repro: <cmd>`
# (case directories of failing cases are kept under OUT/cases), and a closing
#   battery cases=<M> failing=<N> <kind>=<failing>/<cases> ... runtime_s=<s>
#     [failing_by_what=<first word of why>:<n>,...]
# Every case is listed in OUT/results.tsv. Exit 0 when nothing failed, 1 otherwise.
set -uo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
bin=$here/target/release/mctspo
out=
kinds=all
tmo=30
while [ $# -gt 0 ]; do
  case $1 in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --kinds) kinds=$2; shift 2 ;;
    --timeout) tmo=$2; shift 2 ;;
    -h | --help) sed -n '3,/^set -uo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "error: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
[ -x "$bin" ] || { echo "error: no executable binary at $bin" >&2; exit 2; }
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
[ -n "$out" ] || out=$(mktemp -d /tmp/mctspo-battery.XXXXXX)
mkdir -p "$out"
out=$(cd "$out" && pwd)
rm -rf "${out:?}/cases" "${out:?}/fix" "$out/results.tsv"
mkdir -p "$out/cases" "$out/fix"
fix=$out/fix
results=$out/results.tsv
: >"$results"
memkb=4000000 # address-space cap of every case: a runaway allocation aborts, not the box
t_start=$(date +%s)
ncase=0

want() { [ "$kinds" = all ] || [[ ",$kinds," == *",$1,"* ]]; }

# q ARGS...: the arguments as one shell-quoted command string.
q() {
  local s='' a
  for a in "$@"; do s+="$(printf '%q' "$a") "; done
  printf '%s' "${s% }"
}

# record KIND ID VERDICT WHY REPRO
record() {
  printf '%s\t%s\t%s\t%s\t%s\n' "$1" "$2" "$3" "${4//$'\t'/ }" "${5//$'\n'/ }" >>"$results"
  if [ "$3" = FAIL ]; then
    printf 'FAIL %s %s: %s\n  repro: %s\n' "$1" "$2" "$4" "$5"
  fi
}

# new_case KIND: a fresh case directory (with ./adir, a directory, and ./afile, a file);
# sets CASE_ID and CASE_DIR.
new_case() {
  ncase=$((ncase + 1))
  CASE_ID=$(printf '%s-%04d' "$1" "$ncase")
  CASE_DIR=$out/cases/$CASE_ID
  mkdir -p "$CASE_DIR/adir"
  printf 'not a directory\n' >"$CASE_DIR/afile"
}

# integrity DIR: prints one line per problem with the run records under DIR (a complete
# record whose curve is missing, torn or disagrees with it, a missing side file).
integrity() {
  local j c es br pf
  while IFS= read -r -d '' j; do
    grep -q '^  "status": "complete",$' "$j" 2>/dev/null || continue
    c=${j%.json}.csv
    if [ ! -f "$c" ]; then echo "complete record without curve: ${j#"$1"/}"; continue; fi
    es=$(sed -n 's/^  "env_steps": \([0-9]*\),$/\1/p' "$j")
    br=$(sed -n 's/^  "best_return": \(.*\),$/\1/p' "$j")
    awk -F, -v es="$es" -v br="$br" -v f="${c#"$1"/}" '
      { sub(/\r$/, "") }
      NR == 1 { if ($0 != "env,algo,config,trial,env_steps,episodes,best_return,wall_s") { print f ": bad header"; bad = 1; exit } next }
      NF != 8 { print f ": row " NR " has " NF " fields"; bad = 1; exit }
      n > 0 && $5 + 0 < prev { print f ": env_steps go back at row " NR; bad = 1; exit }
      { prev = $5 + 0; last = $5; lastbr = $7; n++ }
      END { if (bad) exit
            if (n == 0) print f ": no rows"
            else { if (last != es) print f ": last env_steps " last " != record " es
                   if (lastbr + 0 != br + 0) print f ": last best_return " lastbr " != record " br } }' "$c"
    pf=$(sed -n 's/^ *"params_file": "\(.*\)",\{0,1\}$/\1/p' "$j")
    if [ -n "$pf" ] && [ ! -f "$(dirname "$j")/$pf" ]; then echo "complete record without its side file $pf: ${j#"$1"/}"; fi
  done < <(find "$1" -name '*.json' -not -path '*/.sweep/*' -print0 2>/dev/null)
}

# judge RC SECONDS ERRFILE OUTFILE ALLOW1: the contract on one exit; sets WHY ('' = OK).
judge() {
  local rc=$1 secs=$2 err=$3 outf=$4 allow1=$5 nerr first
  WHY=
  nerr=$(grep -c '^error:' "$err" 2>/dev/null)
  first=$(head -n 1 "$err" 2>/dev/null)
  if grep -q 'panicked at' "$err" "$outf" 2>/dev/null || [ "$rc" -eq 101 ]; then
    WHY="panic (exit $rc): $(grep -m1 'panicked at' "$err" "$outf" 2>/dev/null | cut -c1-200)"
  elif [ "$secs" -ge "$tmo" ]; then
    WHY="hang (killed after ${secs}s, exit $rc)"
  elif grep -q 'Press Enter' "$err" "$outf" 2>/dev/null; then
    WHY="MuJoCo's Press-Enter exit (exit $rc)"
  elif grep -Eq '[0-9]{40}' "$err" 2>/dev/null; then
    WHY="unreadable number (40+ digits) on stderr (exit $rc): $(grep -m1 -Eo '.{0,40}[0-9]{40}' "$err" | head -n 1 | cut -c1-80)..."
  elif [ "$rc" -ge 128 ]; then
    WHY="died by signal $((rc - 128)) (exit $rc): $(tail -n 1 "$err" | cut -c1-200)"
  elif [ "$rc" -eq 2 ]; then
    if [ "$nerr" -ne 1 ]; then
      WHY="exit 2 with $nerr error: lines: $(printf '%s' "$first" | cut -c1-120)"
    elif [[ $first != error:* ]] && [ "$(grep -n '^error:' "$err" | cut -d: -f1)" != "$(grep -c '' "$err")" ]; then
      WHY="exit 2 but the error: line is neither the first nor the last stderr line ($(printf '%s' "$first" | cut -c1-120))"
    fi
  elif [ "$rc" -eq 0 ]; then
    [ "$nerr" -eq 0 ] || WHY="exit 0 with $nerr error: line(s): $(grep -m1 '^error:' "$err" | cut -c1-160)"
  elif [ "$rc" -eq 1 ] && [ "$allow1" = 1 ]; then
    [ "$nerr" -le 1 ] || WHY="exit 1 with $nerr error: lines"
  else
    WHY="unexpected exit $rc: $(head -n 1 "$err" | cut -c1-160)"
  fi
}

# case_cmd KIND ALLOW1 CHECK CMD: runs the shell command CMD in a fresh case directory
# under `timeout`; CHECK=2 also checks the records it leaves whatever the exit (and on
# exit 0 that none says running), CHECK=1 only after exit 0 (a resume that refused or
# failed says so; what it left is not claimed whole).
case_cmd() {
  local kind=$1 allow1=$2 check=$3 cmd=$4 rc t0 secs bad
  new_case "$kind"
  t0=$(date +%s)
  (cd "$CASE_DIR" && ulimit -v "$memkb" && exec timeout -k 5 "$tmo" bash -c "$cmd") \
    >"$CASE_DIR/.out" 2>"$CASE_DIR/.err" </dev/null
  rc=$?
  secs=$(($(date +%s) - t0))
  judge "$rc" "$secs" "$CASE_DIR/.err" "$CASE_DIR/.out" "$allow1"
  if [ -z "$WHY" ] && { [ "$check" = 2 ] || { [ "$check" = 1 ] && [ "$rc" -eq 0 ]; }; }; then
    bad=$(integrity "$CASE_DIR" | head -n 3 | tr '\n' ';')
    if [ -n "$bad" ]; then
      WHY="torn: $bad"
    elif [ "$rc" -eq 0 ] && grep -rlq '^  "status": "running",$' --include='*.json' "$CASE_DIR" 2>/dev/null; then
      WHY="exit 0 but a record says running"
    fi
  fi
  finish_case "$kind" "$rc" "cd $(q "$CASE_DIR") && $cmd"
}

# finish_case KIND RC REPRO: records the verdict in WHY; an OK case's directory goes.
finish_case() {
  if [ -z "$WHY" ]; then
    record "$1" "$CASE_ID" OK "exit $2" "$3"
    rm -rf "${CASE_DIR:?}"
  else
    record "$1" "$CASE_ID" FAIL "$WHY" "$3"
  fi
}

B=$(q "$bin")
long=$(printf 'x%.0s' $(seq 10000))

# --- fixtures ------------------------------------------------------------------------
# A small sweep (every family but novelty search, two tasks, two trials) for the report
# commands and the damage cases, its table, and a thresholds file it passes.
FIXGRID=(--preset quick --envs acrobot,mountain-car --algos mctspo,deep-ga,trpo,openai-es --trials 2 --scale 0.005 --jobs 2 --checkpoint-every 0)
FIXG=$(q "${FIXGRID[@]}")
"$bin" sweep "${FIXGRID[@]}" --out "$fix/sweep" >"$fix/sweep.log" 2>&1 ||
  { echo "error: the fixture sweep failed (see $fix/sweep.log)" >&2; exit 2; }
"$bin" table "$fix/sweep" >"$fix/sweep.md" || { echo "error: table of the fixture failed" >&2; exit 2; }
printf 'env,algo,config,min_mean_best_return\nacrobot,mctspo,*,-1\nmountain-car,trpo,kl0.1,-10\n' >"$fix/thr.csv"
printf 'a0\n0.5\n-1\n1\n0\n' >"$fix/act1.csv"
cp "$here/models/hopper.xml" "$fix/hopper.xml" 2>/dev/null || true
printf 'a0,a1,a2\n0.1,0.2,0.3\n-0.1,0.5,1\n' >"$fix/act3.csv"
rec=acrobot/trpo-kl0.1/trial-0   # the damaged run (it has a params.bin)
rec2=acrobot/mctspo-k0.5_a0.5_c1.414/trial-1
# cut_curves DIR: every curve under DIR without its wall_s column, and every side file's
# checksum, as one text (for comparing whole sweeps).
cut_curves() {
  (cd "$1" && find . -type f -name '*.csv' -not -path './.sweep/*' | LC_ALL=C sort | while IFS= read -r f; do
    echo "== $f"; cut -d, -f1-7 "$f"
  done
  find . -type f -name '*.params.bin' | LC_ALL=C sort | xargs -r sha256sum)
}

# --- args ----------------------------------------------------------------------------
if want args; then
  for c in "" "--nope" "nope" "help nope" "-V extra" "envs extra" "envs --nope" \
    "run" "sweep" "table" "plot" "export" "check" "compare" "replay" "rollout" \
    "run --env acrobot" "run --env acrobot --algo mctspo" "sweep --out o" "plot $(q "$fix/sweep")" \
    "export $(q "$fix/sweep")" "check $(q "$fix/sweep")" "compare $(q "$fix/sweep")" \
    "rollout --env acrobot" "table $(q "$fix/sweep") extra" "replay a b" \
    "run --env acrobot --algo mctspo --steps 1000 --quiet --out o extra" \
    "run --env acrobot --algo mctspo --steps 1000 --quiet=yes --out o" \
    "sweep --preset quick --envs acrobot --algos mctspo --trials 1 --scale 0.002 --dry-run=1 --out o" \
    "sweep --preset quick --envs acrobot --algos mctspo --trials 1 --scale 0.002 --dry-run --list --out o" \
    "sweep --preset quick --envs acrobot --algos mctspo --trials 1 --scale 0.002 --dry-run --estimate --out o" \
    "sweep --preset quick --envs acrobot --algos mctspo --trials 1 --scale 0.002 --only 0 --shard 0/2 --out o" \
    "sweep --preset quick --envs acrobot --algos mctspo --trials 1 --scale 0.002 --estimate --jobs 1 --out o" \
    "sweep --preset quick --envs acrobot --algos mctspo --trials 1 --scale 0.002 --quiet --out o" \
    "table $(q "$fix/sweep") --stderr --stderr" "table $(q "$fix/sweep") --ci --stderr --format csv" \
    "plot $(q "$fix/sweep") --out p.svg --logx --logx" "plot $(q "$fix/sweep") --out p.svg --by-param y_goal --logx" \
    "plot $(q "$fix/sweep") --out p.svg --stat mean" "table $(q "$fix/sweep") --by-param power --stat steps-to-goal" \
    "run --env=acrobot --algo=mctspo --steps=1000 --quiet --out=o" "run --env acrobot --algo mctspo --steps 1000 --quiet --out o -- x" \
    "run --env acrobot --algo mctspo --steps 1000 --quiet --out o --param" "bench --what" \
    "run --env acrobot --algo mctspo --algo trpo --steps 1000 --quiet --out o" \
    "run --env acrobot --algo trpo --k 0.5 --steps 1000 --quiet --out o" \
    "run --env acrobot --algo deep-ga --max-kl 0.1 --steps 1000 --quiet --out o" \
    "run --env acrobot --algo mctspo --steps 1000 --quiet --out o --rerun-mismatched --rerun-mismatched" \
    "run --env acrobot --algo deep-ga --episodes-per-eval 20 --steps 1000 --quiet --out o" \
    "run --env acrobot --algo trpo --batch 5000 --steps 1000 --quiet --out o" \
    "run --env acrobot --algo mctspo --param horizon=1000000 --steps 1000 --quiet --out o" \
    "run --env acrobot --algo mctspo --param horizon=1 --steps 1 --quiet --out o" \
    "run --env hopper --algo mctspo --model $(q "$fix/hopper.xml") --steps 1000 --quiet --out o" \
    "run --env acrobot --algo mctspo --model $(q "$fix/hopper.xml") --steps 1000 --quiet --out o" \
    "sweep --preset quick --envs acrobot --algos mctspo --model $(q "$fix/hopper.xml") --trials 1 --scale 0.002 --out o" \
    "sweep --preset table1 --dry-run --out o" "sweep --preset difficulty --dry-run --out o" \
    "sweep --preset table1-best --dry-run --out o" "sweep --preset table1 --trials 10000 --dry-run --out o" \
    "sweep --preset quick --scale 1e300 --out o" "sweep --preset quick --scale 1e300 --dry-run --out o" \
    "sweep --preset quick --scale=-1e300 --dry-run --out o" "compare $(q "$fix/sweep") $(q "$fix/sweep") --alpha 1e300" \
    "sweep --preset table1 --trials 10000 --param y_goal=1,1.1,1.2,1.3,1.4,1.5,1.6,1.7,1.8,1.9 --dry-run --out o" \
    "sweep --preset quick --envs acrobot --algos deep-ga --configs k0.5_a0.5_c1.414 --dry-run --out o" \
    "sweep --preset quick --envs hopper --algos mctspo --param y_goal=1 --dry-run --out o" \
    "table ." "table adir" "export adir --out adir/e" "compare adir adir" "check adir --thresholds $(q "$fix/thr.csv")" \
    "export $(q "$fix/sweep") --out adir/" "export $(q "$fix/sweep") --out afile/e" \
    "run --env acrobot --algo mctspo --steps 1000 --quiet --out afile/sub" \
    "run --env acrobot --algo mctspo --steps 1000 --quiet --out $(q "$long")/x" \
    "run --env acrobot --algo mctspo --steps 1000 --quiet --out /proc/self" \
    "run --env acrobot --algo mctspo --steps 1000 --quiet --out /dev/null"; do
    # shellcheck disable=SC2086
    case_cmd args 1 2 "exec $B $c"
  done
fi

# --- env -----------------------------------------------------------------------------
if want env; then
  for v in "" 0 -1 abc 1.5 100000 18446744073709551616 1e300; do
    case_cmd env 0 2 "RAYON_NUM_THREADS=$(q "$v") exec $B run --env acrobot --algo deep-ga --steps 1000 --quiet --out o"
    case_cmd env 0 2 "RAYON_NUM_THREADS=$(q "$v") exec $B sweep --preset quick --envs acrobot --algos trpo --trials 1 --scale 0.002 --out o"
  done
  for v in "" garbage baseline scalar avx512 neon sse2 AVX2; do
    case_cmd env 0 2 "MCTSPO_SIMD=$(q "$v") exec $B run --env acrobot --algo trpo --steps 1000 --quiet --out o"
  done
fi

# --- flags ---------------------------------------------------------------------------
# flags_of CMD: `NAME TAGS` for every value-taking flag of `mctspo CMD -h` (TAGS: the
# algorithms a flag applies to, from its `[a, b]` prefix, comma-joined, or -).
flags_of() {
  "$bin" "$1" -h 2>/dev/null | awk '
    function flush() { if (name != "") print name, (tags == "" ? "-" : tags); name = ""; tags = "" }
    /^Options:/ { opt = 1; next }
    !opt { next }
    /^ +(-[A-Za-z], )?--[a-z0-9-]+ </ {
      flush(); line = $0; sub(/^ +(-[A-Za-z], )?--/, "", line)
      name = line; sub(/ .*/, "", name); rest = line; sub(/^[^>]*> */, "", rest)
      pend = (rest == ""); if (!pend) tags = tagsof(rest); next }
    /^ +(-[A-Za-z], )?--[a-z0-9-]+/ { flush(); next }
    pend { pend = 0; tags = tagsof($0) }
    function tagsof(s,   t) { if (match(s, /^ *\[[a-z, -]+\] /)) { t = substr(s, RSTART, RLENGTH); gsub(/[][ ]/, "", t); if (t !~ /values/) return t } return "" }
    END { flush() }'
}
generic=("" "-1" "0" "nan" "inf" "-inf" "1e300" "1e-300" "abc" "18446744073709551616" "1.5" "$long"
  "no/such/path" "adir" "afile" "-0" " 1" "0x10" "1,2" "/dev/null" $'\xff\xfe' $'a\nb')
extra_param=("y_goal=nan" "y_goal=" "=1" "nope=1" "horizon=0" "horizon=1e300" "horizon=1.5" "y_goal=1e300"
  "y_goal=-inf" "horizon=1000001" "y_goal" "y_goal=1=2" "power=0.002" "y_goal=1,1" "y_goal=1,nan" "y_goal=,")
extra_set=("mctspo.k=" "mctspo.k=abc" "nope.k=1" "mctspo.nope=1" "mctspo.k=0" "mctspo.k=1,1" "acrobot.steps=0"
  "acrobot.steps=1e300" "acrobot.steps=1.5" "nope.steps=10" "mctspo" ".=" "mctspo.k=nan" "deep-ga.population=0"
  "acrobot.steps=100" "mctspo.k=0.1,0.2" "mctspo.alpha=2" "trpo.max-kl=0.1" "mctspo.steps=100")
extra_list=("acrobot," "," "acrobot,acrobot" "ACROBOT" "acrobot@y_goal=1" "k9_a9_c9" "deep-ga-p100" "mctspo,mctspo"
  "mctspo-k0.5_a0.5_c1.414" "hopper")
extra_shard=("0/0" "1/1" "2/1" "-1/2" "0/2/3" "a/b" "0/18446744073709551616" "/" "0/2" "1/2" "0/1000000")
extra_only=("99999" "1" "18446744073709551615")

# base_of CMD ALGO: the tiny, valid command the flag cases start from (shell words).
base_of() {
  case $1 in
    rollout) echo "rollout --env acrobot --actions $(q "$fix/act1.csv") --out roll.csv" ;;
    run) echo "run --env acrobot --algo $2 --steps 1000 --checkpoint-every 0 --quiet --out o" ;;
    sweep) echo "sweep --preset quick --envs acrobot --algos ${2/mctspo/mctspo} --trials 1 --scale 0.002 --jobs 1 --checkpoint-every 0 --out o" ;;
    table) echo "table $(q "$fix/sweep")" ;;
    plot) echo "plot $(q "$fix/sweep") --out p.svg" ;;
    export) echo "export $(q "$fix/sweep") --out e" ;;
    check) echo "check $(q "$fix/sweep") --thresholds $(q "$fix/thr.csv")" ;;
    compare) echo "compare $(q "$fix/sweep") $(q "$fix/sweep")" ;;
    replay) echo "replay $(q "$fix/sweep/$rec.json")" ;;
    bench) echo "bench --env acrobot --what env --seconds 0.2" ;;
  esac
}

# with_flag BASE FLAG VALUE...: BASE with --FLAG's value replaced (or the flag appended);
# no VALUE: the flag given last with its value missing; two VALUEs: given twice.
with_flag() {
  local base=$1 flag=$2 v
  shift 2
  if [ $# -eq 0 ]; then printf '%s --%s' "$base" "$flag"; return; fi
  # drop an existing `--flag VALUE` pair (values in base are single words)
  base=$(printf '%s' "$base" | sed -E "s/ --$flag [^ ]+//")
  for v in "$@"; do base+=" --$flag $(q "$v")"; done
  printf '%s' "$base"
}

if want flags; then
  for cmd in rollout run sweep table plot export check compare replay bench; do
    while read -r flag tags; do
      [ -n "$flag" ] || continue
      algo=mctspo
      if [ "$tags" != - ]; then algo=${tags%%,*}; fi
      [ "$cmd" = sweep ] && [ "$flag" = algos ] && algo=mctspo
      base=$(base_of "$cmd" "$algo")
      vals=("${generic[@]}")
      case $flag in
        param) vals+=("${extra_param[@]}") ;;
        set) vals+=("${extra_set[@]}") ;;
        envs | algos | configs) vals+=("${extra_list[@]}") ;;
        shard) vals+=("${extra_shard[@]}") ;;
        only) vals+=("${extra_only[@]}") ;;
      esac
      allow1=0
      case $cmd in check | compare | replay | sweep) allow1=1 ;; esac
      for v in "${vals[@]}"; do
        case_cmd flags "$allow1" 2 "exec $B $(with_flag "$base" "$flag" "$v")"
      done
      case_cmd flags "$allow1" 2 "exec $B $(with_flag "$base" "$flag" 1 2)"
      case_cmd flags "$allow1" 2 "exec $B $(with_flag "$base" "$flag")"
    done < <(flags_of "$cmd")
  done
  # Positionals: each replaced by every bad value.
  for v in "${generic[@]}"; do
    case_cmd flags 0 0 "exec $B table $(q "$v")"
    case_cmd flags 0 0 "exec $B plot $(q "$v") --out p.svg"
    case_cmd flags 0 0 "exec $B export $(q "$v") --out e"
    case_cmd flags 1 0 "exec $B check $(q "$v") --thresholds $(q "$fix/thr.csv")"
    case_cmd flags 1 0 "exec $B compare $(q "$v") $(q "$fix/sweep")"
    case_cmd flags 1 0 "exec $B compare $(q "$fix/sweep") $(q "$v")"
    case_cmd flags 1 0 "exec $B replay $(q "$v")"
  done
fi

# --- damaged records, curves, side files -----------------------------------------------
# damage_cases KIND NAME SNIPPET: copies the fixture sweep to ./d in a case directory per
# command, applies SNIPPET there (cwd = d; $F = the damaged run's path without extension),
# then runs one command per case; the resumed sweep must end whole with the reference table.
damage_cases() {
  local kind=$1 name=$2 snip=$3 prep dcmd
  prep="cp -a $(q "$fix/sweep") d && (cd d && F=$(q "$rec") && F2=$(q "$rec2") && $snip) || exit 99"
  for dcmd in "table d" "table d --format csv" "table d --stat success" "plot d --out p.svg" \
    "export d --out e" "check d --thresholds $(q "$fix/thr.csv")" "compare $(q "$fix/sweep") d" \
    "compare d $(q "$fix/sweep")" "replay d/$rec.json"; do
    case_cmd "$kind" 1 0 "$prep; exec $B $dcmd"
  done
  # The resume: exit 0, every record whole, and the fixture's table (its report must not
  # fail); or exit 2 (a kept record of another plan) or 1 (a failed run), one error line.
  [ "${4:-}" = noresume ] && return
  case_cmd "$kind" 1 1 "$prep; $B sweep $FIXG --out d >/dev/null || exit; $B table d >t.md || { echo 'BATTERY: table fails after a resume that exited 0' >&2; exit 3; }; cmp -s t.md $(q "$fix/sweep.md") || { echo 'BATTERY: the resumed table differs from the reference' >&2; exit 3; }"
}
garbage="dd if=$B bs=1 skip=200000 count=400 status=none"

if want records; then
  # shellcheck disable=SC2016 # expanded later, inside the case's shell
  R='"$F.json"'
  for d in \
    ": >$R" "truncate -s \$((\$(stat -c %s $R) / 2)) $R" "truncate -s -1 $R" "truncate -s -2 $R" "$garbage of=$R" \
    "printf '\\xff\\xfe' | dd of=$R bs=1 seek=12 conv=notrunc status=none" \
    "sed -i 's/\"status\": \"complete\"/\"status\": \"bogus\"/' $R" "sed -i '/\"status\":/d' $R" \
    "sed -i 's/^  \"env_steps\": [0-9]*/  \"env_steps\": -1/' $R" "sed -i 's/^  \"env_steps\": [0-9]*/  \"env_steps\": 1e300/' $R" \
    "sed -i 's/^  \"env_steps\": [0-9]*/  \"env_steps\": \"abc\"/' $R" "sed -i 's/^  \"env_steps\": [0-9]*/  \"env_steps\": 7/' $R" \
    "sed -i 's/^  \"best_return\": [^,]*/  \"best_return\": NaN/' $R" "sed -i 's/^  \"best_return\": [^,]*/  \"best_return\": 1e999/' $R" \
    "sed -i 's/^  \"best_return\": [^,]*/  \"best_return\": 12345/' $R" \
    "sed -i 's/^  \"budget\": [0-9]*/  \"budget\": 0/' $R" "sed -i 's/^  \"env\": \"acrobot\"/  \"env\": \"nope\"/' $R" \
    "sed -i 's/^  \"algo\": \"trpo\"/  \"algo\": \"nope\"/' $R" "sed -i 's/^  \"config_label\": \"kl0.1\"/  \"config_label\": \"..\\/..\\/x\"/' $R" \
    "sed -i 's/^  \"trial\": 0/  \"trial\": 18446744073709551616/' $R" "sed -i 's/^  \"trial\": 0/  \"trial\": 5/' $R" \
    "sed -i 's/^  \"status\": \"complete\",/  \"status\": \"complete\", \"status\": \"running\",/' $R" \
    "echo '[]' >$R" "echo null >$R" "printf '%.0s[' \$(seq 100000) >$R" \
    "sed -i 's/\"params_file\": \"[^\"]*\"/\"params_file\": \"..\\/..\\/..\\/..\\/..\\/..\\/etc\\/passwd\"/' $R" \
    "sed -i 's/\"params_file\": \"[^\"]*\"/\"params_file\": \"nope.bin\"/' $R" \
    "sed -i 's/^{/{ \"zz_unknown\": [1,2,3],/' $R" "sed -i 's/\"status\": \"complete\"/\"status\": \"running\"/' $R && rm \"\$F.csv\"" \
    "sed -i 's/\"status\": \"complete\"/\"status\": \"failed\"/' $R" "rm $R && mkdir $R" "rm $R && ln -s trial-0.json $R" \
    "echo '{\"note\": 1}' >acrobot/notes.json" "sed -i 's/\"max_kl\": 0.1/\"max_kl\": 0.2/' $R" \
    "sed -i 's/\"count\": \"nominal\"/\"count\": \"real\"/' $R" "sed -i 's/\"seed\": 0/\"seed\": 3/' $R" \
    "sed -i 's/\"version\": \"[^\"]*\"/\"version\": \"0.0.0\"/' $R" "cp \"\$F2.json\" $R" \
    "ln -sf /dev/zero $R" "rm $R" "cp $R \"\$F.json.tmp\" && truncate -s 10 \"\$F.json.tmp\"" \
    "sed -i 's/\"status\": \"complete\"/\"status\": \"running\"/' $R && echo \"pid=999999 host=\$(hostname)\" >\"\$F.claim\"" \
    "echo garbage >\"\$F.claim\"" "mkdir \"\$F.claim\"" "echo 'pid=999999 host=x' >\"\$F.claim.takeover\""; do
    nr=
    [[ $d == *notes.json* ]] && nr=noresume # a stray .json is the user's; reports refuse it
    damage_cases records "$d" "$d" $nr
  done
  # A dead claimant's claim with an empty takeover lock (a crash between creating and
  # writing it): young, the resume must not exit 0 with the run undone; old, it is taken.
  dead_claim="sed -i 's/\"status\": \"complete\"/\"status\": \"running\"/' $R && p=\$(sh -c 'echo \$\$') && echo \"pid=\$p host=\$(cat /etc/hostname)\" >\"\$F.claim\" && : >\"\$F.claim.takeover\""
  damage_cases records "$dead_claim" "$dead_claim"
  damage_cases records "$dead_claim && touch -d '-2 min' \"\$F.claim.takeover\"" "$dead_claim && touch -d '-2 min' \"\$F.claim.takeover\""
  # Records no run writes are damaged, not of another plan: the resume must exit 0, keep
  # the damaged file aside as .damaged, and give the reference table.
  for d in "sed -i 's/^  \"budget\": [0-9]*/  \"budget\": 0/' $R" "sed -i 's/\"max_kl\": 0.1/\"max_kl\": \"big\"/' $R" \
    "sed -i 's/\"k\": 0.5/\"k\": \"big\"/' \"\$F2.json\"" "sed -i 's/\"max_kl\": 0.1/\"max_kl\": -1/' $R" \
    "sed -i 's/\"horizon\": [0-9.]*/\"horizon\": \"long\"/' $R"; do
    prep="cp -a $(q "$fix/sweep") d && (cd d && F=$(q "$rec") && F2=$(q "$rec2") && $d) || exit 99"
    case_cmd records 1 1 "$prep; $B sweep $FIXG --out d >/dev/null 2>sweep.err; rc=\$?; [ \$rc -eq 0 ] || { echo \"BATTERY: the resume exited \$rc on a damaged record: \$(grep -m1 'error:\|not overwritten' sweep.err | cut -c1-160)\" >&2; exit 3; }; [ -n \"\$(find d -name 'trial-*.json.damaged')\" ] || { echo 'BATTERY: the damaged record was not kept aside as .damaged' >&2; exit 3; }; $B table d >t.md && cmp -s t.md $(q "$fix/sweep.md") || { echo 'BATTERY: the resumed table differs from the reference' >&2; exit 3; }"
  done
  # A seed chain whose folded parameters overflow: replay must refuse it (exit 2).
  chain="perl -0pi -e 's/\"chain\": \\[.*?\\](,\\s*\"depth\")/\"chain\": [[1, 0.5], [2, 1e308], [3, 1e308]]\\1/s' \"\$F2.json\""
  prep="cp -a $(q "$fix/sweep") d && (cd d && F=$(q "$rec") && F2=$(q "$rec2") && $chain && grep -q 1e308 \"\$F2.json\") || exit 99"
  case_cmd records 1 0 "$prep; $B replay d/$rec2.json >r.out 2>r.err; rc=\$?; if [ \$rc -ne 2 ]; then echo \"BATTERY: replay of a chain of magnitude 1e308 exited \$rc (\$(head -c 100 r.out))\" >&2; exit 3; fi; cat r.err >&2; exit 2"
fi

if want curves; then
  # shellcheck disable=SC2016 # expanded later, inside the case's shell
  C='"$F.csv"'
  for d in \
    ": >$C" "sed -i '2,\$d' $C" "truncate -s -20 $C" "sed -i '\$d' $C" "sed -i '3i garbage,line' $C" \
    "sed -i '3s/,[^,]*\$//' $C" "sed -i '3s/^\\([^,]*,[^,]*,[^,]*,[^,]*,\\)[0-9]*/\\1abc/' $C" \
    "sed -i '2{h;d};3{G}' $C" "sed -i '3s/,\\([^,]*\\),\\([^,]*\\)\$/,nan,\\2/' $C" \
    "sed -i '\$s/,\\([^,]*\\),\\([^,]*\\)\$/,inf,\\2/' $C" "sed -i 's/\$/\\r/' $C" "rm $C" "tail -n 1 $C >>$C" \
    "$garbage of=$C" "sed -i '1s/best_return/best/' $C" "sed -i \"3s/\$/,$long/\" $C" "rm $C && mkdir $C" \
    "sed -i '\$s/^\\([^,]*,[^,]*,[^,]*,[^,]*,\\)[0-9]*/\\118446744073709551616/' $C" \
    "sed -i '\$s/^\\([^,]*,[^,]*,[^,]*,[^,]*,\\)[0-9]*/\\199999999/' $C" "printf '\\xef\\xbb\\xbf' | cat - $C >c && mv c $C" \
    "sed -i '2s/^acrobot/nope/' $C" "ln -sf /dev/zero $C" "sed -i '\$s/,[^,]*\$/,-1/' $C"; do
    damage_cases curves "$d" "$d"
  done
fi

if want params; then
  # shellcheck disable=SC2016 # expanded later, inside the case's shell
  P='"$F.params.bin"'
  for d in ": >$P" "truncate -s -4 $P" "truncate -s -1 $P" "printf 'abcd' >>$P" \
    "printf '\\x00\\x00\\xc0\\x7f' | dd of=$P bs=1 conv=notrunc status=none" \
    "printf '\\x00\\x00\\x80\\x7f' | dd of=$P bs=1 seek=400 conv=notrunc status=none" "rm $P" "rm $P && mkdir $P" \
    "$garbage of=$P" "truncate -s 100M $P" "ln -sf /dev/zero $P" "cp acrobot/openai-es-sigma0.02/trial-0.params.bin $P"; do
    damage_cases params "$d" "$d"
  done
fi

# --- checkpoints ---------------------------------------------------------------------
# Sends SIGTERM to run PID once a checkpoint has appeared under DIR (at most 60 s), so the
# stop lands mid-search however fast the machine is, then waits for the run to end.
stop_at_first_checkpoint() {
  local pid=$1 dir=$2 i
  for ((i = 0; i < 1200; i++)); do
    [ -n "$(find "$dir" -name '*.ckpt' 2>/dev/null | head -n 1)" ] && break
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.05
  done
  kill -TERM "$pid" 2>/dev/null
  wait "$pid"
}
if want ckpt; then
  for algo in mctspo deep-ga trpo openai-es; do
    # A budget long enough that the run is still searching when its first checkpoint
    # appears (a fast machine finishes 40,000 Acrobot steps in well under a second), and
    # short enough that each damaged checkpoint's rerun takes seconds.
    RUNA=(run --env acrobot --algo "$algo" --steps 200000 --threads 1 --checkpoint-every 0.05 --quiet)
    cd_="$fix/ck-$algo"
    mkdir -p "$cd_"
    "$bin" "${RUNA[@]}" --out "$cd_/ref" >/dev/null 2>&1
    "$bin" "${RUNA[@]}" --seed 7 --trial 0 --out "$cd_/other" >/dev/null 2>&1 &
    stop_at_first_checkpoint $! "$cd_/other"
    "$bin" "${RUNA[@]}" --out "$cd_/stop" >/dev/null 2>&1 &
    stop_at_first_checkpoint $! "$cd_/stop"
    ck=$(find "$cd_/stop" -name '*.ckpt' | head -n 1)
    ock=$(find "$cd_/other" -name '*.ckpt' | head -n 1)
    if [ -z "$ck" ]; then
      new_case ckpt; WHY="no checkpoint left by SIGTERM after the first one was written"
      finish_case ckpt "?" "$(q "$bin" "${RUNA[@]}") --out o & (wait for o/**/*.ckpt); kill -TERM \$!"
      continue
    fi
    rel=${ck#"$cd_/stop/"}
    cut -d, -f1-7 "$cd_/ref/${rel%.ckpt}.csv" >"$cd_/ref.curve"
    # shellcheck disable=SC2016 # expanded later, inside the case's shell
    K='"$K"'
    for d in ":" ": >$K" "truncate -s 8 $K" "truncate -s \$((\$(stat -c %s $K) / 2)) $K" "truncate -s -1 $K" "head -c 100 /dev/zero >>$K" \
      "printf 'X' | dd of=$K bs=1 seek=10 conv=notrunc status=none" "printf 'X' | dd of=$K bs=1 seek=20 conv=notrunc status=none" \
      "printf '\\xff\\xff\\xff\\xff\\xff\\xff\\xff\\x7f' | dd of=$K bs=1 seek=\$((\$(stat -c %s $K) - 300)) conv=notrunc status=none" \
      "printf 'Y' | dd of=$K bs=1 seek=\$((\$(stat -c %s $K) - 5)) conv=notrunc status=none" "printf 'Z' | dd of=$K bs=1 conv=notrunc status=none" \
      "$garbage of=$K" "cp $(q "${ock:-/dev/null}") $K" "rm $K && mkdir $K" "ln -sf /dev/zero $K" "truncate -s 200M $K"; do
      prep="cp -a $(q "$cd_/stop") o && K=o/$(q "$rel") && { $d; } || exit 99"
      new_case ckpt
      cmd="$prep; $(q "$bin" "${RUNA[@]}") --out o"
      t0=$(date +%s)
      (cd "$CASE_DIR" && ulimit -v "$memkb" && exec timeout -k 5 "$tmo" bash -c "$cmd") >"$CASE_DIR/.out" 2>"$CASE_DIR/.err" </dev/null
      rc=$?
      judge "$rc" "$(($(date +%s) - t0))" "$CASE_DIR/.err" "$CASE_DIR/.out" 0
      if [ -z "$WHY" ] && [ "$rc" -eq 0 ]; then
        bad=$(integrity "$CASE_DIR/o" | head -n 2 | tr '\n' ';')
        if [ -n "$bad" ]; then WHY="torn: $bad"
        elif ! cut -d, -f1-7 "$CASE_DIR/o/${rel%.ckpt}.csv" | cmp -s - "$cd_/ref.curve"; then WHY="curve differs from the uninterrupted run's"
        elif [ -e "$CASE_DIR/o/$rel" ] && [ ! -d "$CASE_DIR/o/$rel" ]; then WHY="a complete run kept its checkpoint"
        elif [ "$d" = ":" ] && ! grep -q '^resumed ' "$CASE_DIR/.err"; then WHY="an intact checkpoint was not resumed"
        elif [ "$d" != ":" ] && [ "$(grep -c '^warning' "$CASE_DIR/.err")" -gt 1 ]; then WHY="more than one warning line for one checkpoint"
        elif [ "$(grep -cv '^\(warning\|resumed\|note\)' "$CASE_DIR/.err")" -gt 0 ]; then WHY="unexpected stderr: $(grep -v '^\(warning\|resumed\|note\)' "$CASE_DIR/.err" | head -n 1 | cut -c1-160)"
        fi
      elif [ -z "$WHY" ] && [ "$d" = ":" ]; then WHY="an intact checkpoint did not resume (exit $rc)"
      fi
      finish_case ckpt "$rc" "cd $(q "$CASE_DIR") && $cmd"
    done
  done
fi

# --- thresholds ----------------------------------------------------------------------
if want thresholds; then
  H='env,algo,config,min_mean_best_return'
  for body in "" "$H" "env,algo,config" "env,algo,config,min_mean_best_return,extra" "a,b,c,d" \
    "$H\nacrobot,mctspo,*,abc" "$H\nacrobot,mctspo,*,nan" "$H\nacrobot,mctspo,*,inf" "$H\nacrobot,mctspo,*,-inf" \
    "$H\nacrobot,mctspo,*,1e999" "$H\nacrobot,mctspo,*," "$H\nacrobot,mctspo,*" "$H\nacrobot,mctspo,*,1,2" \
    "$H\nnope,mctspo,*,0" "$H\nacrobot,nope,*,0" "$H\nacrobot,mctspo,nope,0" "$H\nhopper,mctspo,*,0" \
    "$H\nacrobot@y_goal=1,mctspo,*,0" "$H\r\nacrobot,mctspo,*,-1\r\n" "\xef\xbb\xbf$H\nacrobot,mctspo,*,-1" \
    "$H\n\"acrobot\",\"mctspo\",\"*\",\"-1\"" "$H\n# comment\n\nacrobot,mctspo,*,-1" "$H\nacrobot,mctspo,*,$long" \
    "$H\nacrobot,mctspo,*,-1\nacrobot,mctspo,*,-1" "$H\nacrobot,mctspo,*,-1," "$H\nacrobot,mctspo,*,100" \
    "$H\n,,," "$H\nacrobot,mctspo,*,-1\n\xff\xfe" "$H\nacrobot,deep-ga,p100,1e-300" "$H\nacrobot , mctspo , * , -1"; do
    case_cmd thresholds 1 0 "printf '$(printf '%s' "$body" | sed "s/'/'\\\\''/g; s/%/%%/g")' >t.csv; exec $B check $(q "$fix/sweep") --thresholds t.csv"
  done
  for t in "$garbage of=t.csv" "mkdir t.csv" "ln -s /dev/zero t.csv" "ln -s t.csv t.csv"; do
    case_cmd thresholds 1 0 "$t; exec $B check $(q "$fix/sweep") --thresholds t.csv"
  done
fi

# --- actions -------------------------------------------------------------------------
if want actions; then
  for env in acrobot bipedal-walker hopper; do
    case $env in acrobot) h=a0; r=0.5; t= ;; bipedal-walker) h=a0,a1,a2,a3; r=0.1,0.2,0.3,0.4; t=,0.2,0.3,0.4 ;; *) h=a0,a1,a2; r=0.1,0.2,0.3; t=,0.2,0.3 ;; esac
    for body in "" "$h" "b0" "$h,a9\n$r,1" "$h\n${r%,*}" "$h\n$r,7" "$h\nnan$t" "$h\ninf$t" "$h\n-inf$t" \
      "$h\n1e300$t" "$h\n1e-300$t" "$h\nabc$t" "$h\r\n$r\r\n" "\xef\xbb\xbf$h\n$r" \
      "$h\n$r\n\n$r" "$h\n$long" "$h\n$r," "$h\n\xff\xfe" "a1\n$r" " $h\n$r" "$h\n\"$r\"" "$h\n18446744073709551616$t"; do
      case_cmd actions 0 0 "printf '$(printf '%s' "$body" | sed "s/'/'\\\\''/g; s/%/%%/g")' >a.csv; exec $B rollout --env $env --actions a.csv --out r.csv"
    done
    case_cmd actions 0 0 "{ echo $h; for i in \$(seq 5000); do echo $r; done; } >a.csv; exec $B rollout --env $env --actions a.csv --out r.csv"
    for t in "$garbage of=a.csv" "mkdir a.csv" "ln -s /dev/zero a.csv" "ln -s a.csv a.csv"; do
      case_cmd actions 0 0 "$t; exec $B rollout --env $env --actions a.csv --out r.csv"
    done
  done
fi

# --- MJCF models ---------------------------------------------------------------------
if want model; then
  M=$(q "$fix/hopper.xml")
  for m in ": >m.xml" "$garbage of=m.xml" "head -c 2000 $M >m.xml" "echo '<a/>' >m.xml" "echo '<mujoco/>' >m.xml" \
    "sed 's/size=\"[^\"]*\"/size=\"nan\"/' $M >m.xml" "sed 's/pos=\"[^\"]*\"/pos=\"1e300 0 0\"/' $M >m.xml" \
    "sed 's/timestep=\"[^\"]*\"/timestep=\"-1\"/; s/<option /<option timestep=\"-1\" /' $M >m.xml" \
    "echo '<mujoco><include file=\"m.xml\"/></mujoco>' >m.xml" "echo '<mujoco><include file=\"nope.xml\"/></mujoco>' >m.xml" \
    "cp $(q "$here/models/ant.xml") m.xml" "mkdir m.xml" "ln -s /dev/zero m.xml" "cp $M m.xml && printf '\\xff\\xfe' >>m.xml" \
    "sed 's/<actuator>/<actuator><motor joint=\"nope\"\\/>/' $M >m.xml" "{ echo '<mujoco>'; printf '<body>%.0s' \$(seq 3000); } >m.xml"; do
    case_cmd model 0 0 "$m; exec $B rollout --env hopper --model m.xml --actions $(q "$fix/act3.csv") --out r.csv"
    case_cmd model 0 2 "$m; exec $B run --env hopper --model m.xml --algo mctspo --steps 500 --threads 1 --checkpoint-every 0 --quiet --out o"
  done
fi

# --- pipes ---------------------------------------------------------------------------
# A closed pipe ends a command quietly: exit 141 (or 0); exit 2 with one error line for
# a full or closed descriptor is also fine. A sweep or run cut so must resume to the
# reference afterwards.
if want pipes; then
  PGRID=(--preset quick --envs acrobot --algos mctspo,trpo --trials 2 --scale 0.01 --jobs 2 --checkpoint-every 0.2)
  PG=$(q "${PGRID[@]}")
  "$bin" sweep "${PGRID[@]}" --out "$fix/pipe-ref" >/dev/null 2>&1
  cut_curves "$fix/pipe-ref" >"$fix/pipe-ref.curves"
  for pc in "envs" "run --help" "sweep $FIXG --dry-run --out o" "table $(q "$fix/sweep")" "table $(q "$fix/sweep") --format csv" \
    "export $(q "$fix/sweep") --out e" "check $(q "$fix/sweep") --thresholds $(q "$fix/thr.csv")" \
    "compare $(q "$fix/sweep") $(q "$fix/sweep")" "replay $(q "$fix/sweep/$rec.json")" \
    "rollout --env acrobot --actions $(q "$fix/act1.csv")" "bench --env acrobot --what env --seconds 0.3" \
    "run --env acrobot --algo mctspo --steps 20000 --checkpoint-every 0.2 --out o" "sweep $PG --out o" "nope"; do
    for mode in "| head -c0" "| head -c1" "2>&1 | head -n 1" "2>&1 | head -c0" ">&-" "2>&-" ">&- 2>&-" ">/dev/full" "2>/dev/full" "2>&1 >/dev/null | head -c0"; do
      new_case pipes
      cmd="$B $pc $mode; exit \${PIPESTATUS[0]}"
      t0=$(date +%s)
      (cd "$CASE_DIR" && ulimit -v "$memkb" && exec timeout -k 5 "$tmo" bash -c "$cmd") >"$CASE_DIR/.out" 2>"$CASE_DIR/.err" </dev/null
      rc=$?
      secs=$(($(date +%s) - t0))
      WHY=
      if grep -q 'panicked at' "$CASE_DIR/.err" "$CASE_DIR/.out"; then WHY="panic (exit $rc)"
      elif [ "$secs" -ge "$tmo" ]; then WHY="hang (exit $rc after ${secs}s)"
      elif [ "$rc" -eq 2 ]; then
        if [ "$pc" != nope ] && [[ $mode != *">/dev/full"* ]] && [[ $mode != *"2>&-"* ]] && [[ $mode != "2>&1"* ]] && [[ $mode != *">&-"* ]]; then
          judge 2 0 "$CASE_DIR/.err" "$CASE_DIR/.out" 0
        fi
      elif [ "$rc" -eq 0 ] && [ "$mode" = ">/dev/full" ] && [ "$pc" != nope ]; then WHY="exit 0 though stdout was full (output lost)"
      elif [ "$rc" -ne 0 ] && [ "$rc" -ne 141 ] && ! { [ "$pc" = nope ] && [ "$rc" -eq 2 ]; }; then WHY="exit $rc on a closed/full pipe: $(head -n 1 "$CASE_DIR/.err" | cut -c1-120)"
      fi
      if [ -z "$WHY" ] && [[ $pc == sweep*"--out o" || $pc == run* ]] && [ -d "$CASE_DIR/o" ]; then
        if [[ $pc == sweep* ]]; then
          "$bin" sweep "${PGRID[@]}" --out "$CASE_DIR/o" >"$CASE_DIR/.resume" 2>&1
        else
          (cd "$CASE_DIR" && eval "$B $pc") >"$CASE_DIR/.resume" 2>&1
        fi
        r2=$?
        bad=$(integrity "$CASE_DIR/o" | head -n 2 | tr '\n' ';')
        if [ "$r2" -ne 0 ]; then WHY="resume after the pipe case exited $r2: $(head -n 1 "$CASE_DIR/.resume")"
        elif [ -n "$bad" ]; then WHY="torn after resume: $bad"
        elif [[ $pc == sweep* ]] && ! cut_curves "$CASE_DIR/o" | cmp -s - "$fix/pipe-ref.curves"; then WHY="resumed curves differ from the uninterrupted sweep's"
        fi
      fi
      finish_case pipes "$rc" "cd $(q "$CASE_DIR") && $cmd"
    done
  done
fi

# --- signals -------------------------------------------------------------------------
# sig_case ARGS... -- SIG@SECONDS...: starts `mctspo ARGS --out o` (SIGINT/SIGTERM at their
# default disposition, as from a terminal), sends each signal at its time, checks the
# stop, resumes, and compares the result with the reference directory $sref.
sig_case() {
  local args=() sched=() s sig at prev=0 pid rc r2 t0 bad allowed
  while [ "$1" != -- ]; do args+=("$1"); shift; done
  shift
  sched=("$@")
  new_case signals
  t0=$(date +%s)
  (cd "$CASE_DIR" && exec env --default-signal=INT,TERM "$bin" "${args[@]}" --out o) >"$CASE_DIR/.out" 2>"$CASE_DIR/.err" </dev/null &
  pid=$!
  allowed=" 0 "
  for s in "${sched[@]}"; do
    sig=${s%@*}; at=${s#*@}
    sleep "$(awk -v a="$at" -v b="$prev" 'BEGIN { d = a - b; print (d > 0 ? d : 0) }')"
    prev=$at
    case $sig in
      STOP) # held 2 s, then continued
 kill -STOP "$pid" 2>/dev/null; sleep 2; kill -CONT "$pid" 2>/dev/null ;;
      *) kill -"$sig" "$pid" 2>/dev/null; allowed+="$((128 + $(kill -l "$sig"))) " ;;
    esac
  done
  while kill -0 "$pid" 2>/dev/null && [ $(($(date +%s) - t0)) -lt 90 ]; do sleep 0.1; done
  kill -KILL "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null; rc=$?
  WHY=
  local repro kills='' prev2=0
  for s in "${sched[@]}"; do
    kills+="sleep $(awk -v a="${s#*@}" -v b="$prev2" 'BEGIN { print a - b }'); kill -${s%@*} \$p; "
    [ "${s%@*}" = STOP ] && kills+="sleep 2; kill -CONT \$p; "
    prev2=${s#*@}
  done
  repro="cd $(q "$CASE_DIR") && rm -rf o && { env --default-signal=INT,TERM $(q "$bin" "${args[@]}") --out o & p=\$!; ${kills}wait \$p; echo stop=\$?; } && $(q "$bin" "${args[@]}") --out o"
  if grep -q 'panicked at' "$CASE_DIR/.err"; then WHY="panic on the signal (exit $rc)"
  elif [ $(($(date +%s) - t0)) -ge 90 ]; then WHY="hang after the signal(s)"
  elif [[ $allowed != *" $rc "* ]]; then WHY="exit $rc after ${sched[*]} (expected one of:$allowed)"
  elif [ "$(grep -c '^error:' "$CASE_DIR/.err")" -gt 1 ]; then WHY="several error: lines on the stop"
  fi
  if [ -z "$WHY" ]; then
    (cd "$CASE_DIR" && exec timeout -k 5 120 "$bin" "${args[@]}" --out o) >"$CASE_DIR/.resume" 2>&1 </dev/null
    r2=$?
    bad=$(integrity "$CASE_DIR/o" | head -n 2 | tr '\n' ';')
    if [ "$r2" -ne 0 ]; then WHY="resume exited $r2: $(grep -m1 -v '^done' "$CASE_DIR/.resume" | cut -c1-160)"
    elif [ -n "$bad" ]; then WHY="torn after resume: $bad"
    elif ! cut_curves "$CASE_DIR/o" | cmp -s - "$sref.curves"; then WHY="resumed curves or side files differ from the uninterrupted ones"
    elif [ "${args[0]}" = sweep ] && ! { "$bin" table "$CASE_DIR/o" | cmp -s - "$sref.md"; }; then WHY="resumed table differs"
    fi
  fi
  finish_case signals "$rc" "$repro"
}

if want signals; then
  SGRID=(--preset quick --envs acrobot,mountain-car --algos mctspo,deep-ga,trpo --trials 2 --scale 0.03 --jobs 2 --checkpoint-every 0.2)
  sref=$fix/sig-ref
  "$bin" sweep "${SGRID[@]}" --out "$sref" >/dev/null 2>&1
  cut_curves "$sref" >"$sref.curves"; "$bin" table "$sref" >"$sref.md"
  for sched in "TERM@0.05" "TERM@0.5" "TERM@1.5" "TERM@3" "INT@1.5" "INT@0.5" "TERM@1.5 TERM@1.6" "INT@1.5 INT@1.6" \
    "TERM@1 INT@1.05" "TERM@1.5 TERM@3" "INT@0.3 INT@0.31 INT@0.32" "KILL@1.5" "KILL@0.3" "HUP@1.5" "QUIT@1.5" "STOP@1"; do
    # shellcheck disable=SC2086
    sig_case sweep "${SGRID[@]}" -- $sched
  done
  for algo in mctspo deep-ga trpo openai-es novelty-search; do
    RARGS=(run --env acrobot --algo "$algo" --steps 40000 --threads 1 --checkpoint-every 0.1 --quiet)
    sref=$fix/sig-run-$algo
    "$bin" "${RARGS[@]}" --out "$sref" >/dev/null 2>&1
    cut_curves "$sref" >"$sref.curves"
    sig_case "${RARGS[@]}" -- TERM@0.8
    [ "$algo" = mctspo ] && sig_case "${RARGS[@]}" -- INT@0.8 INT@0.85
    [ "$algo" = deep-ga ] && sig_case "${RARGS[@]}" -- TERM@0.5 TERM@0.9
  done
fi

# --- concurrent writers --------------------------------------------------------------
# conc_case NAME SNIPPET: SNIPPET runs writers into ./o in the case directory (logs in
# ./w*.log, exits in ./w*.rc); then every sweep log's `done <i>` must appear once in all,
# no writer may panic or exit other than 0 (2 with one error line for a refused `run`),
# and a final sweep must find everything complete and give the reference.
conc_case() {
  local name=$1 snip=$2 rc bad f n dup
  new_case concurrent
  (cd "$CASE_DIR" && ulimit -v "$memkb" && exec timeout -k 5 120 bash -c "$snip") >"$CASE_DIR/.out" 2>"$CASE_DIR/.err" </dev/null
  rc=$?
  WHY=
  for f in "$CASE_DIR"/w*.rc; do
    [ -e "$f" ] || continue
    n=$(cat "$f")
    local log=${f%.rc}.log
    if grep -q 'panicked at' "$log"; then WHY="panic in ${f##*/}"; break; fi
    if [ "$n" -eq 2 ] && [ "$(grep -c '^error:' "$log")" -eq 1 ] && grep -q 'being run by another process\|held' "$log"; then continue; fi
    if [ "$n" -eq 0 ] || { [ "$n" -eq 2 ] && [[ ${f##*/} == wr* ]] && [ "$(grep -c '^error:' "$log")" -eq 1 ]; }; then continue; fi
    WHY="writer ${f##*/} exited $n: $(grep -m1 -v '^\(done\|held\|resumed\)' "$log" | cut -c1-160)"
    break
  done
  [ -n "$WHY" ] || [ "$rc" -eq 0 ] || WHY="the writers did not end (exit $rc)"
  if [ -z "$WHY" ]; then
    dup=$(cat "$CASE_DIR"/w*.log 2>/dev/null | awk '$1 == "done" { print $2 }' | sort | uniq -d | tr '\n' ' ')
    [ -z "$dup" ] || WHY="runs done twice: $dup"
  fi
  if [ -z "$WHY" ]; then
    "$bin" sweep "${SGRID[@]}" --out "$CASE_DIR/o" >"$CASE_DIR/.final" 2>&1
    bad=$(integrity "$CASE_DIR/o" | head -n 2 | tr '\n' ';')
    if [ -n "$bad" ]; then WHY="torn: $bad"
    elif [[ $name != runs-only* ]] && ! grep -q ' ran=0 ' "$CASE_DIR/.final"; then WHY="runs left undone: $(tail -n 1 "$CASE_DIR/.final")"
    elif ! cut_curves "$CASE_DIR/o" | cmp -s - "$sref.curves"; then WHY="curves differ from the reference"
    elif ! "$bin" table "$CASE_DIR/o" | cmp -s - "$sref.md"; then WHY="table differs from the reference"
    fi
  fi
  finish_case concurrent "$rc" "cd $(q "$CASE_DIR") && bash -c $(q "$snip")"
}

if want concurrent; then
  SGRID=(--preset quick --envs acrobot,mountain-car --algos mctspo,deep-ga,trpo --trials 2 --scale 0.03 --jobs 2 --checkpoint-every 0.2)
  sref=$fix/sig-ref
  if [ ! -f "$sref.md" ]; then
    "$bin" sweep "${SGRID[@]}" --out "$sref" >/dev/null 2>&1
    cut_curves "$sref" >"$sref.curves"; "$bin" table "$sref" >"$sref.md"
  fi
  S="$B sweep $(q "${SGRID[@]}") --out o"
  R0="$B run --env acrobot --algo mctspo --steps 30000 --seed 0 --threads 1 --checkpoint-every 0.2 --quiet --out o"
  w() { printf '(%s >%s.log 2>&1; echo $? >%s.rc) & ' "$2" "$1" "$1"; }
  conc_case two "$(w w1 "$S")$(w w2 "$S") wait"
  conc_case three "$(w w1 "$S")$(w w2 "$S")$(w w3 "$S") wait"
  conc_case two-staggered "$(w w1 "$S") sleep 1; $(w w2 "$S") wait"
  conc_case two-late "$(w w1 "$S") sleep 3; $(w w2 "$S") wait"
  conc_case run-beside-sweep "$(w w1 "$S")$(w wr1 "$R0") wait"
  conc_case run-then-sweep "$(w wr1 "$R0") sleep 0.3; $(w w1 "$S") wait"
  conc_case sweep-then-run "$(w w1 "$S") sleep 0.5; $(w wr1 "$R0") wait"
  conc_case runs-only-two "$(w wr1 "$R0")$(w wr2 "$R0") wait"
  conc_case three-runs-and-sweep "$(w wr1 "$R0")$(w wr2 "$R0")$(w wr3 "$R0")$(w w1 "$S") wait"
  conc_case shards "$(w w1 "$S --shard 0/2")$(w w2 "$S --shard 1/2")$(w w3 "$S --shard 1/2") wait"
  conc_case only-beside-sweep "$(w w1 "$S")$(w w2 "$S --only 3")$(w w3 "$S --only 0") wait"
  conc_case readers-beside-writer "$(w w1 "$S") for i in \$(seq 40); do $B table o >/dev/null 2>>rd.err; r=\$?; [ \$r -eq 0 ] || [ \$r -eq 2 ] || echo \"reader exit \$r\" >>rd.bad; $B export o --out e >/dev/null 2>>rd.err || true; sleep 0.1; done; grep -q panicked rd.err && echo panic >>rd.bad; wait; [ ! -s rd.bad ]"
  conc_case two-stopped-resumed "$S >w1.log 2>&1 & p1=\$!; $S >w2.log 2>&1 & p2=\$!; sleep 1.5; kill -TERM \$p1 \$p2; wait \$p1; wait \$p2; $(w w3 "$S")$(w w4 "$S") wait"
fi

# --- summary -------------------------------------------------------------------------
t_end=$(date +%s)
awk -F'\t' -v secs="$((t_end - t_start))" '
  { n++; k[$1]++; if (!($1 in seen)) { seen[$1] = 1; order[++m] = $1 }
    if ($3 == "FAIL") { f++; kf[$1]++; w = $4; sub(/[ :(].*/, "", w); if (!(w in wc)) worder[++nw] = w; wc[w]++ } }
  END { printf "battery cases=%d failing=%d", n, f + 0
        for (i = 1; i <= m; i++) printf " %s=%d/%d", order[i], kf[order[i]] + 0, k[order[i]]
        printf " runtime_s=%d", secs
        if (nw) { printf " failing_by_what="; for (i = 1; i <= nw; i++) printf "%s%s:%d", (i > 1 ? "," : ""), worder[i], wc[worder[i]] }
        printf "\n" }' "$results"
! grep -q $'\tFAIL\t' "$results"
