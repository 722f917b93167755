# SINRL — `make demo` and `make test` set everything up on a fresh machine.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench readme clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev,cluster]'
	# pyrvo (RVO2) is the ORCA test oracle; its metadata pulls extra packages, hence --no-deps
	$(PY) -m pip install -q --no-deps pyrvo==0.4.3
	touch $(STAMP)

# when make started (read before any prerequisite is built): the demo's results.md says its
# time in all, the installation included
START := $(shell date +%s)

demo: $(STAMP)
	$(PY) -m sinrl.cli demo --out runs/demo --ready docs/results/spiking-ppo-sd \
		--started-at $(START)

# two pytest workers, each single-threaded (threads of two processes would fight over 2 cores)
test: $(STAMP)
	NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 $(PY) -m pytest -q -n 2 --durations=5

# ruff, and the one-way flow of the package's rooms (import-linter contracts in pyproject.toml)
lint: $(STAMP)
	$(VENV)/bin/ruff check src tests benchmarks tools
	$(VENV)/bin/lint-imports

bench: $(STAMP)
	mkdir -p benchmarks/results
	$(PY) benchmarks/bench_sim.py --out benchmarks/results/bench_sim.json
	$(PY) benchmarks/bench_snn.py --out benchmarks/results/bench_snn.json
	$(PY) benchmarks/bench_train.py --out benchmarks/results/bench_train.json
	$(PY) benchmarks/bench_train.py --threads 2 --out benchmarks/results/bench_train_2threads.json
	$(PY) benchmarks/bench_train.py --update --out benchmarks/results/bench_update.json
	$(PY) benchmarks/bench_train.py --floor --out benchmarks/results/bench_floor.json
	$(PY) benchmarks/bench_baselines.py --out benchmarks/results/bench_baselines.json
	$(PY) benchmarks/bench_train.py --contention --out benchmarks/results/bench_contention.json
	$(PY) benchmarks/bench_versions.py --against 7cacb70 --rounds 7 \
		--out benchmarks/results/bench_versions.json

readme: $(STAMP)
	$(PY) tools/update_readme.py
	$(PY) tools/scenes_figure.py

clean:
	rm -rf $(VENV) runs .pytest_cache
