import json
import shutil

import pytest

from sinrl.eval.aggregate import aggregate
from sinrl.eval.paper import PAPER_SCENARIOS as SCENARIOS
from sinrl.eval.suite import GENERALIZATION, REAL, WALLS, get_suite
from sinrl.pipelines.report import cached_evaluation, find_runs, named_run, report
from sinrl.sim import SimConfig
from sinrl.train import resolve_config, train_run
from sinrl.viz.tables import latex, markdown


def metrics(goal, pv, dr_mean, dr_std, episodes=100):
    return {"goal_rate": goal, "collision_rate": 100 - goal, "timeout_rate": 0.0, "pv": pv,
            "dr_mean": dr_mean, "dr_std": dr_std, "episodes": episodes}


def test_aggregate_over_seeds_on_synthetic_metrics():
    results = [{"algo": "sd", "train_scenario": "circle_crossing", "eval_scenario": "random",
                "seed": s, "metrics": m}
               for s, m in enumerate([metrics(90, 10, 1.0, 0.0), metrics(100, 30, 1.2, 0.0)])]
    (row,) = aggregate(results)
    assert row["seeds"] == 2 and row["episodes"] == 200
    assert row["goal_mean"] == 95 and row["goal_std"] == 5
    assert row["collision_mean"] == 5 and row["pv_mean"] == 20 and row["pv_std"] == 10
    # DR pooled over all episodes: half at 1.0, half at 1.2 -> mean 1.1, std 0.1
    assert row["dr_mean"] == pytest.approx(1.1) and row["dr_std"] == pytest.approx(0.1)
    md = markdown([row])
    assert "95.00 ± 5.00" in md and "1.10 ± 0.10" in md and "circle crossing" in md
    tex = latex([row])
    assert r"95.00 $\pm$ 5.00" in tex and tex.startswith(r"\begin{tabular}")


