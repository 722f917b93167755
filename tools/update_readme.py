"""Regenerate the generated sections of the README and the docs from files the code wrote
(:data:`TARGETS` says which section lives in which file).

Each section lives between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->``; its content is
made here from a result file, never typed in:

* ``bench_sim``: the table of ``benchmarks/results/bench_sim.json`` (``make bench``).
* ``bench_snn``: the table of ``benchmarks/results/bench_snn.json`` (``make bench``).
* ``bench_train``, ``bench_train_2threads``, ``bench_update``, ``bench_floor``:
  ``benchmarks/results/bench_train.json``, ``bench_train_2threads.json``, ``bench_update.json``
  and ``bench_floor.json`` (``make bench``).
* ``bench_baselines``: ``benchmarks/results/bench_baselines.json`` (``make bench``).
* ``report_results``: ``runs/grid_report`` (``bash tools/readme_runs.sh``: the grid under
  ``runs/grid`` and ``sinrl report``) next to the paper's numbers; each approach's best seed
  is kept under ``docs/results/``.
* ``demo``: ``runs/demo/results.md`` and its figures (``make demo``), copied to ``docs/``.
* ``navigation``: ``docs/experiments/navigation`` (``tools/experiment_table.py``), in
  ``docs/training.md``; in the README, its residual runs only (:data:`README_NAVIGATION`).
* ``headline``: the README's table of the paper-reward grid's circle-crossing seeds
  (``docs/grid``, ``tools/grid_table.headline``) beside the paper's numbers.
* ``bench_versions``, ``bench_contention`` (in ``docs/threads.md``):
  ``benchmarks/results/bench_versions.json`` and ``bench_contention.json`` (``make bench``).
* ``grid``: ``docs/grid`` (``tools/grid_table.py``), in ``docs/results.md`` and in
  ``docs/generalization.md``.
* ``consumers``: ``docs/consumers.txt`` (``bash tools/check_consumers.sh``), in
  ``docs/deploy.md``.
* ``calibration``: ``docs/awareness_calibration.json`` (``tools/calibrate_awareness.py``),
  in ``docs/awareness.md``.

    python tools/update_readme.py
"""

from __future__ import annotations

import json
import re
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def bench_sim() -> str | None:
    path = ROOT / "benchmarks/results/bench_sim.json"
    if not path.exists():
        return None
    r = json.loads(path.read_text())
    loop = r["pyrvo_loop_env_steps_per_s"]
    rows = ["| n_envs | SINRL VecEnv env-steps/s | pyrvo loop env-steps/s | ratio |",
            "|---:|---:|---:|---:|"]
    for n, v in r["sinrl_env_steps_per_s"].items():
        rows.append(f"| {n} | {v:,.0f} | {loop:,.0f} | {v / loop:.1f}x |")
    machine = r.get("machine", "")
    return "\n".join(rows) + (f"\n\nMeasured on {machine}." if machine else "")


def bench_snn() -> str | None:
    path = ROOT / "benchmarks/results/bench_snn.json"
    if not path.exists():
        return None
    r = json.loads(path.read_text())
    rows = ["| network | inference b=1 (ms) | inference b=16 (ms) | fwd+bwd b=256 (ms) |",
            "|---|---:|---:|---:|"]
    labels = {"sd": "SFE+SAN, sigma-delta", "cuba": "SFE+SAN, CUBA",
              "mlp": "ReLU MLP per bin (same widths)"}
    for key, label in labels.items():
        v = r[key]
        rows.append(f"| {label} | {v['infer_b1_ms']:.2f} | {v['infer_b16_ms']:.2f} | "
                    f"{v['fwd_bwd_b256_ms']:.2f} |")
        if "lean_infer_b1_ms" in v:
            rows.append(f"| {label}, lean inference (rollouts, evaluation) | "
                        f"{v['lean_infer_b1_ms']:.2f} | {v['lean_infer_b16_ms']:.2f} | — |")
        if "fused_fwd_bwd_b256_ms" in v:
            rows.append(f"| {label}, fused path (PPO update) | — | — | "
                        f"{v['fused_fwd_bwd_b256_ms']:.2f} |")
    return "\n".join(rows) + (f"\n\nSD forward+backward / MLP = {r['sd_fwd_bwd_over_mlp']}x "
                              f"(CUBA {r['cuba_fwd_bwd_over_mlp']}x), torch threads = "
                              f"{r['threads']}.")


