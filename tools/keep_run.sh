#!/usr/bin/env bash
# Copy a finished run's small files (config, curves, policy and weights, the report's cached
# evaluations; no checkpoints, no TensorBoard logs) from runs/ into docs/grid/, the same path
# below it, so that a grid survives a machine that loses runs/:
#   bash tools/keep_run.sh runs/grid/ALGO/SCENARIO/seed_K
# `cp -r docs/grid/. runs/grid/` puts them back for `sinrl report`.
set -euo pipefail
cd "$(dirname "$0")/.."
for run in "$@"; do
  [ -f "$run/policy.json" ] || { echo "skip $run: not finished" >&2; continue; }
  dest="docs/grid/${run#runs/grid/}"
  mkdir -p "$dest"
  for f in config.json training_curve.csv imitation.csv validation.csv policy.json model.safetensors; do
    [ -f "$run/$f" ] && cp "$run/$f" "$dest/$f"
  done
  if [ -d "$run/eval_cache" ]; then mkdir -p "$dest/eval_cache" && cp "$run"/eval_cache/*.json "$dest/eval_cache/" 2>/dev/null || true; fi
  echo "kept $run -> $dest"
done
