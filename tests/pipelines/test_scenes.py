"""The scenes figure of the README (``docs/scenes.png``)."""

from sinrl.pipelines.scenes import PANELS, scenes_figure


def test_the_scenes_figure_draws_every_panel(tmp_path):
    path = scenes_figure(tmp_path / "scenes.png")
    assert path.stat().st_size > 50_000
    from PIL import Image

    width, height = Image.open(path).size
    assert width > height * len(PANELS) / 2  # the panels side by side