def _recipe(run: Path) -> tuple[str, str]:
    """A run's training as ``(steps, the rest with {} for the steps)``: imitation episodes and
    RL env-steps."""
    spec = json.loads((run / "policy.json").read_text())
    steps = f"{spec['timesteps']:.0e}".replace("e+0", "e") + " steps"
    config = json.loads((run / "config.json").read_text()) if (run / "config.json").exists() \
        else {}
    il = spec.get("sarl_train", {}).get("il_episodes") or config.get("imitation", {}).get(
        "episodes")
    text = f"imitation of {il:,} ORCA episodes + {{}}" if il else "{}"
    varied = config.get("sim", {}).get("variation", {}).get("share", 0) > 0
    return steps, text + (" on the training distribution of docs/generalization.md" if varied
                          else " on the plain scenario")


def _budgets(runs: list[dict], scenarios: list[str]) -> str:
    """The budgets of one approach's runs, naming the training scenarios only where the steps
    or the recipe differ (``runs``: rows of the report's ``runs.json`` with a ``path``)."""
    where: dict[str, dict[str, list[str]]] = {}  # recipe -> steps -> training scenarios
    for sc in scenarios:
        for steps, text in dict.fromkeys(_recipe(Path(r["path"])) for r in runs
                                         if r["train_scenario"] == sc):
            where.setdefault(text, {}).setdefault(steps, []).append(sc.replace("_", " "))
    named = len(where) > 1 or any(len(by_steps) > 1 for by_steps in where.values())
    return "; ".join(text.format(" / ".join(
        f"{steps} ({', '.join(scs)})" if named else steps for steps, scs in by_steps.items()))
        for text, by_steps in where.items())


def keep_best(runs: list[dict]) -> dict[str, dict]:
    """Copy, per approach, the seed trained on circle_crossing with the highest goal rate on
    circle_crossing (fewest collisions on ties) to ``docs/results/<algo>/`` (loadable with
    ``sinrl.load_policy``); returns the chosen rows."""
    chosen: dict[str, dict] = {}
    for r in runs:
        if "path" not in r or r["train_scenario"] != "circle_crossing" or (
                r["eval_scenario"] != "circle_crossing"):
            continue
        best = chosen.get(r["algo"])
        if best is None or (r["goal_rate"], -r["collision_rate"]) > (
                best["goal_rate"], -best["collision_rate"]):
            chosen[r["algo"]] = r
    for algo, r in chosen.items():
        run, keep = Path(r["path"]), ROOT / "docs/results" / algo
        if run.resolve() == keep.resolve():  # a kept model linked into the grid: as it is
            continue
        if not (run / "policy.json").exists():  # the report's run is gone: keep what is kept
            print(f"keep_best: {run} has no policy.json; docs/results/{algo} left as it is")
            continue
        if keep.exists():
            shutil.rmtree(keep)
        keep.mkdir(parents=True)
        for name in ("policy.json", "model.safetensors", "config.json", "training_curve.csv",
                     "imitation.csv", "validation.csv"):
            if (run / name).exists():
                shutil.copy(run / name, keep / name)
        (keep / "metrics.json").write_text(json.dumps(r, indent=1))
        write_reference(keep)
    return chosen


def write_reference(model: Path, episodes: int = 8, seed: int = 0) -> None:
    """``reference.json`` beside a kept model: its headline metrics on every scenario
    (``mixed`` humans), which ``tests/test_saved_models.py`` checks it still reaches."""
    from sinrl import load_policy
    from sinrl.eval.evaluate import evaluate
    from sinrl.eval.paper import PAPER_SCENARIOS as SCENARIOS
    from sinrl.sim import SimConfig

    policy = load_policy(model)
    cells = {}
    for scenario in SCENARIOS:
        metrics, _ = evaluate(policy, SimConfig(scenario=scenario, awareness="mixed"),
                              episodes, seed)
        cells[scenario] = {k: metrics[k] for k in REFERENCE_KEYS}
    (model / "reference.json").write_text(json.dumps(
        {"episodes": episodes, "seed": seed, "awareness": "mixed",
         "sha256": policy.spec["sha256"], "metrics": cells}, indent=1))


