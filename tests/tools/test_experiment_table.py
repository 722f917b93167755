"""tools/experiment_table.py: the navigation study's rows are the kept evaluation files'."""

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).parents[2]
_SPEC = importlib.util.spec_from_file_location("experiment_table",
                                               ROOT / "tools" / "experiment_table.py")
experiment_table = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(experiment_table)
FOLDER = ROOT / "docs" / "experiments" / "navigation"


def test_every_kept_run_is_a_row_of_its_own_numbers():
    lines = experiment_table.table(FOLDER)
    assert lines[0].startswith("Humans: ORCA humans, awareness `mixed`")
    for run in sorted(FOLDER.glob("*/seed_*")):
        row = next(line for line in lines if line.startswith(f"| {run.parent.name} {run.name} |"))
        path = run / "eval" / "circle_crossing" / "metrics.json"
        if path.exists():
            cc = json.loads(path.read_text())
            assert f"| {cc['goal_rate']:.1f} / {cc['collision_rate']:.1f} |" in row
        else:  # evaluated elsewhere only (the room run): its circle-crossing cells are empty
            assert row.split(" | ")[1] == "–"
    assert any(line.startswith("| orca (reference) | 94.5 / 5.5 |") for line in lines)


def test_the_readmes_navigation_claims_hold_on_every_row():
    # README: "On every seed in the table: circle crossing >= 97 % goal at DR <= 1.3 within
    # 1.25 x the ORCA robot's time, random >= 91 %, the recorded crowds above the ORCA robot"
    readme = (ROOT / "README.md").read_text()
    block = readme.split("<!-- navigation:start -->")[1].split("<!-- navigation:end -->")[0]
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in block.splitlines()
            if line.startswith("| ") and not line.startswith("| run ")]
    orca = next(r for r in rows if r[0] == "orca (reference)")
    runs = [r for r in rows if "reference" not in r[0] and "paper reward" not in r[0]]
    assert len(runs) >= 5
    orca_time, orca_real = float(orca[3]), float(orca[8].split()[0])
    for run, cc, dr, time, _, _, rnd, _, real, _ in runs:
        assert float(cc.split(" / ")[0]) >= 97.0 and float(dr) <= 1.3, run
        assert float(time) <= 1.25 * orca_time and float(rnd) >= 91.0, run
        assert float(real.split()[0]) > orca_real, run


def test_a_confirmation_row_is_its_runs_curve_and_evaluation(tmp_path):
    run = tmp_path / "confirm" / "seed_3"
    (run / "eval" / "circle_crossing").mkdir(parents=True)
    (run / "training_curve.csv").write_text(
        "timesteps,episodes,goal_rate,wall_time_s\n"
        "500000,10,0.50,1.0\n1000000,20,0.96,2.0\n1500000,30,0.90,3.0\n")
    (run / "eval" / "circle_crossing" / "metrics.json").write_text(json.dumps(
        {"goal_rate": 97.5, "collision_rate": 2.0, "timeout_rate": 0.5,
         "dr_success_mean": 1.234, "time_to_goal_s": float("nan")}))
    lines = experiment_table.confirm_table(tmp_path / "confirm")
    row = next(line for line in lines if line.startswith("| seed_3 |"))
    assert row == "| seed_3 | 1.50M | 90 % | 1.00M | 97.5 / 2.0 / 0.5 | 1.23 | – |"
    assert any(line.startswith("| orca (reference) |") for line in lines)
