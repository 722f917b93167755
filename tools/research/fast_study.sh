#!/usr/bin/env bash
# The fast-training study (docs/training.md, "Training in minutes"): two `sinrl tune` workers,
# one per core, share one Optuna study of which PPO and imitation settings make
# Spiking-PPO-SD learn circle crossing within a small budget (docs/experiments/fast/space.json).
#   bash tools/research/fast_study.sh            # runs until the study holds TRIALS trials
# Killed (a session's end), it resumes where it stopped: the same command joins the same
# study; a killed worker's trial is marked failed after two heartbeats. The study's small
# files (study.db, best.json, trials.csv, the figures) are copied to docs/experiments/fast.
# TRIALS (default 40), BUDGET (PPO steps per trial, default 600000) and OUT (runs/fast_study).
set -euo pipefail
cd "$(dirname "$0")/../.."
trials=${TRIALS:-40} budget=${BUDGET:-600000} out=${OUT:-runs/fast_study}
mkdir -p "$out"
export OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1
for worker in 0 1; do
  .venv/bin/python -m sinrl.cli tune --threads 1 --algo spiking-ppo-sd --scenario circle_crossing \
    --trials "$trials" --budget "$budget" --study fast --storage "sqlite:///$out/study.db" \
    --space docs/experiments/fast/space.json --out "$out/worker_$worker" --no-progress \
    > "$out/worker_$worker.log" 2>&1 &
done
wait
dest=docs/experiments/fast
cp "$out/study.db" "$dest/study.db"
for f in best.json best_trial.json trials.csv optimization_history.png param_importances.png \
         tune_config.json; do
  [ -f "$out/worker_0/$f" ] && cp "$out/worker_0/$f" "$dest/$f"
done
echo "kept the study in $dest"
