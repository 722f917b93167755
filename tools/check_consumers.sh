#!/usr/bin/env bash
# The exported policies in the consumers' own toolchains, each in its own environment
# (docs/deploy.md). One line per consumer: the agreement with the policy.
#   bash tools/check_consumers.sh [MODEL_SD] [MODEL_CUBA]
# (default: docs/results/spiking-ppo-sd and the binary-spike CUBA of tests/export/data)
# Environments under .consumers/ (built once, kept; delete the folder to rebuild):
#   lava  Python 3.10 (lava-nc 0.10 / lava-dl 0.6 support only 3.10; lava-dl pins torch 2.3,
#         whose PyPI build brings CUDA libraries: ~5 GB, kept out of `make test`)
#   nir   Python 3.11 with snnTorch 1.0 and Norse 1.1 (Norse needs torchvision: torch 2.14.1)
# COUNT observations per policy (default 200; ~1 s per inference in Lava's CPU simulation).
set -euo pipefail
cd "$(dirname "$0")/.."
SD=${1:-docs/results/spiking-ppo-sd}
CUBA=${2:-tests/export/data/cuba_binary}  # binary spikes: NIR has no graded CUBA
COUNT=${COUNT:-200}
ENVS=.consumers
PY310=${PY310:-$(command -v python3.10 || echo "$HOME/.pyenv/versions/3.10.13/bin/python")}
mkdir -p "$ENVS"

# make_env NAME PYTHON PACKAGE...: a venv under $ENVS, built once
make_env() {
  local env=$ENVS/$1 python=$2
  shift 2
  [ -f "$env/.installed" ] && return
  "$python" -m venv "$env"
  "$env/bin/pip" install -q "$@"
  touch "$env/.installed"
}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
make_env lava "$PY310" "lava-nc==0.10.0" "lava-dl==0.6.0" "torch==2.3.1" "torchvision==0.18.1" \
  "numpy>=1.24.4,<2" "opencv-python-headless>=4.8.1.78,<4.11"
make_env nir "${PY311:-python3.11}" "torch==2.14.1" "torchvision==0.29.1" "snntorch==1.0.0" \
  "norse==1.1.0" "nir==1.0.8" "nirtorch==2.6"
for model in "$SD" "$CUBA"; do
  out=$work/$(basename "$model")
  .venv/bin/python tools/consumers/record.py "$model" "$out" --observations "$COUNT" > /dev/null
  "$ENVS/lava/bin/python" tools/consumers/lava_netx.py "$out" > "$out/lava.log" 2>&1 || {
    echo "lava $(basename "$model"): failed, see below"; tail -5 "$out/lava.log"; continue; }
  .venv/bin/python tools/consumers/compare.py "$out" lava
  [ -f "$out/policy.nir" ] || continue
  for consumer in snntorch norse; do
    "$ENVS/nir/bin/python" tools/consumers/nir_torch.py "$out" $consumer > "$out/$consumer.log" 2>&1 || {
      echo "$consumer: failed, see below"; tail -5 "$out/$consumer.log"; continue; }
    .venv/bin/python tools/consumers/compare.py "$out" $consumer
  done
done
