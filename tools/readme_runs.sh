#!/usr/bin/env bash
# The README's results: every approach trained under the default humans (ORCA, awareness
# `mixed`) on each training scenario, then `sinrl report` (cross-validation on the three
# scenarios, robustness over the awareness presets, density sweep, the paper's claims, the
# behaviour figure) beside the ORCA, SFM and blind goal-seeker references. `make readme`
# renders it.
#   bash tools/readme_runs.sh [APPROACH ...]        (default: all four)
#   SCENARIOS="circle_interaction circle_crossing random" bash tools/readme_runs.sh
#                                                   (the paper's three row groups)
# Spiking-PPO-SD: seeds 0-4, the other approaches seeds 0-2, each PPO approach the imitation
# of the cautious ORCA robot + STEPS PPO steps on its training distribution
# (docs/generalization.md); SARL: 3,000 imitation episodes + SARL_STEPS RL steps. JOBS
# trainings run at once, each on one thread (two single-threaded runs on two cores beat one
# two-threaded run). Started runs resume (a run stopped before its first checkpoint starts
# again) and finished ones are skipped: rerun to continue. REPORT=0 trains without the
# report. The run folders: runs/grid/APPROACH/SCENARIO/seed_K.
set -euo pipefail
cd "$(dirname "$0")/.."
SINRL=".venv/bin/python -m sinrl.cli"
STEPS=${STEPS:-4000000}
SARL_STEPS=${SARL_STEPS:-1000000}
SCENARIOS=${SCENARIOS:-circle_crossing}
SD_SEEDS=${SD_SEEDS:-0 1 2 3 4}
SEEDS=${SEEDS:-0 1 2}
JOBS=${JOBS:-2}
REPORT=${REPORT:-1}
jobs=()
for sc in $SCENARIOS; do
  for a in ${@:-spiking-ppo-sd spiking-ppo-cuba si-ppo sarl}; do
    seeds=$SEEDS; steps=$STEPS
    if [ "$a" = spiking-ppo-sd ]; then seeds=$SD_SEEDS; fi
    if [ "$a" = sarl ]; then steps=$SARL_STEPS; fi
    for s in $seeds; do
      run="runs/grid/$a/$sc/seed_$s"
      [ -f "$run/policy.json" ] && continue
      resume=""; [ -f "$run/config.json" ] && resume="--resume"
      jobs+=("$SINRL train --algo $a --scenario $sc --seed $s --steps $steps --out $run $resume --no-progress")
    done
  done
done
if [ ${#jobs[@]} -gt 0 ]; then
  printf '%s\n' "${jobs[@]}" | NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 xargs -P "$JOBS" -I{} sh -c '{} > /dev/null'
fi
if [ "$REPORT" = 1 ]; then $SINRL report runs/grid --out runs/grid_report --no-progress; fi
