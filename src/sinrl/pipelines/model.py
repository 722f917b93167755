"""One approach or one policy through one command: ``sinrl train`` (one or several seeds),
``sinrl eval``, ``sinrl energy`` and ``sinrl render``, each writing its files and the
settings they were made under."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from sinrl.eval.aggregate import aggregate
from sinrl.eval.evaluate import evaluate, evaluate_with_energy, write_results
from sinrl.eval.suite import get_suite
from sinrl.files import write_json, write_text
from sinrl.outputs import output_file, output_folder
from sinrl.pipelines.executors import Job, execute
from sinrl.sim import SimConfig
from sinrl.train import load_policy, resolve_config, train_run
from sinrl.train.approaches import APPROACHES, export_formats
from sinrl.viz import plot_episode
from sinrl.viz.animation import animate_episode
from sinrl.viz.energy import plot_energy
from sinrl.viz.tables import suite_details_markdown, suite_humans, suite_markdown

EVAL_FILES = ("metrics.json", "config.json", "episodes.npz")
SUITE_FILES = ("suite.json", "suite.md", "config.json")
ENERGY_FILES = ("energy.json", "energy.png")


def evaluate_model(model: str | Path, sim: SimConfig, episodes: int, seed: int, out: str | Path,
                   n_envs: int = 16, progress: bool = True, force: bool = False
                   ) -> dict[str, Any]:
    """``metrics.json``, ``episodes.npz`` and ``config.json`` (the policy's spec and the
    simulator settings) under ``out`` (:func:`sinrl.outputs.output_folder`); returns the
    metrics."""
    policy = load_policy(model)
    output_folder(out, "eval", EVAL_FILES, force)  # refused before the episodes run
    metrics, trajectories = evaluate(policy, sim, episodes, seed, n_envs, progress=progress)
    config = {"command": "eval", "model": str(model), "scenario": sim.scenario,
              "episodes": episodes, "seed": seed, "sim": sim.to_dict(), "policy": policy.spec}
    write_results(out, metrics, trajectories, config)
    return metrics


SUITE_REFERENCES = ("goal-seeker", "orca")
#: the training-scenario label of the reference rows (the report's)
REFERENCE_ROWS = "none (model-based)"


def evaluate_suite_model(model: str | Path, suite: str, base: SimConfig, episodes: int,
                         seed: int, out: str | Path, n_envs: int = 16, progress: bool = True,
                         force: bool = False) -> dict[str, dict[str, Any]]:
    """Every condition of ``suite`` (:mod:`sinrl.eval.suite`) for ``model`` and, beside it,
    the blind goal-seeker and the ORCA robot; ``base`` gives the humans. Writes
    ``suite.json`` (every metric), ``suite.md`` (the table) and ``config.json`` under
    ``out``; returns ``{policy: {condition: metrics}}``."""
    conditions = get_suite(suite)
    out = output_folder(out, "eval", SUITE_FILES, force)
    results: dict[str, dict[str, Any]] = {}
    rows: list[dict[str, Any]] = []
    names = [str(model)] + [r for r in SUITE_REFERENCES if r != str(model)]
    bar = tqdm(total=len(names) * len(conditions), desc=f"suite {suite}", disable=not progress)
    for name in names:
        policy = load_policy(name)
        results[name] = {}
        for condition in conditions:
            metrics = evaluate(policy, condition.sim(base), episodes, seed, n_envs)[0]
            results[name][condition.name] = metrics
            trained = policy.spec.get("trained_on") if name == str(model) else None
            rows.append({"algo": name, "train_scenario": trained or REFERENCE_ROWS,
                         "seed": seed, "condition": condition.name, "metrics": metrics})
            bar.update(1)
    bar.close()
    caption = (f"Suite `{suite}`, Goal / Col. / TO (%), {episodes} deterministic episodes per "
               f"condition, evaluation seed {seed}; humans: "
               f"{suite_humans(conditions, base)}.")
    write_json(out / "suite.json", results)
    labels = {c.name: c.label for c in conditions}
    table = aggregate(rows)
    write_text(out / "suite.md", suite_markdown(table, labels, caption) + "\n"
               + suite_details_markdown(table, labels))
    write_json(out / "config.json", {"command": "eval", "suite": suite, "model": str(model),
                                     "episodes": episodes, "seed": seed, "n_envs": n_envs,
                                     "sim": base.to_dict()})
    return results


def energy_of_model(model: str | Path, sim: SimConfig, episodes: int, seed: int,
                    out: str | Path, n_envs: int = 16, progress: bool = True,
                    force: bool = False) -> dict[str, Any]:
    """``energy.json`` and ``energy.png`` under ``out`` for the inferences of ``episodes``
    evaluation episodes; returns the energy report."""
    policy = load_policy(model)
    output_folder(out, "energy", ENERGY_FILES, force)
    _, _, report = evaluate_with_energy(policy, sim, episodes, seed, n_envs, progress=progress)
    report.update(model=str(model), scenario=sim.scenario, episodes=episodes, seed=seed,
                  sim=sim.to_dict())
    out = Path(out)
    write_json(out / "energy.json", report)
    plot_energy({sim.scenario: report}, out / "energy.png",
                title=f"{policy.spec['algo']} on {sim.scenario}")
    return report


def render_model(model: str | Path, sim: SimConfig, seed: int, out: str | Path,
                 video: bool = False, force: bool = False) -> Path:
    """One evaluation episode drawn to ``out`` (PNG/PDF), or animated (GIF/MP4); an existing
    ``out`` needs ``force``."""
    policy = load_policy(model)
    out = output_file(out, force)
    _, episodes = evaluate(policy, sim, 1, seed, 1)
    humans = sim.awareness if isinstance(sim.awareness, str) else "custom"
    title = (f"{policy.spec['algo']} on {sim.scenario} (seed {seed}, {humans} humans): "
             f"{episodes.outcome[0]} after {episodes.length[0]} steps")
    draw = animate_episode if video else plot_episode
    return draw(episodes, 0, out, title=title)


def export_model(model: str | Path, fmt: str, out: str | Path, force: bool = False) -> Path:
    """The deployed spiking path of a trained model as a ``netx`` HDF5 file or a ``nir``
    graph (:mod:`sinrl.export`); an existing ``out`` needs ``force``."""
    if fmt not in export_formats():
        raise ValueError(f"unknown export format {fmt!r}; valid: {', '.join(export_formats())}")
    policy = load_policy(model)
    exporters = policy.approach.exporters
    if fmt not in exporters:
        able = ", ".join(n for n, a in APPROACHES.items() if fmt in a.exporters)
        raise ValueError(f"{policy.approach.name} has no {fmt} export; the approaches that "
                         f"have one: {able}")
    output_file(out, force)
    return exporters[fmt](policy, out, True)  # output_file checked the existing file


def train_seeds(algo: str, scenario: str, seeds: list[int], steps: int, out: str | Path,
                sim: SimConfig, overrides: dict[str, Any], n_envs: int | None = None,
                threads: int | None = None, one_folder: bool = True, resume: bool = False,
                force: bool = False, checkpoint_every: int | None = None,
                progress: bool = True, executor: str = "local", address: str | None = None,
                cpus_per_run: int = 1, device: str = "cpu") -> list[Path]:
    """Train approach ``algo`` once per seed: into ``out`` itself (``one_folder``, a single
    seed) or into ``out/seed_<k>``; returns the run folders. The ``local`` executor trains
    one after the other here; ``ray`` runs one task per seed on a Ray cluster, skipping
    finished runs and resuming interrupted ones (:mod:`sinrl.pipelines.executors`).
    ``device``: where the policy trains (the local executor; ``cpu`` by default)."""
    overrides = {**overrides, "sim": sim.to_dict()}
    if executor != "local":
        if device != "cpu":
            raise ValueError("--device trains here; the ray executor's runs train on CPUs")
        for seed in seeds:  # every config checked before a task starts
            resolve_config(algo, scenario, seed, steps, n_envs, sim.human_model, overrides)
        jobs = [Job(algo, scenario, seed, steps,
                    Path(out) if one_folder else Path(out) / f"seed_{seed}", overrides,
                    sim.human_model, checkpoint_every, n_envs) for seed in seeds]
        return execute(jobs, executor, address, cpus_per_run, progress)
    runs = []
    for seed in seeds:
        run = Path(out) if one_folder else Path(out) / f"seed_{seed}"
        config = resolve_config(algo, scenario, seed, steps, n_envs, sim.human_model,
                                overrides, threads, device)
        print(f"training {algo} on {scenario}, seed {seed}, {steps:,} steps -> {run}")
        runs.append(train_run(config, run, resume=resume, progress=progress, force=force,
                              checkpoint_every=checkpoint_every))
    return runs
