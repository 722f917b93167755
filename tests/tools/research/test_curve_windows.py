"""tools/research/curve_windows.py: training curves averaged over the window before each mark."""

import csv
import importlib.util
from pathlib import Path

import pytest

from sinrl.train.callbacks import CURVE_FIELDS

_SPEC = importlib.util.spec_from_file_location(
    "curve_windows", Path(__file__).parents[3] / "tools" / "research" / "curve_windows.py")
curve_windows = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(curve_windows)


def _run(tmp_path, goal_by_step):
    run = tmp_path / "run"
    run.mkdir()
    with (run / "training_curve.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CURVE_FIELDS)
        for i, (steps, goal) in enumerate(goal_by_step):
            w.writerow([steps, i, 2 * goal, 50.0, goal, 1 - goal, 0.0, 100.0, float(i)])
    return run


def test_marks_parse_as_inclusive_ranges_or_lists():
    assert curve_windows.parse_marks("1e6:3e6:1e6") == [1_000_000, 2_000_000, 3_000_000]
    assert curve_windows.parse_marks("2.5e5,1e6") == [250_000, 1_000_000]
    with pytest.raises(ValueError, match="step > 0"):
        curve_windows.parse_marks("1e6:2e6:0")


def test_each_mark_averages_only_the_rows_of_its_window(tmp_path):
    run = _run(tmp_path, [(100, 0.1), (200, 0.3), (300, 0.5), (400, 0.9)])
    curve = curve_windows.read_curve(run / "training_curve.csv")
    means = curve_windows.window_means(curve, "goal_rate", [200, 400, 500], window=200)
    assert means[0] == pytest.approx(0.2)  # rows 100 and 200
    assert means[1] == pytest.approx(0.7)  # rows 300 and 400, not 200
    assert means[2] is None  # past the last row


def test_the_table_joins_columns_and_names_a_missing_one(tmp_path):
    run = _run(tmp_path, [(100, 0.25), (200, 0.75)])
    text = curve_windows.table([run], ["goal_rate", "ep_reward_mean"], [200], window=200)
    assert text.splitlines()[-1].endswith("| 0.50 / 1.00 |")
    with pytest.raises(KeyError, match="goal_rat"):
        curve_windows.table([run], ["goal_rat"], [200], window=200)
