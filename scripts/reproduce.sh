#!/usr/bin/env bash
# The published Table 1 grids, run or resumed into results/ (docs/reproduction.md).
# Every part resumes: run it again after a kill and it redoes only the runs in flight
# (from their checkpoints) and the runs not started.
#
#   classic  Acrobot and MountainCar, 8 settings x 20 trials (results/table1-classic-20)
#   walker   BipedalWalker: the paper's bold MCTSPO and Deep GA cells with 20 trials, the
#            bold TRPO cell (max KL 1) with 5, every other cell with 3 (results/table1)
#   mujoco   Hopper and HalfCheetah: every MCTSPO and Deep GA cell with 10 trials, the
#            bold TRPO cell with 3 and the other with 2; Ant: the bold MCTSPO cell with
#            ANT_TRIALS (default 5), the bold Deep GA cell with 10 (ANT_TRIALS if more),
#            the bold TRPO cell with 2, every other cell with 1 (results/table1)
#   best     the paper's bold cells at the paper's trial counts (`--preset table1-best`
#            as it plans them, 270 runs; the parts above hold 228 of them): Ant MCTSPO
#            first, then the TRPO cells from the cheapest (results/table1)
#   grid     the rest of the preset's 720 runs (`--preset table1` at its stable indices),
#            the cells that decide a bold choice first: TRPO max KL 1 on Ant and
#            HalfCheetah, max KL 0.1 on the walker and Hopper, then Ant's other cells,
#            then the walker's, then a pass over the whole preset (results/table1)
#   difficulty  the paper's difficulty remark (`--preset difficulty`): MountainCar over
#            power and Hopper over target_x, 5 trials of MCTSPO and Deep GA, TRPO with 3
#            at target_x 1.5, 2 and 3 and 2 at 2.5; the paper's mitigation (MCTSPO at
#            c in {1,3,10} x k = alpha in {0.1,0.3}, 5 trials) at power 0.004 and
#            target_x 1.5; then results/difficulty/{mountain-car,hopper}-*.{md,svg}.
#            Hopper at target_x 3 is Table 1's task: its records are linked trial by
#            trial from results/table1, so run `best` first (results/difficulty)
#   gradient the paper's future work (issue 48): MCTSPO with TRPO iterations in its
#            rollouts (`--rollout gradient`), the pilot: K in {1, 3} x both modes
#            (`--rollout-keep value|policy`) at Table 1's bold MCTSPO setting (k = alpha =
#            0.5) on Acrobot and MountainCar, 5 trials; then its tables, the compare
#            against MCTSPO's published cell and the figure (results/gradient-rollouts)
#   all      the six above (not gradient) in that order
#   pictures the GIFs of docs/media/ from the records (`mctspo video`): the README's
#            Hopper MCTSPO walk (k = alpha = 0.3, trial 0), each task's best published
#            policy, and TRPO's best Hopper policy beside MCTSPO's. Runs nothing else.
#
# Then (but for `difficulty` alone) it writes results/table1/{table,success,
# steps-to-goal}.md and figure2.svg over all six tasks (results/table1/acrobot and
# mountain-car link to the classic runs).
#
# Usage: scripts/reproduce.sh [classic|walker|mujoco|best|grid|difficulty|gradient|all|pictures]   (default all)
# Environment: JOBS (default: all cores), ANT_TRIALS (default 5).
# `--estimate` of each piece: ESTIMATE=1 scripts/reproduce.sh walker (runs nothing).
set -euo pipefail
cd "$(dirname "$0")/.."
part=${1:-all}
case "$part" in
  classic | walker | mujoco | best | grid | difficulty | gradient | all | pictures) ;;
  *)
    echo "error: unknown part \`$part\`: expected classic, walker, mujoco, best, grid, difficulty, gradient, all or pictures" >&2
    exit 2
    ;;
esac
jobs=${JOBS:-$(nproc)}
ant_trials=${ANT_TRIALS:-5}
scripts/setup.sh
cargo build --release -q
bin=target/release/mctspo
out=results/table1

sweep() {
  local dir=$1
  shift
  if [ "${ESTIMATE:-0}" = 1 ]; then
    "$bin" sweep "$@" --jobs "$jobs" --estimate --out "$dir" | tail -1
  else
    "$bin" sweep "$@" --jobs "$jobs" --out "$dir"
  fi
}

classic() {
  sweep results/table1-classic-20 --preset table1 --envs acrobot,mountain-car --trials 20
}

walker() {
  local w=(--envs bipedal-walker)
  sweep "$out" --preset table1 "${w[@]}" --configs mctspo-k0.3_a0.3_c1.414,deep-ga-p500 --trials 20
  sweep "$out" --preset table1 "${w[@]}" --configs trpo-kl1 --trials 5
  sweep "$out" --preset table1 "${w[@]}" --trials 3
}

