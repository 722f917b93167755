import json
import re
import time
from pathlib import Path

import numpy as np
import pytest

from sinrl.cli import main
from sinrl.sim import SCENARIOS


def test_scripted_demo_writes_figure_config_and_metrics(tmp_path):
    assert main(["demo", "--scripted", "--out", str(tmp_path), "--seed", "2"]) == 0
    assert (tmp_path / "trajectory.png").stat().st_size > 5000
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["sim"]["scenario"] == "circle_crossing" and config["seed"] == 2
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["outcome"] in {"goal", "collision", "timeout"}


def test_unknown_scenario_names_the_choices(capsys):
    unknown = "no-such-scenario"
    while unknown in SCENARIOS:  # guaranteed unknown, whatever scenarios are added
        unknown += "-x"
    with pytest.raises(SystemExit):
        main(["train", "--algo", "spiking-ppo-sd", "--steps", "8", "--out", "x",
              "--scenario", unknown])
    err = capsys.readouterr().err
    assert all(name in err for name in SCENARIOS)


def test_demo_trains_evaluates_renders_and_estimates_energy(tmp_path):
    small = tmp_path / "small.json"
    small.write_text(json.dumps({"imitation": {"episodes": 3, "epochs": 1, "dagger_episodes": 2,
                                               "dagger_epochs": 1}}))
    out = tmp_path / "demo"  # a folder of its own: tmp_path holds the user's small.json
    shipped = Path(__file__).parents[1] / "docs/results/spiking-ppo-sd"
    started = time.time() - 120  # as make demo gives it: two minutes of installation before
    assert main(["demo", "--out", str(out), "--steps", "256", "--episodes", "3",
                 "--config", str(small), "--no-progress", "--ready", str(shipped),
                 "--started-at", str(started)]) == 0
    ready = (out / "ready/results.md").read_text()  # the shipped policy, before the training
    assert "shipped policy" in ready and "| spiking-ppo-sd |" in ready and "loihi" in ready
    assert (out / "ready/trajectory.png").exists() and "PPO phase" not in ready
    tmp_path = out
    assert (tmp_path / "model/imitation.csv").exists()
    for name in ("results.md", "trajectory.png", "energy.json", "energy.png",
                 "eval/metrics.json", "model/policy.json"):
        assert (tmp_path / name).exists(), name
    text = (tmp_path / "results.md").read_text()
    assert "Goal (%)" in text and "loihi" in text
    assert "awareness `mixed`" in text and "| goal-seeker |" in text
    assert "PPO phase:" in text and "env-steps/s on this machine" in text  # the time it took
    spent = re.search(r"Demo: ([\d.]+) min in all \(from `make demo`'s start, installation "
                      r"included\) on .+, \d+ cores: shipped policy [\d.]+ min, imitation", text)
    assert spent and 2.0 <= float(spent.group(1)) <= (time.time() - started) / 60 + 0.05
    config = json.loads((tmp_path / "model/config.json").read_text())
    assert config["preset"] == "fast"  # Spiking-PPO-SD's default settings


def test_eval_with_awareness_and_sim_overrides_records_them(tmp_path):
    out = tmp_path / "gs"
    assert main(["eval", "--model", "goal-seeker", "--scenario", "circle_crossing",
                 "--episodes", "4", "--n-envs", "2", "--awareness", "invisible",
                 "--sim", "n_agents=5", "orca.time_horizon=2.5", "--out", str(out),
                 "--no-progress"]) == 0
    sim = json.loads((out / "metrics.json").read_text())["sim"]
    assert (sim["awareness"], sim["n_agents"], sim["orca"]["time_horizon"]) == (
        "invisible", 5, 2.5)
    assert json.loads((out / "config.json").read_text())["sim"] == sim
    episodes = np.load(out / "episodes.npz")
    assert episodes["awareness"].shape == (4, 4) and not episodes["awareness"].any()


@pytest.mark.parametrize("args, message", [
    (["--sim", "agents=5"], "unknown simulator setting 'agents'"),
    (["--sim", "n_agents"], "--sim takes KEY=VALUE"),
    (["--sim", "scenario=random"], "--sim cannot set the scenario"),
    (["--sim", "awareness=shy"], "unknown awareness preset 'shy'"),
])
def test_bad_simulator_settings_are_one_line_errors(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        main(["eval", "--model", "orca", "--scenario", "random", "--episodes", "2",
              "--out", str(tmp_path / "x"), "--no-progress", *args])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_bad_awareness_preset_lists_the_choices(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["eval", "--model", "orca", "--scenario", "random", "--out", "x",
              "--awareness", "polite"])
    assert exc.value.code == 2
    assert "courteous" in capsys.readouterr().err


def test_energy_of_an_untrained_policy_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["energy", "--model", "goal-seeker", "--scenario", "random", "--out",
              str(tmp_path / "e"), "--no-progress"])
    assert exc.value.code == 2 and "goal-seeker has no energy estimate" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["eval", "render", "energy"])
def test_seeds_are_checked_the_same_everywhere(tmp_path, capsys, command):
    with pytest.raises(SystemExit) as exc:
        main([command, "--model", "orca", "--scenario", "random", "--seed", "-1",
              "--out", str(tmp_path / "o.png")])
    assert exc.value.code == 2 and "must be an integer in [0" in capsys.readouterr().err


def test_an_out_below_a_file_is_a_one_line_error(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    with pytest.raises(SystemExit) as exc:
        main(["eval", "--model", "goal-seeker", "--scenario", "random", "--episodes", "2",
              "--out", str(tmp_path / "file" / "eval"), "--no-progress"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "cannot create the output folder" in err
    assert str(tmp_path / "file" / "eval") in err and "Traceback" not in err


@pytest.mark.parametrize("extra, message", [
    (["--awareness", "mixed", "--sim", "awareness=invisible"], "both set the awareness"),
    (["--human-model", "sfm", "--sim", "human_model=orca"], "both set the human model"),
    (["--seed", "1", "--seeds", "0-2"], "both choose the seeds")])
def test_conflicting_flags_are_refused_with_both_named(tmp_path, capsys, extra, message):
    with pytest.raises(SystemExit) as exit_:
        main(["train", "--algo", "spiking-ppo-sd", "--scenario", "circle_crossing", "--steps",
              "8", "--out", str(tmp_path / "run"), "--no-progress", *extra])
    assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("extra, message", [
    (["--address", "auto"], "needs --executor ray"),
    (["--threads", "100000"], "more than any machine has")])
def test_flags_that_do_nothing_or_cannot_be_are_refused(tmp_path, capsys, extra, message):
    with pytest.raises(SystemExit) as exit_:
        main(["train", "--algo", "spiking-ppo-sd", "--scenario", "circle_crossing", "--steps",
              "8", "--out", str(tmp_path / "run"), "--no-progress", *extra])
    assert exit_.value.code == 2 and message in capsys.readouterr().err
