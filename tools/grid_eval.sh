#!/usr/bin/env bash
# Evaluate finished grid runs and keep them with their evaluations in docs/grid (the files
# tools/grid_table.py and the README's grid section read):
#   bash tools/grid_eval.sh runs/grid/ALGO/SCENARIO/seed_K [...]
# Per run, deterministic and single-threaded: 200 circle-crossing episodes under `mixed` and
# under `invisible` humans, then `--suite generalization` with 100 episodes per condition;
# each evaluation's metrics and config are copied to docs/grid/ALGO/SCENARIO/seed_K/eval/
# (cc_mixed, cc_invisible, suite), after tools/keep_run.sh has copied the run's small files.
# An unfinished run (no policy.json) is skipped; WAIT=1 waits for it instead. SUITE_ONLY=1
# reruns only the suite (after a change of its conditions) and keeps its two files.
set -euo pipefail
cd "$(dirname "$0")/.."
SINRL=".venv/bin/python -m sinrl.cli"
export OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1
for run in "$@"; do
  run=${run%/}
  while [ ! -f "$run/policy.json" ]; do
    [ "${WAIT:-0}" = 1 ] || { echo "skip $run: not finished" >&2; continue 2; }
    sleep 30
  done
  out="runs/grid_eval/${run#runs/grid/}"
  dest="docs/grid/${run#runs/grid/}/eval"
  if [ "${SUITE_ONLY:-0}" != 1 ]; then
    $SINRL eval --threads 1 --model "$run" --scenario circle_crossing --episodes 200 \
      --out "$out/cc_mixed" --no-progress
    $SINRL eval --threads 1 --model "$run" --scenario circle_crossing --awareness invisible \
      --episodes 200 --out "$out/cc_invisible" --no-progress
    bash tools/keep_run.sh "$run"
    mkdir -p "$dest"
    for name in cc_mixed cc_invisible; do
      cp "$out/$name/metrics.json" "$dest/$name.json"
      cp "$out/$name/config.json" "$dest/$name.config.json"
    done
  fi
  $SINRL eval --threads 1 --model "$run" --suite generalization --episodes 100 \
    --out "$out/suite" --no-progress
  mkdir -p "$dest"
  cp "$out/suite/suite.json" "$dest/suite.json"
  cp "$out/suite/config.json" "$dest/suite.config.json"
  echo "evaluated and kept $run -> $dest"
done