mujoco() {
  local hh=(--envs hopper,half-cheetah)
  sweep "$out" --preset table1 "${hh[@]}" --algos mctspo,deep-ga --trials 10
  sweep "$out" --preset table1-best "${hh[@]}" --algos trpo --trials 3
  sweep "$out" --preset table1 "${hh[@]}" --algos trpo --trials 2
  sweep "$out" --preset table1-best --envs ant --algos mctspo --trials "$ant_trials"
  # The paper's 10 trials for Deep GA's bold Ant cell: its mean there (35.0) is what one
  # goal trial in ten gives, which 5 trials cannot test; these runs take 5-10 minutes.
  sweep "$out" --preset table1-best --envs ant --algos deep-ga --trials "$((ant_trials > 10 ? ant_trials : 10))"
  sweep "$out" --preset table1-best --envs ant --algos trpo --trials 2
  sweep "$out" --preset table1 --envs ant --trials 1
}

best() {
  local b=(--preset table1-best)
  sweep "$out" "${b[@]}" --envs ant --algos mctspo
  for env in bipedal-walker hopper half-cheetah ant; do
    sweep "$out" "${b[@]}" --envs "$env" --algos trpo
  done
  # Everything else the preset plans is complete already; this checks it.
  sweep "$out" "${b[@]}"
}

grid() {
  local p=(--preset table1)
  sweep "$out" "${p[@]}" --envs ant --configs trpo-kl1
  sweep "$out" "${p[@]}" --envs half-cheetah --configs trpo-kl1
  sweep "$out" "${p[@]}" --envs bipedal-walker --configs trpo-kl0.1
  sweep "$out" "${p[@]}" --envs hopper --configs trpo-kl0.1
  sweep "$out" "${p[@]}" --envs ant
  sweep "$out" "${p[@]}" --envs bipedal-walker
  # Every run of the preset: this reports skipped_complete=720 once the grid is whole.
  sweep "$out" "${p[@]}"
}

# Links results/difficulty/hopper/<cell>/trial-<k>.* to Table 1's record of the same run
# (same task, settings and seed) where Table 1 has it complete and the study has none.
link_table1_hopper() {
  local cell=$1 trials=$2 k ext
  local from=results/table1/hopper/$cell to=results/difficulty/hopper/$cell
  mkdir -p "$to"
  for ((k = 0; k < trials; k++)); do
    grep -q '"status": "complete"' "$from/trial-$k.json" 2>/dev/null || continue
    [ -e "$to/trial-$k.json" ] && continue
    for ext in json csv params.bin; do
      [ -e "$from/trial-$k.$ext" ] && ln -s "../../../table1/hopper/$cell/trial-$k.$ext" "$to/trial-$k.$ext"
    done
  done
}

difficulty() {
  local d=results/difficulty k
  sweep "$d" --preset difficulty --envs mountain-car
  link_table1_hopper mctspo-k0.3_a0.3_c10 5
  link_table1_hopper deep-ga-p1000 5
  link_table1_hopper trpo-kl1 3
  sweep "$d" --preset difficulty --envs hopper --algos mctspo,deep-ga
  sweep "$d" --preset difficulty --envs hopper --algos trpo --param target_x=1.5,2,3 --trials 3
  sweep "$d" --preset difficulty --envs hopper --algos trpo --param target_x=2.5 --trials 2
  # The mitigation the paper proposes, at the easiest value of each task.
  for k in 0.1 0.3; do
    local m=(--algos mctspo --set mctspo.c=1,3,10 --set "mctspo.k=$k" --set "mctspo.alpha=$k")
    sweep "$d" --preset difficulty --envs mountain-car --param power=0.004 "${m[@]}"
    sweep "$d" --preset difficulty --envs hopper --param target_x=1.5 "${m[@]}"
  done
  [ "${ESTIMATE:-0}" = 1 ] && return
  local env key best stat
  for env in mountain-car hopper; do
    case $env in
      mountain-car) key=power best=mctspo-k0.5_a0.5_c1.414,deep-ga-p1000,trpo-kl0.1 ;;
      hopper) key=target_x best=mctspo-k0.3_a0.3_c10,deep-ga-p1000,trpo-kl1 ;;
    esac
    for stat in success steps-to-goal; do
      # The tables list every setting (the mitigation's too); the figures the paper-best.
      "$bin" table "$d" --by-param "$key" --stat "$stat" >"$d/$env-$stat.md"
      "$bin" plot "$d" --by-param "$key" --stat "$stat" --configs "$best" \
        --out "$d/$env-$stat.svg" >/dev/null
    done
  done
  echo "wrote $d/{mountain-car,hopper}-{success,steps-to-goal}.{md,svg}"
}

