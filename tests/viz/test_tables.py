from sinrl.viz.tables import latex, markdown, suite_details_markdown


def row(train, algo, ev, seeds=3):
    cell = {f"{k}_{s}": 1.0 for k in ("goal", "collision", "timeout", "pv", "dr")
            for s in ("mean", "std")}
    return cell | {"train_scenario": train, "algo": algo, "eval_scenario": ev, "seeds": seeds,
                   "episodes": 10 * seeds}


def test_rows_follow_the_papers_groups_with_the_references_last():
    rows = [row(t, a, ev) for t, a in (("random", "sarl"), ("none (model-based)", "orca"),
                                       ("circle_crossing", "si-ppo"),
                                       ("circle_interaction", "spiking-ppo-sd"),
                                       ("circle_crossing", "sarl"))
            for ev in ("random", "circle_crossing")]
    body = markdown(rows).splitlines()[2:]
    assert [line.split(" | ")[:2] for line in body] == [
        ["| circle interaction", "spiking-ppo-sd"], ["| circle crossing", "sarl"],
        ["| circle crossing", "si-ppo"], ["| random", "sarl"],
        ["| none (model-based)", "orca"]]
    # evaluation columns in the paper's order too: circle crossing before random
    head = markdown(rows).splitlines()[0]
    assert head.index("circle crossing: Goal") < head.index("random: Goal")
    tex = latex(rows).splitlines()
    assert any(line.startswith(r"\multirow{1}{*}{\textbf{Circle Interaction}} & spiking-ppo-sd")
               for line in tex)
    assert any(line.startswith(r"\multirow{2}{*}{\textbf{Circle Crossing}} & sarl")
               for line in tex)


def test_the_latex_table_bolds_the_best_goal_of_each_group_and_scenario():
    rows = [row("random", "sarl", "random"), row("random", "si-ppo", "random")]
    rows[1]["goal_mean"] = 90.0
    tex = latex(rows)
    assert r"\textbf{90.00 $\pm$ 1.00}" in tex and r"\textbf{1.00" not in tex
    assert tex.count("\\hline\n\\hline") == 1  # the double rule above the group


def test_the_markdown_table_counts_each_rows_seeds():
    rows = [row("circle_crossing", "sarl", "circle_crossing", seeds=2),
            row("circle_crossing", "sarl", "random", seeds=2),
            row("circle_crossing", "si-ppo", "random", seeds=5)]
    lines = markdown(rows).splitlines()
    assert lines[0].startswith("| training scenario | approach | seeds |")
    assert lines[2].split(" | ")[2] == "2" and lines[3].split(" | ")[2] == "5"


def test_time_to_goal_and_path_length_stand_beside_the_distance_ratio():
    rows = [row("circle_crossing", "sarl", "circle_crossing") | {
                "time_to_goal_s": 13.26, "path_length_success": 8.41, "goal_left_share": 3.9},
            row("circle_crossing", "si-ppo", "circle_crossing") | {
                "time_to_goal_s": float("nan"), "path_length_success": float("nan"),
                "goal_left_share": float("nan")}]
    head, _, sarl, sippo = markdown(rows).splitlines()
    assert ("circle crossing: DR | circle crossing: time to goal (s) | circle crossing: path (m)"
            " | circle crossing: goal left (%)") in head
    assert sarl.endswith("| 13.3 | 8.4 | 3.9 |") and sippo.endswith("| – | – | – |")
    assert "time to goal" not in latex(rows)  # the paper's layout stays the paper's


def test_a_suite_detail_with_nothing_to_measure_shows_a_dash_not_nan():
    row = {"algo": "orca", "train_scenario": "none (model-based)", "condition": "alone_0",
           "goal_mean": 100.0, "collision_human_mean": 0.0, "collision_obstacle_mean": 0.0,
           "timeout_mean": 0.0, "pv_mean": 0.0, "dr_mean": 1.012, "time_to_goal_s": 10.7,
           "path_length_success": 7.8, "goal_left_share": float("nan")}
    table = suite_details_markdown([row], {"alone_0": "alone, 0°"})
    assert table.splitlines()[-1] == ("| orca | alone, 0° | 100.0 | 0.0 | 0.0 | 0.0 | 0 | 1.01 | "
                                      "10.7 | 7.8 | – |")
    assert "nan" not in table