def test_report_on_a_tiny_grid_writes_every_file(tmp_path):
    small = {"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4},
             "imitation": {"episodes": 2, "epochs": 1, "dagger_episodes": 2, "dagger_epochs": 1}}
    for algo, seeds in (("spiking-ppo-sd", (0, 1)), ("si-ppo", (0,))):
        for seed in seeds:
            config = resolve_config(algo, "circle_crossing", seed, 128, None, "orca", small)
            train_run(config, tmp_path / "runs" / algo / f"seed_{seed}", progress=False)
    assert len(find_runs(tmp_path / "runs")) == 3
    broken = tmp_path / "runs" / "broken"
    broken.mkdir()
    (broken / "policy.json").write_text("{not json")
    (broken / "model.safetensors").write_bytes(b"x")
    skipped = []
    assert len(find_runs(tmp_path / "runs", skipped)) == 3
    assert skipped[0][0] == broken and "not valid JSON" in skipped[0][1]
    out = tmp_path / "report"
    path = report(tmp_path / "runs", out, episodes=3, energy_episodes=2, progress=False)
    for name in ("report.md", "results.csv", "results.md", "results.tex",
                 "training_rewards.png", "energy.json",
                 "energy_spiking-ppo-sd_circle_crossing.png", "energy_si-ppo_circle_crossing.png",
                 "robustness.csv", "robustness.md", "density.csv",
                 "density.png", "claims.json", "generalization.csv", "generalization.md",
                 "efficiency.png"):
        assert (out / name).exists(), name
    rows = (out / "results.csv").read_text().splitlines()
    n = len(SCENARIOS)  # the cross-validation runs on the paper's scenarios
    assert len(rows) == 1 + 5 * n  # (2 approaches + orca, sfm, goal-seeker) x scenarios
    assert sum(r.startswith("none (model-based),orca,") for r in rows) == n
    assert sum(r.startswith("none (model-based),goal-seeker,") for r in rows) == n
    robust = (out / "robustness.csv").read_text().splitlines()
    assert len(robust) == 1 + 5 * 3 * n  # approaches x presets x scenarios
    assert {r.split(",")[3] for r in robust[1:]} == {"courteous", "mixed", "invisible"}
    density = (out / "density.csv").read_text().splitlines()
    assert {r.split(",")[3] for r in density[1:]} == {"8", "12", "16", "20"}
    text = path.read_text()
    assert "awareness `mixed`" in text and "Density sweep" in text and "claims" in text
    assert f"`{broken}`" in text  # listed as skipped, the report still written
    energy = json.loads((out / "energy.json").read_text())
    assert set(energy["spiking-ppo-sd"]) == {"circle_crossing"}  # one training group
    sd = energy["spiking-ppo-sd"]["circle_crossing"]
    assert set(sd["scenarios"]) == set(SCENARIOS) and sd["seed"] in (0, 1)
    assert "Cross-validation" in text
    suite = (out / "generalization.csv").read_text().splitlines()
    assert len(suite) == 1 + 5 * len(GENERALIZATION)  # approaches x the suite's conditions
    assert "Generalization" in text and "alone, 180°" in text
    # a second report reuses the cached evaluations: per run 3 scenarios x 3 presets,
    # 3 more crowd sizes (the mixed cells and 8 agents are the cross-validation's) and the
    # suite's 7 conditions of its own (its unseen scenarios and 16 agents are cells above),
    # the 3 walled scenes and the 10 recorded-crowd conditions
    cached = list((tmp_path / "runs").rglob("eval_cache/*.json"))
    assert len(cached) == 3 * (19 + len(WALLS) + len(REAL))
    for name, title in (("walls", "## Walls"), ("real", "## Recorded crowds")):
        rows = (out / f"{name}.csv").read_text().splitlines()
        assert len(rows) == 1 + 5 * len(get_suite(name)) and title in text
    assert "models, `replay`, `replay_reactive`" in text  # the suite's human models named
    report(tmp_path / "runs", out, episodes=3, energy_episodes=2, progress=False)
    assert sorted((tmp_path / "runs").rglob("eval_cache/*.json")) == sorted(cached)
    # robustness_on: no run was trained on random, so only the references stay in the
    # robustness table, the density sweep and the suite; the cross-validation keeps all
    report(tmp_path / "runs", out, episodes=3, energy_episodes=2, progress=False,
           robustness_on=["random"])
    assert len((out / "results.csv").read_text().splitlines()) == 1 + 5 * n
    for name in ("robustness.csv", "density.csv", "generalization.csv"):
        algos = {r.split(",")[1] for r in (out / name).read_text().splitlines()[1:]}
        assert algos == {"orca", "sfm", "goal-seeker"}, name
    assert "the runs trained on random and the references" in (out / "report.md").read_text()
    meta = json.loads((out / "report.json").read_text())  # the README takes the phrase from here
    assert meta["detailed"] == "the runs trained on random and the references"


def test_report_without_runs(tmp_path):
    with pytest.raises(FileNotFoundError, match="no readable trained runs"):
        report(tmp_path, tmp_path / "out")


def test_report_names_an_unknown_robustness_group_and_the_valid_ones(tmp_path):
    with pytest.raises(ValueError, match=r"unknown training scenario.*'hallway'.*circle_crossing"):
        report(tmp_path, tmp_path / "out", robustness_on=["hallway"])
    assert not (tmp_path / "out").exists()


def test_find_runs_survives_a_link_loop_and_counts_a_linked_run_once(tmp_path):
    import shutil
    from pathlib import Path

    saved = Path(__file__).resolve().parents[2] / "docs" / "results" / "spiking-ppo-sd"
    root = tmp_path / "runs"
    shutil.copytree(saved, root / "a" / "run")
    (root / "a" / "up").symlink_to("..", target_is_directory=True)  # a cycle
    (root / "b").mkdir()
    (root / "b" / "same_run").symlink_to(root / "a" / "run", target_is_directory=True)
    runs = find_runs(root)
    assert len(runs) == 1


