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
#   bash tools/keep_run.sh --auto runs/grid/*/*/seed_*
# keeps each run as what it is: a finished one as above, one in training with --partial
# (tools/keep_grid.sh runs it on the whole grid with the trainings paused around the copy).
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/grid_lib.sh

keep_partial() {  # RUN REL
  local run=$1 dest="docs/grid_partial/$2" latest
  latest=$(newest_checkpoint "$run")
  [ -n "$latest" ] || { echo "skip $run: no checkpoint yet" >&2; return 0; }
  rm -rf "$dest"
  mkdir -p "$dest/checkpoints"
  for f in config.json training_curve.csv imitation.csv validation.csv sinrl-run.json; do
    [ -f "$run/$f" ] && cp "$run/$f" "$dest/$f"
  done
  cp -r "$latest" "$dest/checkpoints/"
  echo "kept $run (in training, ${latest##*/}) -> $dest"
}

keep_finished() {  # RUN REL
  local run=$1 rel=$2 dest="docs/grid/$2" partial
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
    (cd docs && rmdir -p "grid_partial/${rel%/*}" 2>/dev/null) || true  # its empty folders
  fi
  echo "kept $run -> $dest"
}

mode=finished
case "${1:-}" in --partial) mode=partial; shift ;; --auto) mode=auto; shift ;; esac
for run in "$@"; do
  run=${run%/}
  rel="${run#runs/grid/}"
  if [ "$mode" = partial ]; then keep_partial "$run" "$rel"; continue; fi
  if run_done "$run"; then keep_finished "$run" "$rel"
  elif [ "$mode" = auto ]; then keep_partial "$run" "$rel"
  else echo "skip $run: not finished" >&2
  fi
done
