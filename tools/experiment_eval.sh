#!/usr/bin/env bash
# Evaluate a finished experiment run (docs/training.md, "Through the crowd") and keep its
# small files with its evaluations under docs/experiments/:
#   bash tools/experiment_eval.sh runs/nav/NAME/seed_K docs/experiments/navigation/NAME/seed_K
# Deterministic, single-threaded, evaluation seed 0, each into RUN/eval/NAME: circle crossing
# and random (200 episodes each), --suite walls (200 per condition), --suite real (50 per
# condition: five recorded scenes, replayed and reactive) and --suite generalization (100 per
# condition); every suite evaluates the ORCA robot and the blind goal-seeker beside the run.
# Then the run's config, curves, manifest, policy and weights and each evaluation's small
# files (no checkpoints, no TensorBoard logs, no episodes.npz) are copied to DEST.
# EPISODES_REAL and EPISODES_WALLS change those counts (a quick look: 20). EVALS names the
# evaluations to run (default: all five; "circle_crossing" for a confirmation of training
# settings, docs/training.md "Training in minutes").
set -euo pipefail
cd "$(dirname "$0")/.."
run=${1%/} dest=${2%/}
[ -f "$run/policy.json" ] || { echo "$run: not finished (no policy.json)" >&2; exit 1; }
SINRL=".venv/bin/python -m sinrl.cli"
export OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1
EVALS=${EVALS:-circle_crossing random walls real generalization}
ev() { $SINRL eval --threads 1 --model "$run" --no-progress --force "$@"; }
for name in $EVALS; do
  case $name in
    circle_crossing|random) ev --scenario "$name" --episodes 200 --out "$run/eval/$name" ;;
    walls) ev --suite walls --episodes "${EPISODES_WALLS:-200}" --out "$run/eval/walls" ;;
    real) ev --suite real --episodes "${EPISODES_REAL:-50}" --out "$run/eval/real" ;;
    generalization) ev --suite generalization --episodes 100 --out "$run/eval/generalization" ;;
    *) echo "unknown evaluation $name" >&2; exit 2 ;;
  esac
done
mkdir -p "$dest"
for f in config.json training_curve.csv imitation.csv constraint.csv sinrl-run.json policy.json \
         model.safetensors; do
  [ -f "$run/$f" ] && cp "$run/$f" "$dest/$f"
done
for name in $EVALS; do
  mkdir -p "$dest/eval/$name"
  for f in config.json metrics.json suite.json suite.md sinrl-output.json; do
    [ -f "$run/eval/$name/$f" ] && cp "$run/eval/$name/$f" "$dest/eval/$name/$f"
  done
done
echo "evaluated and kept $run -> $dest"
