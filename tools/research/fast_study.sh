#!/usr/bin/env bash
# The fast-training study (docs/training.md, "Training in minutes"): two `sinrl tune` workers,
# one per core, share one Optuna study of which PPO and imitation settings make
# Spiking-PPO-SD learn circle crossing within a small budget (docs/experiments/fast/space.json).
#   bash tools/research/fast_study.sh            # runs until the study holds TRIALS trials
# Killed (a session's end), it resumes where it stopped: the same command joins the same
# study; a killed worker's trial is marked failed after two heartbeats. The study's small
# files are copied to docs/experiments/fast: study.db (every study) and, under the study's name,
# best.json, trials.csv and the figures.
# TRIALS (default 40), BUDGET (PPO steps per trial, default 600000), SEEDS (training runs per
# trial, scored by the worst; default 2: the single-seed study "fast" of December 25 found
# settings that failed on one of two fresh seeds), STUDY (default fast-seeds$SEEDS) and OUT
# (runs/fast_study).
set -euo pipefail
cd "$(dirname "$0")/../.."
trials=${TRIALS:-40} budget=${BUDGET:-600000} out=${OUT:-runs/fast_study} seeds=${SEEDS:-2}
study=${STUDY:-fast-seeds$seeds}
mkdir -p "$out"
export OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1
for worker in 0 1; do
  .venv/bin/python -m sinrl.cli tune --threads 1 --algo spiking-ppo-sd --scenario circle_crossing \
    --trials "$trials" --budget "$budget" --seeds "$seeds" --study "$study" \
    --storage "sqlite:///$out/study.db" \
    --space docs/experiments/fast/space.json --out "$out/$study/worker_$worker" --no-progress \
    > "$out/${study}_worker_$worker.log" 2>&1 &
done
wait
dest=docs/experiments/fast/$study
mkdir -p "$dest"
cp "$out/study.db" docs/experiments/fast/study.db
for f in best.json best_trial.json trials.csv optimization_history.png param_importances.png \
         tune_config.json; do
  [ -f "$out/$study/worker_0/$f" ] && cp "$out/$study/worker_0/$f" "$dest/$f"
done
echo "kept the study in $dest"
