"""The scenes figure of the README (``docs/scenes.png``)."""

from sinrl.pipelines.scenes import PANELS, scenes_figure


def test_the_scenes_figure_draws_every_panel(tmp_path):
    path = scenes_figure(tmp_path / "scenes.png")
    assert path.stat().st_size > 50_000
    from PIL import Image

    width, height = Image.open(path).size
    assert width > height * len(PANELS) / 2  # the panels side by side


def test_the_comparison_figure_shows_where_the_reference_finishes_and_another_fails(
        tmp_path, monkeypatch):
    import sinrl.pipelines.scenes as scenes
    from sinrl.sim import SimConfig

    drawn = {}
    monkeypatch.setattr(scenes, "plot_episodes",
                        lambda panels, path, suptitle: drawn.update(panels=panels, title=suptitle))
    scenes.comparison_figure(tmp_path / "f.png", {"seeker": "goal-seeker", "sfm": "sfm"},
                             SimConfig(scenario="circle_crossing"), seed=0, episodes=8)
    _, orca = scenes.evaluate(scenes.load_policy("orca"), SimConfig(scenario="circle_crossing"),
                              8, 0, n_envs=8)
    others = [scenes.evaluate(scenes.load_policy(m), SimConfig(scenario="circle_crossing"), 8,
                              0, n_envs=8)[1] for m in ("goal-seeker", "sfm")]
    first = next(k for k in range(8) if orca.outcome[k] == "goal"
                 and any(ep.outcome[k] != "goal" for ep in others))
    assert [p[2] for p in drawn["panels"]] == [first, first]
    assert drawn["panels"][0][0].startswith("seeker: ") and f"episode {first}" in drawn["title"]
