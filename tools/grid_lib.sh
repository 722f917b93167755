# Shared by tools/readme_runs.sh and tools/keep_run.sh (source it).
# run_done RUN [STEPS]: the run has a final policy for the steps its config.json asks (a run
# resumed with a longer --steps is in training again although it holds the earlier policy)
# and, when STEPS is given, for at least STEPS.
run_done() {
  [ -f "$1/policy.json" ] || return 1
  python3 - "$1" "${2:-0}" <<'PY'
import json, sys
from pathlib import Path
run, budget = Path(sys.argv[1]), int(float(sys.argv[2]))
trained = json.loads((run / "policy.json").read_text())["timesteps"]
config = run / "config.json"
asked = json.loads(config.read_text()).get("steps", 0) if config.exists() else 0
sys.exit(0 if trained >= max(asked, budget) else 1)
PY
}

# trained_steps RUN: the env-steps of the run's final policy.
trained_steps() {
  python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["timesteps"])' "$1/policy.json"
}

# ckpt_steps CHECKPOINT: the env-steps in a checkpoint folder's name (ckpt_N_steps).
ckpt_steps() {
  local name=${1##*/ckpt_}
  echo "${name%_steps}"
}

# newest_checkpoint RUN: the folder of RUN's newest checkpoint, or nothing (status 0 either way,
# so that `set -e -o pipefail` callers go on when a run has none).
newest_checkpoint() {
  ls -d "$1"/checkpoints/ckpt_*_steps 2>/dev/null | sort -V | tail -1 || true
}
