"""``sinrl tune``: workers sharing one study, pruning, a killed worker, ``best.json``."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import optuna
import pytest
from optuna.trial import TrialState

from sinrl.cli import main
from sinrl.pipelines import tune as tune_module
from sinrl.pipelines.tune import load_space, make_storage, set_path

TINY = {"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4},
        "imitation": {"episodes": 4, "epochs": 1, "dagger_episodes": 2, "dagger_epochs": 1}}
SPACE = {"ppo.learning_rate": {"type": "float", "low": 1e-5, "high": 1e-3, "log": True},
         "ppo.log_std_init.1": {"type": "float", "low": -4.0, "high": -2.0}}


@pytest.fixture
def files(tmp_path):
    (tmp_path / "tiny.json").write_text(json.dumps(TINY))
    (tmp_path / "space.json").write_text(json.dumps(SPACE))
    return tmp_path


def tune_args(files, out, trials=4, budget=256, extra=()):
    return ["tune", "--algo", "spiking-ppo-sd", "--scenario", "circle_crossing",
            "--trials", str(trials), "--study", "s", "--storage",
            f"sqlite:///{files / 'study.db'}", "--out", str(out), "--budget", str(budget),
            "--episodes", "2", "--config", str(files / "tiny.json"), "--space",
            str(files / "space.json"), "--no-progress", "--threads", "1", *extra]


def study_of(files):
    return optuna.load_study(study_name="s", storage=f"sqlite:///{files / 'study.db'}")


def test_two_workers_share_one_study_and_best_json_trains(files, tmp_path):
    command = [sys.executable, "-m", "sinrl.cli"]
    # no pruner: which trials a median pruner stops depends on the workers' interleaving
    workers = [subprocess.Popen([*command, *tune_args(files, tmp_path / f"w{k}",
                                                      extra=("--pruner", "none"))],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
               for k in range(2)]
    for w in workers:
        _, err = w.communicate(timeout=600)
        assert w.returncode == 0, err[-2000:]
    trials = study_of(files).get_trials(states=(TrialState.COMPLETE,))
    assert len(trials) >= 4
    assert {t.user_attrs["worker"] for t in trials} == {str(tmp_path / "w0"),
                                                        str(tmp_path / "w1")}
    best = tmp_path / "w0" / "best.json"
    for name in ("best_trial.json", "trials.csv", "optimization_history.png"):
        assert (tmp_path / "w0" / name).exists()
    assert main(["train", "--algo", "spiking-ppo-sd", "--scenario", "circle_crossing",
                 "--steps", "128", "--config", str(best), "--out", str(tmp_path / "run"),
                 "--no-progress"]) == 0
    config = json.loads((tmp_path / "run" / "config.json").read_text())
    assert config["ppo"]["learning_rate"] == json.loads(best.read_text())["ppo"]["learning_rate"]


class PruneTheFirst(optuna.pruners.BasePruner):
    def prune(self, study, trial) -> bool:
        return trial.number == 0


def test_a_pruned_trial_stops_before_its_budget(files, tmp_path, monkeypatch):
    monkeypatch.setattr(tune_module, "make_pruner", lambda name, budget: PruneTheFirst())
    assert main(tune_args(files, tmp_path / "out", trials=2, budget=1024)) == 0
    first, second = study_of(files).get_trials()[:2]
    assert first.state == TrialState.PRUNED and second.state == TrialState.COMPLETE
    curve = (tmp_path / "out" / "trials" / "trial_0" / "training_curve.csv").read_text()
    steps = [int(line.split(",")[0]) for line in curve.splitlines()[1:]]
    assert max(steps) < 1024
    assert not (tmp_path / "out" / "trials" / "trial_0" / "policy.json").exists()


def test_a_killed_worker_leaves_the_study_usable(files, tmp_path):
    storage = f"sqlite:///{files / 'study.db'}"
    worker = subprocess.Popen([sys.executable, "-m", "sinrl.cli",
                               *tune_args(files, tmp_path / "w0", trials=2, budget=200_000,
                                          extra=("--heartbeat", "1"))],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        time.sleep(0.5)
        try:
            study = optuna.load_study(study_name="s", storage=storage)
        except KeyError:  # not created yet
            continue
        if study.get_trials(states=(TrialState.RUNNING,)):
            break
    # Optuna only fails trials that have sent a heartbeat: let the first one (1 s) arrive
    time.sleep(2.5)
    os.kill(worker.pid, signal.SIGKILL)
    worker.wait()
    time.sleep(3)  # the heartbeat (1 s) is stale after the grace period (2 s)
    assert main(tune_args(files, tmp_path / "w1", trials=2, budget=256,
                          extra=("--heartbeat", "1"))) == 0
    states = [t.state for t in study_of(files).get_trials()]
    assert states[0] == TrialState.FAIL and states.count(TrialState.COMPLETE) >= 1


def test_the_default_space_covers_the_ppo_and_neuron_parameters():
    space = load_space()
    assert {"ppo.learning_rate", "ppo.n_steps", "ppo.batch_size", "ppo.n_epochs",
            "ppo.clip_range", "ppo.gamma", "ppo.gae_lambda", "ppo.ent_coef",
            "ppo.log_std_init.0", "policy.snn_config.sfe.threshold",
            "policy.snn_config.san.voltage_decay"} <= set(space)


def test_bad_spaces_and_names_are_one_line_errors(files, tmp_path, capsys):
    (files / "space.json").write_text(json.dumps({"ppo.gamma": {"type": "normal"}}))
    with pytest.raises(SystemExit) as exit_:
        main(tune_args(files, tmp_path / "out"))
    assert exit_.value.code == 2 and "type 'normal'; valid: float, int, categorical" in (
        capsys.readouterr().err)


def test_paths_reach_into_sections_and_lists():
    config = {"ppo": {"log_std_init": [-1.0, -3.0]}}
    set_path(config, "ppo.log_std_init.1", -2.0)
    set_path(config, "policy.snn_config.sfe.threshold", 0.2)
    assert config == {"ppo": {"log_std_init": [-1.0, -2.0]},
                      "policy": {"snn_config": {"sfe": {"threshold": 0.2}}}}


def test_a_journal_file_is_a_storage(tmp_path):
    storage = make_storage(str(tmp_path / "study.log"), tmp_path)
    study = optuna.create_study(study_name="j", storage=storage)
    study.optimize(lambda trial: trial.suggest_float("x", 0, 1), n_trials=2)
    assert len(study.trials) == 2


def test_each_approach_searches_only_its_own_parameters():
    from sinrl.pipelines.tune import applicable

    space = load_space()
    sd, cuba = applicable(space, "spiking-ppo-sd"), applicable(space, "spiking-ppo-cuba")
    assert "policy.snn_config.san.threshold" in sd and "ppo.gamma" in sd
    assert "policy.snn_config.sfe.current_decay" in cuba
    assert "policy.snn_config.sfe.current_decay" not in sd
    assert not any(k.startswith("policy.snn_config") for k in applicable(space, "si-ppo"))
    assert applicable(space, "sarl") == {}  # no PPO section: a clear error, not failed trials


@pytest.mark.parametrize("storage, message", [
    ("notaurl", "neither a database URL"), ("foo://x", "Can't load plugin"),
    ("{file}/j.log", "cannot open the journal file")])
def test_a_bad_storage_is_a_one_line_error(tmp_path, storage, message):
    from sinrl.pipelines.tune import make_storage

    (tmp_path / "file").write_text("")
    with pytest.raises(ValueError, match=message):
        make_storage(storage.format(file=tmp_path / "file"), tmp_path)


def test_a_users_own_log_is_never_appended_to(tmp_path):
    from sinrl.pipelines.tune import make_storage

    mine = tmp_path / "notes.log"
    mine.write_text("2026-12-24 my own log line\n")
    with pytest.raises(ValueError, match="not an Optuna journal"):
        make_storage(str(mine), tmp_path)
    assert mine.read_text() == "2026-12-24 my own log line\n"
    journal = tmp_path / "study.log"  # a journal sinrl made is joined again
    optuna.create_study(study_name="j", storage=make_storage(str(journal), tmp_path))
    again = optuna.load_study(study_name="j", storage=make_storage(str(journal), tmp_path))
    assert again.study_name == "j"


def test_empty_storage_and_study_names_and_missing_drivers_are_refused(tmp_path):
    from sinrl.pipelines.tune import make_storage

    with pytest.raises(ValueError, match="--storage is empty"):
        make_storage("  ", tmp_path)
    with pytest.raises(ValueError, match="needs the Python package"):
        make_storage("postgresql://user@localhost:1/none", tmp_path)


def test_an_empty_study_name_is_refused(tmp_path, capsys):
    from sinrl.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["tune", "--algo", "spiking-ppo-sd", "--scenario", "circle_crossing", "--trials",
              "1", "--study", " ", "--out", str(tmp_path / "t"), "--no-progress"])
    assert exit_.value.code == 2 and "--study is empty" in capsys.readouterr().err
    assert not (tmp_path / "t").exists()


@pytest.mark.parametrize("spec, message", [
    ({"type": "float", "low": 1.0, "high": 0.5}, "must be below high"),
    ({"type": "float", "low": 0.5, "high": 0.5}, "must be below high"),
    ({"type": "int", "low": 1.5, "high": 4}, "must be int numbers"),
    ({"type": "float", "low": 0.0, "high": 1.0, "log": True}, "log range needs low > 0"),
    ({"type": "categorical", "choices": []}, "non-empty list"),
    ({"type": "float", "low": 0.1, "high": 1.0, "step": 0.1}, "unknown key"),
])
def test_a_bad_space_is_refused_before_any_trial(tmp_path, spec, message):
    path = tmp_path / "space.json"
    path.write_text(json.dumps({"ppo.gamma": spec}))
    with pytest.raises(ValueError, match=message):
        load_space(path)


def test_a_trial_of_several_seeds_scores_its_worst(files, tmp_path):
    out = tmp_path / "out"
    assert main(tune_args(files, out, trials=1, extra=("--seeds", "2", "--pruner", "none"))) == 0
    (trial,) = study_of(files).get_trials(states=(TrialState.COMPLETE,))
    assert len(trial.user_attrs["scores"]) == 2 and trial.value == min(trial.user_attrs["scores"])
    runs = [json.loads((out / "trials" / "trial_0" / f"seed_{k}" / "config.json").read_text())
            for k in (0, 1)]
    assert [r["seed"] for r in runs] == [0, 1]
    assert runs[0]["ppo"] == runs[1]["ppo"]  # the same suggested settings
    assert json.loads((out / "tune_config.json").read_text())["seeds"] == 2
