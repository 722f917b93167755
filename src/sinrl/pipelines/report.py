"""``sinrl report``: evaluate every trained run on every scenario and aggregate over seeds.

Runs are found by their ``policy.json`` under a folder. Every run and every untrained
reference policy (the ORCA and SFM robots, the blind goal-seeker) is evaluated

* on all three scenarios under one awareness preset (the cross-validation table);
* on all three scenarios under every preset of
  :data:`~sinrl.sim.awareness.ROBUSTNESS_PRESETS` (the robustness table);
* on ``circle_crossing`` with 8, 12, 16 and 20 agents (the density sweep; the arena grows
  with :func:`~sinrl.sim.scenarios.fitted_arena`).

Each cell is cached in ``<run>/eval_cache/`` (``<out>/eval_cache/<name>/`` for the reference
policies) by model hash, simulator settings, episodes and seed. Metrics are aggregated per
cell as mean ± std across seeds (DR: pooled over all episodes of all seeds, as the paper's
μ ± σ), and the tables, the training-reward figure, the density figure, the behaviour
figure, the energy figure, the paper's claims and a Markdown report are written.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import shutil
from collections import defaultdict
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from tqdm.auto import tqdm

from sinrl.eval.aggregate import aggregate
from sinrl.eval.claims import check_claims, claims_markdown
from sinrl.eval.evaluate import evaluate, evaluate_with_energy
from sinrl.eval.paper import MAIN_SCENARIO, PAPER_SCENARIOS, run_label
from sinrl.eval.suite import get_suite
from sinrl.files import make_folder, read_json, write_json, write_text
from sinrl.outputs import output_folder
from sinrl.pipelines.behaviour import behaviour_figure
from sinrl.sim import SCENARIOS, SimConfig
from sinrl.sim.awareness import ROBUSTNESS_PRESETS, resolve_awareness
from sinrl.sim.scenarios import fitted_arena
from sinrl.train import get_approach, load_policy, untrained
from sinrl.train.threads import set_threads
from sinrl.viz import plot_training_curves
from sinrl.viz.curves import plot_density, plot_efficiency
from sinrl.viz.energy import plot_energy
from sinrl.viz.tables import (
    EFFICIENCY,
    human_settings,
    latex,
    markdown,
    robustness_markdown,
    suite_details_markdown,
    suite_humans,
    suite_markdown,
    write_csv,
)

#: the suites the report evaluates: name, section title, what they are
REPORT_SUITES = (
    ("generalization", "Generalization",
     "Conditions no training scenario shows (docs/generalization.md)"),
    ("walls", "Walls", "The walled scenes: corridor, doorway, room with columns "
                       "(docs/decisions.md, Obstacles)"),
    ("real", "Recorded crowds", "The ETH/UCY scenes with their pedestrians replayed, and "
                                "replayed until the robot comes near (docs/recorded.md)"),
)

#: the training-scenario label of the untrained rows
UNTRAINED = "none (model-based)"
#: crowd sizes (robot + humans) of the density sweep on circle_crossing
DENSITIES = (8, 12, 16, 20)


@dataclass(frozen=True)
class Run:
    """A policy of the report: a trained run (``path``) or a named one (``path=None``)."""

    path: Path | None
    algo: str
    train_scenario: str
    seed: int
    sha256: str

    @property
    def label(self) -> str:
        return run_label(self.algo, self.train_scenario)


def find_runs(root: str | Path, skipped: list[tuple[Path, str]] | None = None) -> list[Run]:
    """Every trained run (a folder with a ``policy.json`` that loads) below ``root``; the
    others go to ``skipped`` as ``(folder, reason)``."""
    runs = []
    found = [folder / "policy.json" for folder in _folders(Path(root))]
    for spec_path in sorted(found):
        try:
            spec = load_policy(spec_path.parent).spec
            if spec.get("trained_on") not in SCENARIOS:
                raise ValueError(f"{spec_path} names no training scenario (trained_on)")
        except (ValueError, FileNotFoundError) as err:
            if skipped is not None:
                skipped.append((spec_path.parent, str(err)))
            continue
        runs.append(Run(spec_path.parent, spec["algo"], spec["trained_on"],
                        int(spec.get("seed", 0)), spec["sha256"]))
    return runs


def _folders(root: Path) -> list[Path]:
    """The folders below ``root`` that hold a ``policy.json``, links to runs followed; each
    real folder once, so a link back up (a cycle) or two links to one run count it once."""
    seen: set[str] = set()
    holding = []
    for folder, dirs, files in os.walk(root, followlinks=True):
        real = os.path.realpath(folder)
        if real in seen:
            dirs.clear()
            continue
        seen.add(real)
        if "policy.json" in files:
            holding.append(Path(folder))
    return holding


def named_run(name: str) -> Run:
    return Run(None, name, UNTRAINED, 0, name)


def cached_evaluation(run: Run, sim: SimConfig, episodes: int, seed: int,
                      cache: Path, required: Sequence[str] = ()) -> dict[str, Any]:
    """The metrics of ``run`` under ``sim``, from the cache when the model and settings are
    unchanged (``cache``: the folder of a named policy's cells) and the cached cell has every
    metric in ``required`` (a cell evaluated before a metric existed is evaluated again by
    the tables that show it)."""
    settings = {**sim.to_dict(), "n_agents": sim.agents}  # the default count, spelt out
    key = hashlib.sha256(json.dumps([run.sha256, settings, episodes, seed]).encode())
    folder = run.path / "eval_cache" if run.path is not None else cache / run.algo
    path = folder / f"{sim.scenario}_{key.hexdigest()[:16]}.json"
    try:
        cached = read_json(path)
        if all(k in cached for k in required):
            return cached
    except ValueError:  # missing, or torn: evaluate again
        pass
    policy = load_policy(run.path if run.path is not None else run.algo)
    metrics, _ = evaluate(policy, sim, episodes, seed)
    make_folder(folder)
    write_json(path, metrics)
    return metrics


def _headline(metrics: dict[str, Any]) -> dict[str, Any]:
    return {k: metrics[k] for k in ("goal_rate", "collision_rate", "timeout_rate", "pv",
                                    "dr_mean", "dr_std")}


def _evaluate_grid(runs: list[Run], cells: list[tuple[dict[str, Any], SimConfig]],
                   episodes: int, seed: int, cache: Path, desc: str,
                   progress: bool, mapper: Callable = map,
                   required: Sequence[str] = ()) -> list[dict[str, Any]]:
    """Every run under every cell's simulator; ``cells``: (labels of the result, sim);
    ``mapper``: ``map`` or a process pool's (:func:`evaluation_pool`), the results in the
    same order either way; ``required``: see :func:`cached_evaluation`."""
    jobs = [(run, labels, sim) for run in runs for labels, sim in cells]
    metrics = mapper(_evaluate_cell, [(run, sim, episodes, seed, cache, required)
                                      for run, _, sim in jobs])
    results = []
    for (run, labels, _), m in zip(jobs, tqdm(metrics, desc=desc, total=len(jobs),
                                              disable=not progress), strict=True):
        results.append({"algo": run.algo, "train_scenario": run.train_scenario,
                        "seed": run.seed, **labels, "metrics": m})
        if run.path is not None:
            results[-1]["path"] = str(run.path)
    return results


def _evaluate_cell(job: tuple[Run, SimConfig, int, int, Path, Sequence[str]]) -> dict[str, Any]:
    return cached_evaluation(*job)


def _one_thread() -> None:
    set_threads(1)
    torch.set_num_threads(1)


@contextmanager
def evaluation_pool(jobs: int) -> Iterator[Callable]:
    """A ``map`` over ``jobs`` worker processes of one thread each (``jobs=1``: the builtin
    ``map`` in this process). Each cell is evaluated alone from its own seed, so the numbers
    do not depend on ``jobs``; workers are spawned, not forked (a fork of a process whose
    torch/OpenMP threads have started may hang)."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a positive integer, got {jobs!r}")
    if jobs == 1:
        yield map
        return
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"),
                             initializer=_one_thread) as pool:
        yield lambda fn, items: pool.map(fn, items, chunksize=1)


