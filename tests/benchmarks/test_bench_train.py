"""benchmarks/bench_train.py leaves nothing behind: no SB3-<date> logger folder in /tmp."""

import importlib.util
import tempfile
from pathlib import Path

BENCH = Path(__file__).parents[2] / "benchmarks" / "bench_train.py"


def _bench(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH.parent))  # the scripts import their common.py
    spec = importlib.util.spec_from_file_location("bench_train", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_timed_trainers_write_no_logger_folder(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where SB3's default would go
    bench = _bench(monkeypatch)
    assert bench.rate(bench.mlp_trainer(bench.resolved("spiking-ppo-sd")["ppo"]), 64) > 0
    assert bench.rate(bench.sinrl_trainer("spiking-ppo-sd", tmp_path / "runs"), 64) > 0
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith("SB3-")]