REFERENCE_KEYS = ("goal_rate", "collision_rate", "timeout_rate", "pv", "dr_mean")



def bench_train_mode(name: str, key: str | None, table: str) -> Callable[[], str | None]:
    """A section of one ``bench_train.py`` run: ``benchmarks/results/<name>.json`` (its
    ``key``, or all of it) rendered by the script's function ``table``."""
    def section() -> str | None:
        path = ROOT / f"benchmarks/results/{name}.json"
        if not path.exists():
            return None
        sys.path.insert(0, str(ROOT / "benchmarks"))
        import bench_train

        result = json.loads(path.read_text())
        return getattr(bench_train, table)(result if key is None else result[key])
    return section


#: the training speeds, on one thread and on two
bench_train = bench_train_mode("bench_train", None, "train_markdown")
bench_train_2threads = bench_train_mode("bench_train_2threads", None, "train_markdown")


#: ``--update``: the SD update at each precision and thread count
bench_update = bench_train_mode("bench_update", "update_s", "update_markdown")
#: ``--floor``: SD's update beside its products alone and the MLP's
bench_floor = bench_train_mode("bench_floor", "floor_ms", "floor_markdown")


def bench_versions() -> str | None:
    path = ROOT / "benchmarks/results/bench_versions.json"
    if not path.exists():
        return None
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_versions import markdown

    return markdown(json.loads(path.read_text()))


def bench_contention() -> str | None:
    path = ROOT / "benchmarks/results/bench_contention.json"
    if not path.exists():
        return None
    result = json.loads(path.read_text())
    rows = ["| case | training | threads | env-steps/s | fraction of alone |",
            "|---|---:|---:|---:|---:|"]
    for case, runs in result["contention"].items():
        for k, r in enumerate(runs):
            rows.append(f"| {case} | {k + 1} | {r['threads']} | {r['env_steps_per_s']:,.0f} | "
                        f"{100 * r['fraction_of_alone']:.0f} % |")
    return "\n".join(rows)


def bench_baselines() -> str | None:
    path = ROOT / "benchmarks/results/bench_baselines.json"
    if not path.exists():
        return None
    r = json.loads(path.read_text())["env_steps_per_s"]
    sizes = list(next(iter(r.values())))
    rows = ["| policy | " + " | ".join(f"{n} envs" for n in sizes) + " |",
            "|---|" + "---:|" * len(sizes)]
    for name, by_n in r.items():
        rows.append(f"| {name} | " + " | ".join(f"{by_n[n]:,.0f}" for n in sizes) + " |")
    return "\n".join(rows) + "\n\nEnv-steps/s in the batched env (`circle_crossing`)."


