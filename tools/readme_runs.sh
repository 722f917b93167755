#!/usr/bin/env bash
# The README's results table: each approach on circle_crossing (seed 0), evaluated on 200
# circle_crossing episodes. PPO algorithms train 2e6 steps; SARL imitates 3,000 ORCA episodes
# then trains 1e6 RL steps; orca and sfm need no training. Then `make readme` renders them.
#   bash tools/readme_runs.sh [APPROACH ...]
set -euo pipefail
cd "$(dirname "$0")/.."
SINRL=".venv/bin/python -m sinrl.cli"
STEPS=${STEPS:-2000000}
SARL_STEPS=${SARL_STEPS:-1000000}
for a in ${@:-spiking-ppo-sd spiking-ppo-cuba si-ppo sarl orca sfm}; do
  run="runs/readme/$a/circle_crossing/seed_0"
  model="$run"
  case "$a" in
    orca|sfm) model="$a" ;;
    sarl) steps=$SARL_STEPS ;;
    *) steps=$STEPS ;;
  esac
  if [ "$model" = "$run" ] && [ ! -f "$run/policy.json" ]; then
    $SINRL train --algo "$a" --scenario circle_crossing --seed 0 --steps "$steps" --out "$run" --no-progress
  fi
  $SINRL eval --model "$model" --scenario circle_crossing --episodes 200 --seed 0 \
    --out "$run/eval_circle_crossing" --no-progress
done
