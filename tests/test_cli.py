import json

import pytest

from sinrl.cli import main


def test_scripted_demo_writes_figure_config_and_metrics(tmp_path):
    assert main(["demo", "--scripted", "--out", str(tmp_path), "--seed", "2"]) == 0
    assert (tmp_path / "trajectory.png").stat().st_size > 5000
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["sim"]["scenario"] == "circle_crossing" and config["seed"] == 2
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["outcome"] in {"goal", "collision", "timeout"}


def test_unknown_scenario_names_the_choices(capsys):
    with pytest.raises(SystemExit):
        main(["demo", "--scenario", "corridor"])
    assert "circle_interaction" in capsys.readouterr().err


def test_demo_trains_evaluates_renders_and_estimates_energy(tmp_path):
    assert main(["demo", "--out", str(tmp_path), "--steps", "256", "--episodes", "3",
                 "--no-progress"]) == 0
    for name in ("results.md", "trajectory.png", "energy.json", "energy.png",
                 "eval/metrics.json", "model/policy.json"):
        assert (tmp_path / name).exists(), name
    text = (tmp_path / "results.md").read_text()
    assert "Goal (%)" in text and "loihi" in text


def test_reproduce_smoke(tmp_path):
    assert main(["reproduce", "--budget", "smoke", "--out", str(tmp_path), "--no-progress"]) == 0
    assert (tmp_path / "report/report.md").exists()
    assert len(list((tmp_path / "runs").rglob("policy.json"))) == 12  # 4 approaches x 3