def report_results() -> str | None:
    """``sinrl report runs/grid --out runs/grid_report`` (``tools/readme_runs.sh``): the
    cross-validation beside the references, robustness, density, the paper's claims and the
    behaviour figure, then the paper's own table."""
    root = ROOT / "runs/grid_report"
    if not (root / "report.json").exists():  # written last: a report stopped part-way is skipped
        return None
    from sinrl.eval.paper import PAPER_SCENARIOS as SCENARIOS

    figures = {}
    energy = {f"energy_spiking-ppo-sd_{sc}.png": sc.replace("_", " ") for sc in SCENARIOS}
    for name in ("training_rewards.png", "density.png", "behaviour.png", "efficiency.png",
                 *energy):
        if (root / name).exists():
            shutil.copy(root / name, ROOT / f"docs/report_{name}")
            figures[name] = f"docs/report_{name}"
    for name in ("results.md", "robustness.md", "report.md", "claims.json",
                 "generalization.md"):
        if (root / name).exists():
            shutil.copy(root / name, ROOT / f"docs/report_{name}")
    meta = json.loads((root / "report.json").read_text())
    runs = json.loads((root / "runs.json").read_text())
    chosen = keep_best(runs)
    budgets = {}
    for algo in dict.fromkeys(r["algo"] for r in runs if "path" in r):
        trained = [r for r in runs if "path" in r and r["algo"] == algo]
        seeds = "/".join(str(len({r["seed"] for r in trained if r["train_scenario"] == sc}))
                         for sc in SCENARIOS)
        budgets[algo] = f"{algo}: {seeds} seeds, " + _budgets(trained, SCENARIOS)
    from sinrl.eval.claims import claims_markdown

    claims = json.loads((root / "claims.json").read_text())
    trained = [sc for sc in SCENARIOS if any(r.get("path") and r["train_scenario"] == sc
                                             for r in runs)]
    out = [f"Humans: {meta['humans']}. Trained on "
           f"{', '.join(t.replace('_', ' ') for t in trained)}; the seeds per training "
           f"scenario ({' / '.join(sc.replace('_', ' ') for sc in SCENARIOS)}) and the budget: "
           f"{'; '.join(budgets.values())}; {meta['episodes']} evaluation episodes per seed "
           "and scenario (evaluation seed "
           f"{meta['seed']}); mean ± std over seeds. The paper trained 6e6 / 6e6 / 1e7 steps "
           "(10 seeds, SARL 5); our budget and why: docs/training.md. The blind goal-seeker is "
           "the reference of a saturated benchmark. LaTeX of this table in the paper's layout: "
           "`results.tex` of `sinrl report`.", "", (root / "results.md").read_text().strip(),
           ""]
    detailed = meta.get("detailed", "every run and the references")  # written by sinrl report
    if (root / "robustness.md").exists():
        out += [f"Robustness: {detailed} under each awareness preset (Goal / Col. / TO "
                "(%) / PV, means over seeds):", "", (root / "robustness.md").read_text().strip(),
                ""]
    if "density.png" in figures:
        out += [f"Density sweep ({detailed}; circle crossing, the arena grows from 8 to 20 "
                f"agents, `mixed`): ![goal rate vs crowd size]({figures['density.png']})", ""]
    if (root / "generalization.md").exists():
        out += ["Generalization (`sinrl eval --suite generalization`, docs/generalization.md): "
                f"conditions no training scenario shows, {detailed}, Goal / Col. / TO (%), the "
                "goal's std over seeds:", "", (root / "generalization.md").read_text().strip(), ""]
    for title in ("Walls", "Recorded crowds"):  # the suites' sections of report.md, whole
        body = report_section((root / "report.md").read_text(), title)
        if body:
            out += [f"{title}. {body}", ""]
    if "efficiency.png" in figures:
        out += ["Success against path efficiency (goal rate against the distance ratio and "
                f"the time to goal): ![success vs efficiency]({figures['efficiency.png']})", ""]
    out += ["The paper's claims, checked on these numbers (`claims.json`):", "",
            claims_markdown(claims), ""]
    if "behaviour.png" in figures:
        out += [f"Behaviour: {meta['behaviour']}", "",
                f"![behaviour]({figures['behaviour.png']})", ""]
    if "training_rewards.png" in figures:
        out += ["Training reward and goal rate over steps, mean and band (±1 std) over seeds, "
                "one panel per training scenario:", "",
                f"![training rewards]({figures['training_rewards.png']})", ""]
    kept = [name for name in energy if name in figures]
    if kept:
        out += ["Energy per inference of the best Spiking-PPO-SD seed of each training group "
                "(by goal rate on its training scenario), on every evaluation scenario:", "",
                *[f"![energy, trained on {energy[name]}]({figures[name]})" for name in kept],
                ""]
    out += ["`docs/results/<approach>/` keeps each approach's best seed (by goal rate on circle "
            "crossing): " + ", ".join(f"{a} seed {r['seed']}" for a, r in sorted(
                chosen.items())) + " (`sinrl.load_policy(\"docs/results/spiking-ppo-sd\")`).",
            ""]
    return "\n".join([*out, paper_table()])


