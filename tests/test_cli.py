import json

import pytest

from sinrl.cli import main


def test_demo_writes_figure_config_and_metrics(tmp_path):
    assert main(["demo", "--out", str(tmp_path), "--seed", "2"]) == 0
    assert (tmp_path / "trajectory.png").stat().st_size > 5000
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["sim"]["scenario"] == "circle_crossing" and config["seed"] == 2
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["outcome"] in {"goal", "collision", "timeout"}


def test_unknown_scenario_names_the_choices(capsys):
    with pytest.raises(SystemExit):
        main(["demo", "--scenario", "corridor"])
    assert "circle_interaction" in capsys.readouterr().err
