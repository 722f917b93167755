#!/usr/bin/env bash
# Copy a finished run's small files (config, curves, policy and weights, the report's cached
# evaluations; no checkpoints, no TensorBoard logs) from runs/ into docs/grid/, the same path
# below it, so that a grid survives a machine that loses runs/:
#   bash tools/keep_run.sh runs/grid/ALGO/SCENARIO/seed_K
# `cp -r docs/grid/. runs/grid/` puts them back for `sinrl report`.
#   bash tools/keep_run.sh --partial runs/grid/ALGO/SCENARIO/seed_K
# keeps a run still training (stop or pause it first) in docs/grid_partial/: its config,
# curves, manifest and latest checkpoint (about 1 MB), enough for `sinrl train --resume` to
# continue it on another machine (tools/readme_runs.sh puts it back). A finished run can be
# kept with --partial too (its final checkpoint), so a longer --steps can resume it on another
# machine. Keeping a finished run removes a partial copy of an earlier point of its training
# and leaves one of its final checkpoint in place.
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/grid_lib.sh
partial=0
if [ "${1:-}" = --partial ]; then partial=1; shift; fi
for run in "$@"; do
  rel="${run#runs/grid/}"
  if [ "$partial" = 1 ]; then
    latest=$(newest_checkpoint "$run")
    [ -n "$latest" ] || { echo "skip $run: no checkpoint yet" >&2; continue; }
    dest="docs/grid_partial/$rel"
    rm -rf "$dest"
    mkdir -p "$dest/checkpoints"
    for f in config.json training_curve.csv imitation.csv validation.csv sinrl-run.json; do
      [ -f "$run/$f" ] && cp "$run/$f" "$dest/$f"
    done
    cp -r "$latest" "$dest/checkpoints/"
    echo "kept $run (in training, ${latest##*/}) -> $dest"
    continue
  fi
  run_done "$run" || { echo "skip $run: not finished" >&2; continue; }
  dest="docs/grid/$rel"
  mkdir -p "$dest"
  for f in config.json training_curve.csv imitation.csv validation.csv policy.json model.safetensors; do
    [ -f "$run/$f" ] && cp "$run/$f" "$dest/$f"
  done
  if [ -d "$run/eval_cache" ]; then mkdir -p "$dest/eval_cache" && cp "$run"/eval_cache/*.json "$dest/eval_cache/" 2>/dev/null || true; fi
  # the partial copy of an earlier point of this training is superseded; one of its final
  # checkpoint (kept with --partial to be resumed to a longer budget) is not
  partial=$(newest_checkpoint "docs/grid_partial/$rel")
  if [ -n "$partial" ] && [ "$(ckpt_steps "$partial")" -lt "$(trained_steps "$run")" ]; then
    rm -rf "docs/grid_partial/$rel"
  fi
  echo "kept $run -> $dest"
done
