#!/usr/bin/env bash
# Keep every run of runs/grid in docs/ as what it is (tools/keep_run.sh --auto: a finished run
# in docs/grid, one in training from its newest checkpoint in docs/grid_partial), with this
# checkout's trainings paused around the copy so that no curve is copied half-written:
#   bash tools/keep_grid.sh          once (what a machine about to lose runs/ runs last)
#   bash tools/keep_grid.sh EVERY    every EVERY seconds until stopped (tools/readme_runs.sh
#                                    starts it with KEEP_EVERY), so a machine that goes loses at
#                                    most EVERY seconds and one checkpoint interval per training
# Only trainings started from this checkout (`sinrl.cli train` with this folder as their
# working directory) are paused, and they are continued however this script ends.
{  # read whole before it runs: a `git pull` during a grid of days must not change it
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd -P)

trainings() {  # the PIDs of this checkout's `sinrl.cli train` processes
  local pid
  for pid in $(pgrep -f "sinrl.cli train" || true); do
    [ "$(readlink "/proc/$pid/cwd" 2>/dev/null)" = "$root" ] && echo "$pid"
  done
  return 0
}

paused=""
resume() {
  # shellcheck disable=SC2086
  [ -n "$paused" ] && kill -CONT $paused 2>/dev/null
  paused=""
  return 0
}
trap resume EXIT
trap 'resume; exit 143' TERM INT HUP

keep_once() {
  local run
  paused=$(trainings | tr '\n' ' ')
  # shellcheck disable=SC2086
  [ -n "$paused" ] && kill -STOP $paused 2>/dev/null
  for run in runs/grid/*/*/seed_*; do
    [ -d "$run" ] && bash tools/keep_run.sh --auto "$run"
  done
  resume
}

if [ $# -eq 0 ]; then keep_once; exit 0; fi
while true; do
  sleep "$1" & wait $!  # `wait`, not a foreground sleep, so a signal is handled at once
  keep_once
done
exit
}