def report_section(markdown: str, title: str) -> str | None:
    """The text of ``## title`` in a report's Markdown, up to the next section."""
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", markdown, re.S | re.M)
    return match.group(1).strip() if match else None


def paper_table() -> str:
    """The paper's own evaluation table, every training group (``paper_results.json``)."""
    paper = json.loads((ROOT / "src/sinrl/eval/paper_results.json").read_text())
    evals = ("circle_interaction", "circle_crossing", "random")
    head = ["training scenario", "approach", *(
        f"{ev.replace('_', ' ')}: Goal / Col. / TO / PV / DR" for ev in evals)]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for train in evals:
        for algo, cells in paper.get(train, {}).items():
            row = [train.replace("_", " "), algo]
            for ev in evals:
                g, c, t, pv, dr, sd = cells[ev]
                row.append(f"{g:.2f} / {c:.2f} / {t:.2f} / {pv} / {dr:.2f} ± {sd:.2f}")
            rows.append("| " + " | ".join(row) + " |")
    return "\n".join(["The paper (Table \"Evaluation results\", 10 seeds, SARL 5, its own "
                      "humans):", "", *rows])


def bench_learn() -> str | None:
    """One table of ``bench_learn_fast.json`` (Spiking-PPO-SD's default settings, its
    confirmation seeds) and ``bench_learn.json`` (the grid: the paper's settings)."""
    paths = [ROOT / f"benchmarks/results/{name}.json" for name in ("bench_learn_fast",
                                                                   "bench_learn")]
    results = [json.loads(p.read_text()) for p in paths if p.exists()]
    if not results:
        return None
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_learn import markdown

    return markdown({**results[0], "runs": [r for res in results for r in res["runs"]]})


def demo() -> str | None:
    results = ROOT / "runs/demo/results.md"
    if not results.exists():
        return None
    for name in ("trajectory.png", "energy.png"):
        shutil.copy(ROOT / "runs/demo" / name, ROOT / f"docs/demo_{name}")
    text = results.read_text().replace("](trajectory.png)", "](docs/demo_trajectory.png)")
    text = text.replace("](energy.png)", "](docs/demo_energy.png)")
    lines = text.splitlines()
    return "\n".join(lines[2:] if lines and lines[0].startswith("# ") else lines).strip()


def calibration() -> str | None:
    path = ROOT / "docs/awareness_calibration.json"
    if not path.exists():
        return None
    from calibrate_awareness import markdown

    data = json.loads(path.read_text())
    return (markdown(data["rows"]) + f"\n\nEach cell: Goal / Col. / TO (%) / PV over "
            f"{data['episodes']} episodes (seed {data['seed']}), ORCA humans, default crowds.")


def grid() -> str | None:
    """The current grid's per-seed table (``tools/grid_table.py docs/grid``): circle crossing
    under ``mixed`` and ``invisible`` and the generalization suite, each kept seed."""
    folder = ROOT / "docs/grid"
    if not any(folder.glob("*/*/seed_*/eval/suite.json")):
        return None
    from grid_table import table

    return "\n".join(table(folder)).strip()


def replace(text: str, name: str, body: str) -> str:
    pattern = re.compile(rf"(<!-- {name}:start -->).*?(<!-- {name}:end -->)", re.S)
    return pattern.sub(lambda m: f"{m.group(1)}\n{body}\n{m.group(2)}", text)


def headline() -> str | None:
    """The README's headline: the paper-reward grid's circle-crossing seeds beside the
    paper's numbers and the references (``tools/grid_table.py``)."""
    folder = ROOT / "docs/grid"
    if not any(folder.glob("*/circle_crossing/seed_*/eval/suite.json")):
        return None
    from grid_table import headline as make

    paper = json.loads((ROOT / "src/sinrl/eval/paper_results.json").read_text())
    return "\n".join(make(folder, paper)).strip()


def navigation() -> str | None:
    """The navigation study's table (``tools/experiment_table.py``) of the runs kept in
    ``docs/experiments/navigation``."""
    folder = ROOT / "docs/experiments/navigation"
    if not folder.is_dir():
        return None
    from experiment_table import table

    return "\n".join(table(folder)).strip()