gradient() {
  local d=results/gradient-rollouts
  local g=(--algos mctspo --set mctspo.k=0.5 --set mctspo.alpha=0.5 --set mctspo.rollout=gradient
    --set mctspo.rollout-iterations=1,3 --set mctspo.rollout-keep=value,policy)
  sweep "$d" --preset table1 --envs acrobot,mountain-car "${g[@]}" --trials 5
  [ "${ESTIMATE:-0}" = 1 ] && return
  # The variant's cells beside MCTSPO's published cell of the same setting and TRPO's bold
  # cell (max KL 0.1), read through links in a scratch directory: nothing is copied.
  local tmp env cell
  tmp=$(mktemp -d)
  for env in acrobot mountain-car; do
    mkdir -p "$tmp/base/$env" "$tmp/all/$env"
    ln -s "$PWD/results/table1-classic-20/$env/mctspo-k0.5_a0.5_c1.414" "$tmp/base/$env/"
    for cell in mctspo-k0.5_a0.5_c1.414 trpo-kl0.1; do
      ln -s "$PWD/results/table1-classic-20/$env/$cell" "$tmp/all/$env/"
    done
    for cell in "$d/$env"/*/; do
      ln -s "$PWD/${cell%/}" "$tmp/all/$env/"
    done
  done
  "$bin" table "$tmp/all" --stderr >"$d/table.md"
  "$bin" table "$tmp/all" --stat success >"$d/success.md"
  "$bin" table "$tmp/all" --stat steps-to-goal >"$d/steps-to-goal.md"
  # compare exits 1 when a cell is worse than its base: that is a finding here, not a failure.
  local stat
  for stat in mean success; do
    "$bin" compare "$tmp/base" "$d" --by-env --stat "$stat" >"$d/compare-$stat.txt" || [ $? -eq 1 ]
  done
  "$bin" plot "$tmp/all" --out "$d/figure.svg" --configs "$(cd "$tmp/all/acrobot" && ls | paste -sd,)" >/dev/null
  echo "wrote $d/{table,success,steps-to-goal}.md, $d/compare-{mean,success}.txt, $d/figure.svg"
}

# The complete record of $out with the highest best_return among the rows of
# `mctspo export` whose env is $1 and (if given) algo is $2; the first such in the
# export's order on a tie.
best_record() {
  awk -F, -v env="$1" -v algo="${2:-}" '
    NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
    $h["status"] == "complete" && $1 == env && (algo == "" || $2 == algo) {
      if (!found || $h["best_return"] + 0 > best) {
        best = $h["best_return"] + 0; found = 1
        path = $1 "/" $2 "-" $3 "/trial-" $4 ".json"
      }
    }
    END { if (found) print path }' "$runs"
}

pictures() {
  local media=docs/media env size record
  mkdir -p "$media"
  runs=$(mktemp -d)/runs-runs.csv
  "$bin" export "$out" --out "${runs%-runs.csv}" >/dev/null
  local robot=(--width 320 --height 240 --frame-skip 2)
  "$bin" video "$out/hopper/mctspo-k0.3_a0.3_c10/trial-0.json" --out "$media/hopper-mctspo-trial-0.gif" "${robot[@]}" --quiet
  for env in acrobot mountain-car bipedal-walker hopper half-cheetah ant; do
    case $env in
      acrobot) size=(--width 240 --height 240 --fps 15) ;;
      mountain-car | bipedal-walker) size=(--width 300 --height 200) ;;
      *) size=("${robot[@]}") ;;
    esac
    record=$(best_record "$env")
    echo "$env: $record"
    "$bin" video "$out/$record" --out "$media/$env-best.gif" "${size[@]}" --quiet
  done
  record=$(best_record hopper trpo)
  echo "hopper, TRPO: $record"
  "$bin" video "$out/$record" --out "$media/hopper-trpo-best.gif" "${robot[@]}" --quiet
}

case "$part" in
  pictures)
    pictures
    exit 0
    ;;
  classic) classic ;;
  walker) walker ;;
  mujoco) mujoco ;;
  best) best ;;
  grid) grid ;;
  difficulty) difficulty ;;
  gradient) gradient ;;
  all)
    classic
    walker
    mujoco
    best
    grid
    difficulty
    ;;
esac
[ "${ESTIMATE:-0}" = 1 ] || [ "$part" = difficulty ] || [ "$part" = gradient ] && exit 0

# The six-column reports read the classic runs through links, so no record is copied.
mkdir -p "$out"
for env in acrobot mountain-car; do
  [ -e "$out/$env" ] || ln -s "../table1-classic-20/$env" "$out/$env"
done
"$bin" table "$out" --stderr >"$out/table.md"
"$bin" table "$out" --stat success >"$out/success.md"
"$bin" table "$out" --stat steps-to-goal >"$out/steps-to-goal.md"
"$bin" plot "$out" --out "$out/figure2.svg"
echo "wrote $out/table.md $out/success.md $out/steps-to-goal.md $out/figure2.svg"
