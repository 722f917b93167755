#!/usr/bin/env bash
# The README's results: every approach trained under the default humans (ORCA, awareness
# `mixed`) on each training scenario, then `sinrl report` (cross-validation on the three
# scenarios, robustness over the awareness presets, density sweep, the paper's claims, the
# behaviour figure) beside the ORCA, SFM and blind goal-seeker references. `make readme`
# renders it.
#   bash tools/readme_runs.sh [APPROACH ...]        (default: all four)
#   SCENARIOS="circle_interaction circle_crossing random" bash tools/readme_runs.sh
#                                                   (the paper's three row groups)
# The paper's settings (--preset paper). Spiking-PPO-SD: seeds 0-4, the other approaches
# seeds 0-2, each PPO approach the imitation of the cautious ORCA robot + STEPS PPO steps on
# its training distribution (docs/generalization.md) on circle crossing, CI_STEPS on circle
# interaction and RANDOM_STEPS on random (the paper's 6e6 and 1e7: a curve of each still
# climbs at 4e6, docs/training.md, "The step budget of the grid"); SARL: 3,000 imitation
# episodes + SARL_STEPS RL steps. JOBS trainings run at once, each on one thread (two
# single-threaded runs on two cores beat one two-threaded run). Started runs resume (a run
# stopped before its first checkpoint starts again), finished ones are skipped and those
# trained for fewer steps than their budget are resumed to it: rerun to continue. REPORT=0
# trains without the report, DRY_RUN=1 lists the trainings still to run. The run folders:
# runs/grid/APPROACH/SCENARIO/seed_K. The kept runs of docs/grid (tools/keep_run.sh) and the
# runs kept in training (docs/grid_partial, `keep_run.sh --partial`: newer than their
# docs/grid copy, so they go first) are put back first, without overwriting anything under
# runs/grid; each training is kept in docs/grid as soon as
# it finishes, and the report's cached evaluations after the report. While they train, every
# KEEP_EVERY seconds (default 1800; 0: never) tools/keep_grid.sh keeps the runs in training
# from their newest checkpoints in docs/grid_partial, so a machine that goes loses at most that
# much of each.
{  # read whole before it runs: a `git pull` during a grid of days must not change it
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/grid_lib.sh
SINRL=".venv/bin/python -m sinrl.cli"
STEPS=${STEPS:-4000000}
CI_STEPS=${CI_STEPS:-6000000}
RANDOM_STEPS=${RANDOM_STEPS:-10000000}
SARL_STEPS=${SARL_STEPS:-1000000}
SCENARIOS=${SCENARIOS:-circle_crossing}
SD_SEEDS=${SD_SEEDS:-0 1 2 3 4}
SEEDS=${SEEDS:-0 1 2}
JOBS=${JOBS:-2}
REPORT=${REPORT:-1}
KEEP_EVERY=${KEEP_EVERY:-1800}
mkdir -p runs/grid
[ -d docs/grid_partial ] && cp -rn docs/grid_partial/. runs/grid/
cp -rn docs/grid/. runs/grid/
# Breadth first: seed 0 of every cell (scenario x approach) before any seed 1, so a grid stopped
# part-way has every cell, and more seeds where it went further.
jobs=()
for s in $(printf '%s\n' $SD_SEEDS $SEEDS | sort -nu); do
  for sc in $SCENARIOS; do
    for a in ${@:-spiking-ppo-sd spiking-ppo-cuba si-ppo sarl}; do
      seeds=$SEEDS; steps=$STEPS
      if [ "$sc" = circle_interaction ]; then steps=$CI_STEPS; fi
      if [ "$sc" = random ]; then steps=$RANDOM_STEPS; fi
      if [ "$a" = spiking-ppo-sd ]; then seeds=$SD_SEEDS; fi
      if [ "$a" = sarl ]; then steps=$SARL_STEPS; fi
      case " $seeds " in *" $s "*) ;; *) continue ;; esac
      run="runs/grid/$a/$sc/seed_$s"
      run_done "$run" "$steps" && continue
      resume=""; [ -f "$run/config.json" ] && resume="--resume"
      jobs+=("$SINRL train --algo $a --scenario $sc --seed $s --steps $steps --preset paper --out $run $resume --no-progress && bash tools/keep_run.sh $run")
    done
  done
done
if [ "${DRY_RUN:-0}" = 1 ]; then printf '%s\n' "${jobs[@]}"; exit 0; fi
if [ ${#jobs[@]} -gt 0 ]; then
  if [ "$KEEP_EVERY" -gt 0 ]; then
    bash tools/keep_grid.sh "$KEEP_EVERY" > runs/grid_keep.log 2>&1 &
    keeper=$!
    trap 'kill $keeper 2>/dev/null || true' EXIT
  fi
  printf '%s\n' "${jobs[@]}" | NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 xargs -P "$JOBS" -I{} sh -c '( {} ) > /dev/null'
  if [ "$KEEP_EVERY" -gt 0 ]; then kill "$keeper" 2>/dev/null || true; fi
fi
if [ "$REPORT" = 1 ]; then
  references=(); [ -d docs/grid_references/eval_cache ] && references=(--reference-cache docs/grid_references/eval_cache)
  $SINRL report runs/grid --out runs/grid_report --robustness-on circle_crossing --jobs "$JOBS" \
    --no-progress "${references[@]}"
  bash tools/keep_run.sh runs/grid/*/*/seed_*
  mkdir -p docs/grid_references/eval_cache
  cp -r runs/grid_report/eval_cache/. docs/grid_references/eval_cache/
fi
exit
}