def consumers() -> str | None:
    """The consumers' agreement lines of ``docs/consumers.txt`` (``bash
    tools/check_consumers.sh`` writes it), as a list under the line that says how they ran."""
    path = ROOT / "docs/consumers.txt"
    if not path.exists():
        return None
    head, *lines = path.read_text().splitlines()
    return "\n".join([f"`{head.removeprefix('# ')}`:", "",
                      *(f"* {line}" for line in lines if line.strip())])


#: the runs of the navigation study the README shows (docs/training.md, "Residual on the ORCA
#: robot"): the chosen residual, every seed, of Spiking-PPO-SD, Spiking-PPO-CUBA and SI-PPO
README_NAVIGATION = ("sd_res_safe_c6", "cuba_res_safe_c6", "sippo_res_safe_c6")


def navigation_headline() -> str | None:
    """The README's navigation table: the residual runs of ``docs/experiments/navigation``
    beside the ORCA robot, the goal-seeker and the paper-reward SD."""
    folder = ROOT / "docs/experiments/navigation"
    if not any(any(folder.glob(f"{p}*/seed_*/eval")) for p in README_NAVIGATION):
        return None
    from experiment_table import table

    return "\n".join(table(folder, README_NAVIGATION)).strip()


def fast_confirm(name: str) -> Callable[[], str | None]:
    """docs/training.md's confirmation of one study's settings on fresh seeds (the runs of
    ``docs/experiments/fast/confirm_<name>``)."""
    def section() -> str | None:
        folder = ROOT / f"docs/experiments/fast/confirm_{name}"
        if not folder.is_dir():
            return None
        from experiment_table import confirm_table

        return "\n".join(confirm_table(folder)).strip()
    return section


def fast_variants() -> str | None:
    """The variants of trial 20's settings tried since (``confirm_trial_20_<variant>``, the
    settings in ``trial_20_<variant>.json``), a table each."""
    folders = sorted((ROOT / "docs/experiments/fast").glob("confirm_trial_20_*"))
    if not folders:
        return None
    from experiment_table import confirm_table

    out = []
    for folder in folders:
        variant = folder.name.removeprefix("confirm_")
        table = confirm_table(folder)
        out += [f"`{variant}.json`:", "", *table[2:], ""]  # the caption is the one above
    return "\n".join(out).strip()


def in_docs(body: str | None) -> str | None:
    """A section made for the README, with its links made relative to ``docs/``."""
    return None if body is None else body.replace("](docs/", "](").replace("(docs/", "(")


#: file -> section name -> maker: where each generated section lives
TARGETS = {
    "README.md": {"demo": demo, "headline": headline, "navigation": navigation_headline},
    "docs/results.md": {"grid": grid, "report_results": lambda: in_docs(report_results())},
    "docs/benchmarks.md": {"bench_sim": bench_sim, "bench_snn": bench_snn,
                           "bench_train": bench_train, "bench_train_2threads": bench_train_2threads,
                           "bench_update": bench_update,
                           "bench_floor": bench_floor,
                           "bench_baselines": bench_baselines,
                           "bench_learn": bench_learn},
    "docs/generalization.md": {"grid": grid},
    "docs/training.md": {"navigation": navigation, "fast_confirm": fast_confirm("trial_20"),
                         "fast_confirm_seeds2": fast_confirm("seeds2_trial_7"),
                         "fast_confirm_default": fast_confirm("default"),
                         "fast_variants": fast_variants},
    "docs/deploy.md": {"consumers": consumers},
    "docs/awareness.md": {"calibration": calibration},
    "docs/threads.md": {"bench_versions": bench_versions,
                        "bench_contention": bench_contention},
}


def main() -> None:
    for name, makers in TARGETS.items():
        path = ROOT / name
        text = path.read_text()
        for section, make in makers.items():
            body = make()
            if body is not None:
                text = replace(text, section, body)
        path.write_text(text)
    if (ROOT / "docs/grid").is_dir():  # every kept run, from its own files
        from list_runs import main as list_runs

        list_runs([str(ROOT / "docs/grid"), "--out", str(ROOT / "docs/grid_runs.csv")])


if __name__ == "__main__":
    main()