def test_the_best_seed_of_each_training_group_is_scored_on_its_own_scenario():
    from pathlib import Path

    from sinrl.pipelines.report import Run, best_of_groups

    runs = [Run(Path(f"{train}/{seed}"), "sd", train, seed, str(seed))
            for train in ("circle_crossing", "random") for seed in (0, 1, 2)]
    goal = {("circle_crossing", 0): 90, ("circle_crossing", 1): 99, ("circle_crossing", 2): 95,
            ("random", 0): 80, ("random", 1): 70, ("random", 2): 80}
    per_run = [{"path": str(r.path), "eval_scenario": ev, "metrics": {
        "goal_rate": goal[(r.train_scenario, r.seed)] if ev == r.train_scenario else 100 - r.seed,
        "collision_rate": 5.0 if r.seed == 0 else 1.0}}
        for r in runs for ev in ("circle_crossing", "random")]
    best = best_of_groups(runs, per_run)
    assert best[("sd", "circle_crossing")].seed == 1
    assert best[("sd", "random")].seed == 2  # a tie on goal: fewer collisions


def test_the_numbers_do_not_depend_on_the_evaluation_processes(tmp_path):
    small = {"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4},
             "imitation": {"episodes": 2, "epochs": 1, "dagger_episodes": 2, "dagger_epochs": 1}}
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 128, None, "orca", small)
    train_run(config, tmp_path / "runs" / "sd", progress=False)
    tables = []
    for jobs in (2, 1):
        for cache in tmp_path.rglob("eval_cache"):  # evaluate again, not from the cache
            shutil.rmtree(cache)
        out = tmp_path / f"report_{jobs}"
        report(tmp_path / "runs", out, episodes=2, energy_episodes=1, progress=False,
               baselines=["goal-seeker"], robustness=False, jobs=jobs)
        tables.append((out / "runs.json").read_text())
    assert tables[0] == tables[1]
    # a copy of the references' cells kept elsewhere is read where the new report lacks them
    kept = tmp_path / "kept"
    shutil.copytree(tmp_path / "report_1" / "eval_cache", kept)
    for cell in (kept / "goal-seeker").glob("*.json"):
        cell.write_text(json.dumps({**json.loads(cell.read_text()), "goal_rate": 123.0}))
    report(tmp_path / "runs", tmp_path / "again", episodes=2, energy_episodes=1,
           progress=False, baselines=["goal-seeker"], robustness=False, reference_cache=kept)
    rows = json.loads((tmp_path / "again" / "runs.json").read_text())
    assert {r["goal_rate"] for r in rows if r["algo"] == "goal-seeker"} == {123.0}
    with pytest.raises(FileNotFoundError, match="reference cache"):
        report(tmp_path / "runs", tmp_path / "never", reference_cache=tmp_path / "none")
    with pytest.raises(ValueError, match="jobs must be a positive integer"):
        report(tmp_path / "runs", tmp_path / "never", jobs=0)
    assert not (tmp_path / "never").exists()


def test_a_cached_cell_without_a_required_metric_is_evaluated_again(tmp_path):
    sim = SimConfig(scenario="circle_crossing", n_agents=3)
    run = named_run("goal-seeker")
    first = cached_evaluation(run, sim, 2, 0, tmp_path)
    (path,) = (tmp_path / "goal-seeker").glob("*.json")
    old = {k: v for k, v in first.items() if k != "path_length_success"}
    path.write_text(json.dumps(old))  # a cell from before the metric existed
    assert "path_length_success" not in cached_evaluation(run, sim, 2, 0, tmp_path)
    again = cached_evaluation(run, sim, 2, 0, tmp_path, required=("path_length_success",))
    assert again["goal_rate"] == first["goal_rate"]
    assert "path_length_success" in json.loads(path.read_text())