def report(root: str | Path, out: str | Path, episodes: int = 200, seed: int = 0,
           energy_episodes: int = 50, progress: bool = True,
           baselines: Sequence[str] | None = None, awareness: str = "mixed",
           robustness: bool = True, robustness_on: Sequence[str] | None = None,
           jobs: int = 1, reference_cache: str | Path | None = None) -> Path:
    """Evaluate, aggregate and write every artefact under ``out``; returns ``report.md``.

    ``baselines``: untrained reference policies evaluated beside the runs;
    ``awareness``: the humans of the cross-validation table; ``robustness``: also the
    presets table, the density sweep and the generalization suite; ``robustness_on``: the
    training scenarios whose runs take part in those three (``None``: every run; the
    reference policies always do). Each run costs about 20 evaluation cells there against 3
    in the cross-validation, so a large grid may limit them to one group; ``jobs``: worker
    processes evaluating the cells (the numbers do not depend on it); ``reference_cache``:
    a copy of an earlier report's ``eval_cache`` (the references' cells), put into this
    report's own cache where it lacks them (its cells are the same files: a cell's name is
    the hash of the model, the settings, the episodes and the seed).
    """
    resolve_awareness(awareness)
    unknown = sorted(set(robustness_on or ()) - set(SCENARIOS))
    if unknown:
        raise ValueError(f"robustness_on: unknown training scenario(s) {unknown}; valid: "
                         f"{list(SCENARIOS)}")
    if reference_cache is not None and not Path(reference_cache).is_dir():
        raise FileNotFoundError(f"reference cache {reference_cache} is not a folder")
    with evaluation_pool(jobs) as mapper:
        return _report(root, out, episodes, seed, energy_episodes, progress, baselines,
                       awareness, robustness, robustness_on, mapper, reference_cache)


