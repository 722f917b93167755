import pytest

from sinrl.envs import make_vec_env
from sinrl.eval import collect_episodes
from sinrl.policies import GoalSeekingPolicy
from sinrl.viz import plot_episode


def test_plot_episode_writes_png_and_pdf(tmp_path):
    ep = collect_episodes(make_vec_env("circle_interaction", 1, seed=0), GoalSeekingPolicy(), 1)
    for name in ("t.png", "t.pdf"):
        path = plot_episode(ep, 0, tmp_path / name)
        assert path.stat().st_size > 5000
    assert (tmp_path / "t.png").read_bytes()[:4] == b"\x89PNG"


def test_a_figure_without_suffix_says_the_file_it_wrote(tmp_path):
    from sinrl.viz.figures import pyplot, save_figure

    plt = pyplot()
    fig, _ = plt.subplots()
    written = save_figure(fig, tmp_path / "adir")
    assert written == tmp_path / "adir.png" and written.exists()
    fig, _ = plt.subplots()
    with pytest.raises(ValueError, match="is a folder"):
        save_figure(fig, tmp_path)
    fig, _ = plt.subplots()
    with pytest.raises(ValueError, match="cannot write a figure as '.xyz'"):
        save_figure(fig, tmp_path / "f.xyz")
