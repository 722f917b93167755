#!/usr/bin/env bash
# The README's training results: each algorithm trained on circle_crossing for 2e6 steps
# (seed 0), evaluated on 200 circle_crossing episodes. Then `make readme` renders them.
#   bash tools/readme_runs.sh [ALGO ...]
set -euo pipefail
cd "$(dirname "$0")/.."
SINRL=".venv/bin/python -m sinrl.cli"
STEPS=${STEPS:-2000000}
for algo in "${@:-spiking-ppo-sd spiking-ppo-cuba si-ppo}"; do
  for a in $algo; do
    run="runs/readme/$a/circle_crossing/seed_0"
    if [ ! -f "$run/policy.json" ]; then
      $SINRL train --algo "$a" --scenario circle_crossing --seed 0 --steps "$STEPS" --out "$run" --no-progress
    fi
    $SINRL eval --model "$run" --scenario circle_crossing --episodes 200 --seed 0 \
      --out "$run/eval_circle_crossing" --no-progress
  done
done