def _seed_cache(source: Path, cache: Path) -> None:
    """Copy the cells of ``source`` (``NAME/CELL.json``) that ``cache`` lacks into it."""
    for cell in sorted(source.glob("*/*.json")):
        target = cache / cell.parent.name / cell.name
        if not target.exists():
            make_folder(target.parent)
            shutil.copyfile(cell, target)


def _report(root: str | Path, out: str | Path, episodes: int, seed: int, energy_episodes: int,
            progress: bool, baselines: Sequence[str] | None, awareness: str,
            robustness: bool, robustness_on: Sequence[str] | None, mapper: Callable,
            reference_cache: str | Path | None = None) -> Path:
    """:func:`report`'s work, its cells evaluated through ``mapper``."""
    skipped: list[tuple[Path, str]] = []
    runs = find_runs(root, skipped)
    for folder, reason in skipped:
        print(f"sinrl report: skipped {folder}: {reason}")
    if not runs:
        raise FileNotFoundError(f"no readable trained runs (policy.json) under {str(root)!r}"
                                + (f"; skipped {len(skipped)}" if skipped else ""))
    out = output_folder(out, "report", None)
    if reference_cache is not None:
        _seed_cache(Path(reference_cache), out / "eval_cache")
    baselines = untrained() if baselines is None else tuple(baselines)
    everyone = runs + [named_run(name) for name in baselines]
    detailed = [r for r in everyone if robustness_on is None or r.path is None
                or r.train_scenario in robustness_on]
    cache = out / "eval_cache"

    def sim(scenario: str, preset: str = awareness, **kw: Any) -> SimConfig:
        return SimConfig(scenario=scenario, awareness=preset, **kw)

    per_run = _evaluate_grid(everyone, [({"eval_scenario": sc}, sim(sc)) for sc in PAPER_SCENARIOS],
                             episodes, seed, cache, "cross-validation", progress, mapper,
                             required=tuple(EFFICIENCY.values()))
    write_json(out / "runs.json", [{k: v for k, v in r.items() if k != "metrics"}
                                   | _headline(r["metrics"]) for r in per_run])
    main = aggregate(per_run)
    write_csv(main, out / "results.csv")
    write_text(out / "results.md", markdown(main) + "\n")
    write_text(out / "results.tex", latex(main) + "\n")
    caption = human_settings(sim(MAIN_SCENARIO), agents=False) + \
        "; the scenarios' crowds: " + ", ".join(
            f"{sc.replace('_', ' ')} {sim(sc).agents} agents" for sc in PAPER_SCENARIOS)
    lines = ["# SINRL report", "", f"Runs under `{root}`: {len(runs)}; {episodes} evaluation "
             f"episodes per policy and cell (seed {seed}); reference policies: "
             f"{', '.join(baselines) or 'none'}.", "", "## Cross-validation", "",
             f"Humans: {caption}.", "", markdown(main), "",
             "CSV: `results.csv`, LaTeX: `results.tex`.", ""]
    if skipped:
        lines += ["Skipped (unreadable) runs:", ""] + [f"* `{folder}`: {reason}"
                                                       for folder, reason in skipped] + [""]
    robust: list[dict[str, Any]] = []
    density: list[dict[str, Any]] = []
    groups = "every run" if robustness_on is None else "the runs trained on " + ", ".join(
        sc.replace("_", " ") for sc in robustness_on)
    if robustness:
        robust = aggregate(_evaluate_grid(
            detailed, [({"eval_scenario": sc, "awareness": p}, sim(sc, p))
                       for p in ROBUSTNESS_PRESETS for sc in PAPER_SCENARIOS],
            episodes, seed, cache, "robustness", progress, mapper))
        density = aggregate(_evaluate_grid(
            detailed, [({"eval_scenario": MAIN_SCENARIO, "n_agents": n},
                        fitted_arena(sim(MAIN_SCENARIO, n_agents=n))) for n in DENSITIES],
            episodes, seed, cache, "density", progress, mapper))
        write_csv(robust, out / "robustness.csv", extra=("awareness",))
        write_csv(density, out / "density.csv", extra=("n_agents",))
        lines += _robustness_section(robust, density, sim, out, groups)
    plot_efficiency(main, out / "efficiency.png")
    lines += ["## Success against path efficiency", "",
              f"Every policy on each scenario (humans: {caption}): goal rate against the "
              "distance ratio and against the time to goal.", "",
              "![success against path efficiency](efficiency.png)", ""]
    suites: dict[str, list[dict[str, Any]]] = {}
    if robustness:
        for name, title, what in REPORT_SUITES:
            conditions = get_suite(name)
            rows = aggregate(_evaluate_grid(
                detailed, [({"eval_scenario": c.scenario, "condition": c.name},
                            c.sim(sim(MAIN_SCENARIO))) for c in conditions],
                episodes, seed, cache, name, progress, mapper))
            suites[name] = rows
            table = suite_markdown(rows, {c.name: c.label for c in conditions})
            write_csv(rows, out / f"{name}.csv", extra=("condition",))
            details = suite_details_markdown(rows, {c.name: c.label for c in conditions})
            write_text(out / f"{name}.md", table + "\n" + details)
            lines += [f"## {title}", "", f"{what} (`sinrl eval --suite {name}`) for {groups} "
                      "and the references; humans: "
                      f"{suite_humans(conditions, sim(MAIN_SCENARIO))}.", "", table,
                      "", f"Every metric: `{name}.md`.", ""]
    lines += _training_section(runs, out)
    claims = check_claims(main, runs)
    write_json(out / "claims.json", claims)
    lines += ["## The paper's claims, checked", "", claims_markdown(claims), ""]
    behaviour = _behaviour_section(runs, sim(MAIN_SCENARIO), episodes, seed, out)
    lines += behaviour
    lines += _energy_section(runs, per_run, sim, energy_episodes, seed, out)
    write_json(out / "rows.json", {"main": main, "robustness": robust, "density": density,
                                   **{name: suites.get(name, []) for name, _, _ in
                                      REPORT_SUITES}})
    write_json(out / "report.json", {
        "humans": caption, "awareness": awareness, "episodes": episodes, "seed": seed,
        "runs": len(runs), "baselines": list(baselines),
        "robustness_on": None if robustness_on is None else list(robustness_on),
        "detailed": f"{groups} and the references",
        "behaviour": behaviour[2] if behaviour else None})
    path = out / "report.md"
    write_text(path, "\n".join(lines))
    return path


