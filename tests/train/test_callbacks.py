"""The training curve over resumes: wall time and episodes carried on, the final lineage read."""

import csv

import pytest

from sinrl.train.callbacks import CURVE_FIELDS, CurveWriter, read_curve, wall_time


def _write(path, rows):
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CURVE_FIELDS)
        for steps, episodes, wall in rows:
            w.writerow([steps, episodes, 0.0, 50.0, 0.5, 0.25, 0.25, 100.0, wall])


def test_a_resumed_run_carries_wall_time_and_episodes_on_from_its_checkpoint(tmp_path):
    path = tmp_path / "training_curve.csv"
    # killed at 3000 steps; the checkpoint it resumes from is at 2000
    _write(path, [(1000, 10, 5.0), (2000, 20, 10.0), (3000, 30, 15.0)])
    writer = CurveWriter(path, total=4000, start=2000, progress=False)
    writer.episode("goal")
    writer.row(2500, 1.0, 40.0)
    last = read_curve(path)
    assert list(last["timesteps"]) == [1000, 2000, 2500]  # the re-done 3000 is left out
    assert last["episodes"][-1] == 21
    assert 10.0 <= last["wall_time_s"][-1] < 11.0
    assert len(list(csv.reader(path.open()))) == 5  # the file keeps every row it had


def test_a_fresh_curve_starts_at_zero(tmp_path):
    path = tmp_path / "training_curve.csv"
    writer = CurveWriter(path, total=100, start=0, progress=False)
    writer.row(50, 0.0, 10.0)
    assert read_curve(path)["wall_time_s"][0] < 1.0
    assert read_curve(path)["episodes"][0] == 0


def test_wall_time_sums_the_segments_of_curves_that_restarted_their_clock(tmp_path):
    path = tmp_path / "training_curve.csv"
    _write(path, [(1000, 10, 5.0), (2000, 20, 10.0), (3000, 5, 4.0), (4000, 9, 8.0)])
    assert wall_time(path) == pytest.approx(18.0)
    _write(path, [(1000, 10, 5.0), (2000, 20, 10.0)])
    assert wall_time(path) == pytest.approx(10.0)


def test_spent_time_at_each_row_counts_the_work_a_resume_redid(tmp_path):
    path = tmp_path / "training_curve.csv"
    # killed at 3000 steps (15 s), resumed from 2000 with a clock that restarted at 0
    _write(path, [(1000, 10, 5.0), (2000, 20, 10.0), (3000, 30, 15.0), (2500, 25, 3.0),
                  (3000, 30, 6.0)])
    curve = read_curve(path)
    assert list(curve["timesteps"]) == [1000, 2000, 2500, 3000]
    assert list(curve["spent_s"]) == pytest.approx([5.0, 10.0, 18.0, 21.0])
    assert wall_time(path) == pytest.approx(21.0)
