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