def _robustness_section(robust, density, sim, out: Path, groups: str) -> list[str]:
    write_text(out / "robustness.md", robustness_markdown(robust) + "\n")
    plot_density(density, out / "density.png")
    radius = {n: fitted_arena(sim(MAIN_SCENARIO, n_agents=n)).circle_radius
              for n in DENSITIES}
    sizes = ", ".join(f"{n} agents: circle radius {r:.1f} m" for n, r in radius.items())
    return ["## Robustness: how much the humans yield", "",
            f"Goal / Col. / TO (%) / PV of {groups} and the references under each awareness "
            "preset (ORCA humans; "
            + "; ".join(f"`{p}`: {resolve_awareness(p).describe()}" for p in ROBUSTNESS_PRESETS)
            + ").", "", robustness_markdown(robust), "",
            "## Density sweep", "",
            f"{MAIN_SCENARIO} under {human_settings(sim(MAIN_SCENARIO), agents=False)}; "
            f"{sizes}.", "", "![goal rate vs crowd size](density.png)", ""]


def _training_section(runs: list[Run], out: Path) -> list[str]:
    curves: dict[str, dict[str, list[Path]]] = defaultdict(lambda: defaultdict(list))
    for run in runs:
        if run.path is not None and (run.path / "training_curve.csv").exists():
            curves[run.train_scenario][run.algo].append(run.path / "training_curve.csv")
    if not curves:  # approaches that keep no training curve
        return []
    # the paper's column order, then any other training scene (a plug-in's, a walled one)
    order = [sc for sc in PAPER_SCENARIOS if sc in curves] + sorted(
        sc for sc in curves if sc not in PAPER_SCENARIOS)
    plot_training_curves({sc: curves[sc] for sc in order}, out / "training_rewards.png")
    return ["## Training rewards", "",
            "Mean episode reward and goal rate of the last 100 training episodes, mean and "
            "±1 std over seeds, one column per training scenario.", "",
            "![training rewards](training_rewards.png)", ""]


