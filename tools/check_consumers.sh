#!/usr/bin/env bash
# The exported policies in the consumers' own toolchains, each in its own environment
# (docs/deploy.md). One line per consumer: the agreement with the policy.
#   bash tools/check_consumers.sh [MODEL_SD] [MODEL_CUBA]
# (default: the kept docs/results/spiking-ppo-sd and -cuba, graded spikes; then the
# binary-spike CUBAs, whose NIR snnTorch and Norse run: CUBA_BINARY, default the trained
# residual of docs/experiments/navigation/cuba_binary_res_safe_c6, and the test fixture of
# tests/export/data), and then the closed loop: CLOSED_LOOP episodes (default 20; 0 skips
# it) of the SD, the CUBA and CUBA_BINARY driven by the network in Lava against the file's
# numpy reference (tools/consumers/closed_loop.py).
# Environments under .consumers/ (built once, kept; delete the folder to rebuild):
#   lava  Python 3.10 (lava-nc 0.10 / lava-dl 0.6 support only 3.10; lava-dl pins torch 2.3,
#         whose PyPI build brings CUDA libraries: ~5 GB, kept out of `make test`)
#   nir   Python 3.11 with snnTorch 1.0 and Norse 1.1 (Norse needs torchvision: torch 2.14.1)
# COUNT observations per policy (default 200; ~1 s per inference in Lava's CPU simulation).
# Needs: sinrl's .venv (built here with `make .venv/.installed` when missing), a Python 3.10 and a 3.11 (PY310 / PY311 name
# them; else the first of python3.X on PATH and ~/.pyenv/versions/3.X.* that runs), about
# 11 GB of disk for the two environments and, the first time, ~20 minutes of pip.
{  # read whole before it runs: an edit during its ~hour must not change the running copy
set -euo pipefail
cd "$(dirname "$0")/.."
export OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1  # exact agreement needs one summation order (docs/deploy.md)
SD=${1:-docs/results/spiking-ppo-sd}
CUBA=${2:-docs/results/spiking-ppo-cuba}
# binary spikes: NIR has no graded CUBA
CUBA_BINARY=${CUBA_BINARY:-docs/experiments/navigation/cuba_binary_res_safe_c6/seed_0}
FIXTURE=tests/export/data/cuba_binary
CLOSED_LOOP=${CLOSED_LOOP:-20}
COUNT=${COUNT:-200}
ENVS=.consumers

# find_python X.Y: the first interpreter of that version that runs (a pyenv shim of a
# version that is not selected is on PATH but fails, so each candidate is tried)
find_python() {
  local want=$1 candidate
  for candidate in "$(command -v "python$want" || true)" "$HOME"/.pyenv/versions/"$want".*/bin/python; do
    [ -n "$candidate" ] && [ -x "$candidate" ] || continue
    if "$candidate" -c "import sys; assert sys.version_info[:2] == tuple(map(int, '$want'.split('.')))" \
        2> /dev/null; then
      echo "$candidate"
      return
    fi
  done
  echo "check_consumers: no working Python $want found; set PY${want/./} to one" >&2
  exit 2
}

if [ ! -f .venv/.installed ]; then
  echo "check_consumers: building sinrl's .venv first (make .venv/.installed)..."
  make .venv/.installed
fi
PY310=${PY310:-$(find_python 3.10)}
PY311=${PY311:-$(find_python 3.11)}
mkdir -p "$ENVS"

# make_env NAME PYTHON PACKAGE...: a venv under $ENVS, built once
make_env() {
  local env=$ENVS/$1 python=$2
  shift 2
  [ -f "$env/.installed" ] && return
  echo "building $env with $python (pip; several GB, minutes)..."
  "$python" -m venv "$env"
  "$env/bin/pip" install -q "$@"
  touch "$env/.installed"
}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# every agreement line also goes to docs/consumers.txt (this script's own file; `make readme`
# renders it into docs/deploy.md), replaced as a whole once the run finishes
results=$work/results.txt
report() { tee -a "$results"; }
make_env lava "$PY310" "lava-nc==0.10.0" "lava-dl==0.6.0" "torch==2.3.1" "torchvision==0.18.1" \
  "numpy>=1.24.4,<2" "opencv-python-headless>=4.8.1.78,<4.11"
make_env nir "$PY311" "torch==2.14.1" "torchvision==0.29.1" "snntorch==1.0.0" \
  "norse==1.1.0" "nir==1.0.8" "nirtorch==2.6"
for model in "$SD" "$CUBA" "$CUBA_BINARY" "$FIXTURE"; do
  out=$work/$(echo "$model" | tr / _)
  echo "$model: recording $COUNT observations, then Lava, snnTorch and Norse..."
  .venv/bin/python tools/consumers/record.py "$model" "$out" --observations "$COUNT" > /dev/null
  "$ENVS/lava/bin/python" tools/consumers/lava_netx.py "$out" > "$out/lava.log" 2>&1 || {
    echo "lava $model: failed, see below"; tail -5 "$out/lava.log"; continue; }
  .venv/bin/python tools/consumers/compare.py "$out" lava | sed "s|^|$model: |" | report
  [ -f "$out/policy.nir" ] || continue
  for consumer in snntorch norse; do
    "$ENVS/nir/bin/python" tools/consumers/nir_torch.py "$out" $consumer > "$out/$consumer.log" 2>&1 || {
      echo "$consumer: failed, see below"; tail -5 "$out/$consumer.log"; continue; }
    .venv/bin/python tools/consumers/compare.py "$out" $consumer | sed "s|^|$model: |" | report
  done
done
if [ "$CLOSED_LOOP" -gt 0 ]; then
  for model in "$SD" "$CUBA" "$CUBA_BINARY"; do
    echo "$model: $CLOSED_LOOP closed-loop episodes in Lava (minutes)..."
    .venv/bin/python tools/consumers/closed_loop.py "$model" --episodes "$CLOSED_LOOP" \
      --lava "$ENVS/lava/bin/python" | tail -1 | sed "s|^|$model: |" | report
  done
fi
{ echo "# bash tools/check_consumers.sh, $(date -u +%Y-%m-%d), COUNT=$COUNT observations"
  cat "$results"; } > docs/consumers.txt
echo "wrote docs/consumers.txt"
exit
}
