import numpy as np

from sinrl.train.callbacks import CURVE_FIELDS
from sinrl.viz import plot_training_curves, read_curve
from sinrl.viz.curves import band


def write_curve(path, steps, rewards):
    rows = [",".join(CURVE_FIELDS)]
    for s, r in zip(steps, rewards, strict=True):
        rows.append(",".join(str(v) for v in (s, 1, r, 100, 0.5, 0.1, 0.4, 1000, 1)))
    path.write_text("\n".join(rows) + "\n")
    return path


def test_band_is_mean_and_std_over_seeds(tmp_path):
    a = write_curve(tmp_path / "a.csv", [0, 100, 200], [0.0, 1.0, 2.0])
    b = write_curve(tmp_path / "b.csv", [0, 100, 200], [2.0, 3.0, 4.0])
    x, mean, std = band([read_curve(a), read_curve(b)], points=3)
    np.testing.assert_allclose(x, [0, 100, 200])
    np.testing.assert_allclose(mean, [1.0, 2.0, 3.0])
    np.testing.assert_allclose(std, [1.0, 1.0, 1.0])


def test_plot_writes_a_figure(tmp_path):
    a = write_curve(tmp_path / "a.csv", [0, 100, 200], [0.0, 1.0, 2.0])
    path = plot_training_curves({"circle_crossing": {"sd": [a, a]}, "random": {"sd": [a]}},
                                tmp_path / "curves.png")
    assert path.stat().st_size > 5000


def test_a_torn_last_row_is_left_out(tmp_path):
    from sinrl.viz.curves import read_curve

    path = tmp_path / "training_curve.csv"
    path.write_text("timesteps,ep_reward_mean\n4096,-1.5\n8192,-1.2\n12288,")
    curve = read_curve(path)
    assert list(curve["timesteps"]) == [4096.0, 8192.0]


def test_the_training_figure_has_a_reward_and_a_goal_row_per_training_scenario(
        tmp_path, monkeypatch):
    from sinrl.viz import curves

    a = write_curve(tmp_path / "a.csv", [0, 100, 200], [0.0, 1.0, 2.0])
    shapes = []
    real = curves.save_figure
    monkeypatch.setattr(curves, "save_figure",
                        lambda fig, path: shapes.append(
                            [[ax.get_ylabel() for ax in fig.axes]]) or real(fig, path))
    curves.plot_training_curves({"circle_crossing": {"sd": [a]}, "random": {"sd": [a]},
                                 "circle_interaction": {"sd": [a]}}, tmp_path / "c.png")
    labels = shapes[0][0]
    assert len(labels) == 6
    assert labels.count("training goal rate (%)") == 3


def test_an_approach_keeps_its_colour_in_every_panel(tmp_path, monkeypatch):
    from sinrl.viz import curves

    a = write_curve(tmp_path / "a.csv", [0, 100, 200], [0.0, 1.0, 2.0])
    lines = []
    real = curves.save_figure
    monkeypatch.setattr(curves, "save_figure", lambda fig, path: lines.extend(
        (line.get_label(), line.get_color()) for ax in fig.axes for line in ax.get_lines())
        or real(fig, path))
    # "sd" alone in the first panel would take the first colour without a fixed mapping
    curves.plot_training_curves({"circle_interaction": {"sd": [a]},
                                 "circle_crossing": {"cuba": [a], "sd": [a]}},
                                tmp_path / "c.png")
    sd = {colour for label, colour in lines if label.startswith("sd")}
    cuba = {colour for label, colour in lines if label.startswith("cuba")}
    assert len(sd) == 1 and len(cuba) == 1 and sd != cuba
    assert len(lines) == 6  # 3 curves x (reward, goal)