def _behaviour_section(runs: list[Run], sim: SimConfig, episodes: int, seed: int,
                       out: Path) -> list[str]:
    picked = behaviour_figure(runs, sim, episodes, seed, out / "behaviour.png")
    if picked is None:
        return []
    return ["## Behaviour", "", picked, "", "![behaviour](behaviour.png)", ""]


def best_of_groups(runs: list[Run], per_run: list[dict[str, Any]]) -> dict[tuple[str, str], Run]:
    """Per ``(approach, training scenario)``: the seed with the highest goal rate on its own
    training scenario in the cross-validation (fewer collisions, then the lower seed, on
    ties)."""
    score = {(r["path"], r["eval_scenario"]): r["metrics"] for r in per_run if "path" in r}
    best: dict[tuple[str, str], tuple[Run, tuple[float, float, int]]] = {}
    for run in runs:
        m = score.get((str(run.path), run.train_scenario), {})
        key = (m.get("goal_rate", -1.0), -m.get("collision_rate", 0.0), -run.seed)
        group = (run.algo, run.train_scenario)
        if group not in best or key > best[group][1]:
            best[group] = (run, key)
    return {group: picked for group, (picked, _) in best.items()}


def _energy_section(runs: list[Run], per_run: list[dict[str, Any]], sim,
                    energy_episodes: int, seed: int, out: Path) -> list[str]:
    """Energy per inference on every evaluation scenario for the best seed of each training
    group of each spiking/dense approach: ``energy.json[algo][train_scenario]`` and
    ``energy_<algo>_<train_scenario>.png``."""
    energy: dict[str, dict[str, Any]] = defaultdict(dict)
    lines = ["## Energy per inference", "",
             "For the best seed of each training group (goal rate on its training scenario).",
             ""]
    for (algo, train), run in sorted(best_of_groups(runs, per_run).items()):
        if get_approach(algo).count_ops is None:
            continue
        policy = load_policy(run.path)
        per_scenario = {scenario: evaluate_with_energy(policy, sim(scenario), energy_episodes,
                                                       seed)[2] for scenario in PAPER_SCENARIOS}
        energy[algo][train] = {"seed": run.seed, "path": str(run.path),
                               "scenarios": per_scenario}
        name = f"energy_{algo}_{train}.png"
        plot_energy(per_scenario, out / name,
                    title=f"{algo} (trained on {train.replace('_', ' ')}, seed {run.seed})")
        lines += [f"![energy {algo}, trained on {train}]({name})", ""]
    write_json(out / "energy.json", dict(energy))
    return lines
