"""The paper's claims on synthetic report rows."""

from sinrl.eval.claims import (
    TRAINED_ON,
    check_claims,
    claims_markdown,
    lowest_pv,
    sd_generalizes,
)
from sinrl.eval.paper import PAPER_SCENARIOS as SCENARIOS


def row(algo, ev, goal, pv, train="circle_crossing", **extra):
    return {"algo": algo, "train_scenario": train, "eval_scenario": ev, "goal_mean": goal,
            "pv_mean": pv, **extra}


def test_generalization_compares_the_unseen_scenarios_only():
    rows = [row("spiking-ppo-sd", sc, 10 if sc == TRAINED_ON else 85, 10) for sc in SCENARIOS]
    rows += [row(a, sc, 70, 10) for a in ("si-ppo", "sarl") for sc in SCENARIOS]
    claim = sd_generalizes(rows)  # the training scenario's 10 % does not count
    assert claim["holds"] is True and "spiking-ppo-sd 85.0 %" in claim["ours"]
    for r in rows[:len(SCENARIOS)]:
        if r["eval_scenario"] != TRAINED_ON:
            r["goal_mean"] = 60  # below the baselines' 70
    assert sd_generalizes(rows)["holds"] is False


def test_lowest_pv_needs_every_scenario():
    rows = [row("si-ppo", sc, 90, 20) for sc in SCENARIOS]
    rows += [row("orca", sc, 90, 30, train="none (model-based)") for sc in SCENARIOS]
    assert lowest_pv(rows)["holds"] is True
    rows[-1]["pv_mean"] = 5  # ORCA lower on random
    assert lowest_pv(rows)["holds"] is False


def test_missing_policies_are_not_measured():
    claims = check_claims([], [])
    assert all(c["holds"] is None for c in claims) and len(claims) == 4
    assert "not measured" in claims_markdown(claims)


def test_each_training_group_is_checked_and_all_must_hold():
    rows = []
    for train, sd_unseen in (("circle_crossing", 85), ("random", 60)):
        rows += [row("spiking-ppo-sd", sc, 99 if sc == train else sd_unseen, 10, train)
                 for sc in SCENARIOS]
        rows += [row(a, sc, 70, 10, train) for a in ("si-ppo", "sarl") for sc in SCENARIOS]
    (claim,) = [c for c in check_claims(rows, []) if c["claim"].startswith(
        "Spiking-PPO-SD generalizes")]
    assert claim["groups"] == {"circle_crossing": True, "random": False}
    assert claim["holds"] is False
    assert "trained on random: goal on circle interaction and circle crossing" in claim["ours"]
    assert "(not when trained on random)" in claims_markdown([claim])
    assert sd_generalizes(rows, "circle_crossing")["holds"] is True


def test_a_group_without_the_policies_is_named_not_measured():
    rows = [row("spiking-ppo-sd", sc, 85, 10) for sc in SCENARIOS]
    rows += [row(a, sc, 70, 10) for a in ("si-ppo", "sarl") for sc in SCENARIOS]
    rows += [row("spiking-ppo-sd", sc, 85, 10, "random") for sc in SCENARIOS]  # no baselines
    claim = check_claims(rows, [])[1]
    assert claim["holds"] is True and claim["groups"]["random"] is None
    assert "(not measured for trained on random)" in claim["ours"]


def test_every_group_is_judged_passing_behind_on_circle_crossing():
    crossing = {"speed_near_humans": 0.7, "speed_away": 1.0, "pass_behind_rate": 60.0}
    head_on = {"speed_near_humans": 1.0, "speed_away": 0.9, "pass_behind_rate": 0.0}
    rows = [row("spiking-ppo-sd", sc, 90, 10, "circle_interaction",
                **(crossing if sc == TRAINED_ON else head_on)) for sc in SCENARIOS]
    claim = check_claims(rows, [])[3]
    assert claim["holds"] is True and "30 % slower" in claim["ours"]
    rows[[r["eval_scenario"] for r in rows].index(TRAINED_ON)].update(head_on)
    claim = check_claims(rows, [])[3]
    assert claim["holds"] is False and "11 % faster" in claim["ours"]


def test_one_label_rule_names_every_run():
    from sinrl.eval.paper import run_label
    assert run_label("spiking-ppo-sd", "circle_crossing") == "spiking-ppo-sd"
    assert run_label("spiking-ppo-sd", "random") == "spiking-ppo-sd (random)"
    assert run_label("orca", "none (model-based)") == "orca" == run_label("orca", "")
    assert run_label("si-ppo", "circle_interaction") == "si-ppo (circle interaction)"
