"""``sinrl demo``: train a small Spiking-PPO-SD, evaluate it beside the blind goal-seeker,
draw a trajectory and estimate its energy per inference, all under one folder.

    OUT/model/         the run (config.json, training curve, TensorBoard, model files)
    OUT/eval/          metrics.json, episodes.npz, config.json of the evaluation
    OUT/results.md     the results table (with the humans' settings), the energy table
    OUT/trajectory.png, OUT/energy.png, OUT/energy.json
    OUT/ready/         with ``ready``: the same evaluation, table and figures of a shipped
                       trained policy, made first (in seconds, before the training starts)
"""

from __future__ import annotations

import time
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

from sinrl.envs import make_vec_env
from sinrl.eval import collect_episodes
from sinrl.eval.aggregate import aggregate
from sinrl.eval.evaluate import evaluate, evaluate_with_energy, write_results
from sinrl.files import write_json, write_text
from sinrl.outputs import output_folder
from sinrl.pipelines.report import UNTRAINED
from sinrl.policies import GoalSeekingPolicy
from sinrl.sim import SimConfig
from sinrl.train import get_approach, load_policy, resolve_config, train_run
from sinrl.train.callbacks import read_curve
from sinrl.train.runs import machine
from sinrl.viz import plot_episode
from sinrl.viz.energy import plot_energy
from sinrl.viz.tables import human_settings, markdown

#: PPO steps of the demo: with Spiking-PPO-SD's default settings (the preset ``fast``) every
#: seed of their confirmation reached a 95 % training goal rate by 0.6M steps and a
#: deterministic goal rate of >= 97 % at 1M (docs/training.md, "Training in minutes")
DEMO_STEPS = 1_000_000


def demo(out: str | Path, sim: SimConfig, seed: int = 0, steps: int = DEMO_STEPS,
         episodes: int = 200, overrides: dict[str, Any] | None = None,
         threads: int | None = None, progress: bool = True,
         ready: str | Path | None = None, started: float | None = None) -> dict[str, Any]:
    """The whole demo under ``out`` (see the module docstring); returns the SD policy's
    metrics, its energy report and the seconds each phase took. ``ready``: a shipped run
    folder evaluated first; ``started``: when the whole command began (``time.time()``;
    ``make demo``: before the installation), so that the results say the time in all."""
    begun = time.time()
    clock = [("start", time.monotonic())]
    out = output_folder(out, "demo", None)
    if ready is not None:
        print(f"[0/4] a shipped Spiking-PPO-SD ({ready}) on {episodes} {sim.scenario} episodes")
        shipped = show_policy(out / "ready", load_policy(ready), sim, seed, episodes,
                              f"shipped policy {Path(ready).as_posix()}", progress)
        print(f"      goal {shipped['goal_rate']:.1f} %, collisions "
              f"{shipped['collision_rate']:.1f} %; wrote {out / 'ready' / 'results.md'}; "
              "now training one")
    overrides = overrides or {}
    # trained on the approach's training distribution, evaluated on the plain scenario
    variation = overrides.get("sim", {}).get(
        "variation", get_approach("spiking-ppo-sd").training_sim.get("variation", {}))
    config = resolve_config("spiking-ppo-sd", sim.scenario, seed, steps, None,
                            sim.human_model,
                            {**overrides, "sim": {**sim.to_dict(), "variation": variation}},
                            threads)
    clock.append(("shipped policy", time.monotonic()))
    print(f"[1/4] training spiking-ppo-sd on {sim.scenario} for {steps:,} steps "
          f"(preset {config['preset']})")
    run = train_run(config, out / "model", progress=progress, force=True)
    clock.append(("training", time.monotonic()))
    policy = load_policy(run)
    print(f"[2/4] evaluating on {episodes} {sim.scenario} episodes, drawing a trajectory "
          "and estimating the energy per inference")
    metrics, energy = _evaluate_and_draw(out, policy, sim, seed, episodes, progress,
                                         {"command": "demo", "train": config})
    reference, _ = evaluate(load_policy("goal-seeker"), sim, episodes, seed)
    clock.append(("evaluation", time.monotonic()))
    print("[3/4] the results table")
    title = f"{steps:,} training steps, seed {seed}"
    phases = {name: end - begin for (_, begin), (name, end) in pairwise(clock)}
    phases["in all"] = clock[-1][1] - clock[0][1] + begun - (started or begun)
    curve = read_curve(run / "training_curve.csv")
    write_text(out / "results.md", results_markdown(
        metrics, reference, energy, sim, seed, title, curve,
        timing_line(phases, curve, started is not None, ready is not None)))
    print(f"[4/4] done in {phases['in all'] / 60:.1f} min")
    return {"metrics": metrics, "energy": energy, "seconds": phases}


def timing_line(phases: dict[str, float], curve: dict[str, np.ndarray],
                installation: bool, ready: bool = True) -> str:
    """How long the demo took, phase by phase (seconds in ``phases``: ``shipped policy``,
    ``training``, ``evaluation``, ``in all``), on which machine; the training split into
    the imitation and the PPO phase (its ``curve``); ``ready``: whether a shipped policy was
    shown first."""
    ppo = float(curve["spent_s"][-1]) if len(curve["timesteps"]) else 0.0
    parts = [f"shipped policy {phases['shipped policy'] / 60:.1f} min"] if ready else []
    parts += [f"imitation {max(phases['training'] - ppo, 0.0) / 60:.1f} min",
             f"PPO {ppo / 60:.1f} min", f"evaluation {phases['evaluation'] / 60:.1f} min"]
    since = "from `make demo`'s start, installation included" if installation else \
        "the `sinrl demo` command"
    return (f"Demo: {phases['in all'] / 60:.1f} min in all ({since}) on {machine()}: "
            f"{', '.join(parts)}.")


def show_policy(out: Path, policy: Any, sim: SimConfig, seed: int, episodes: int, title: str,
                progress: bool = False) -> dict[str, Any]:
    """A trained policy's evaluation, trajectory, energy and results table under ``out``
    (the demo's files, without training); returns its metrics."""
    metrics, energy = _evaluate_and_draw(out, policy, sim, seed, episodes, progress,
                                         {"command": "demo --ready", "spec": policy.spec})
    reference, _ = evaluate(load_policy("goal-seeker"), sim, episodes, seed)
    write_text(out / "results.md", results_markdown(metrics, reference, energy, sim, seed,
                                                    title))
    return metrics


def _evaluate_and_draw(out: Path, policy: Any, sim: SimConfig, seed: int, episodes: int,
                       progress: bool, config: dict[str, Any]
                       ) -> tuple[dict[str, Any], dict[str, Any]]:
    metrics, trajectories, energy = evaluate_with_energy(  # energy: of the same inferences
        policy, sim, episodes, seed, progress=progress)
    write_results(out / "eval", metrics, trajectories, config)
    plot_episode(trajectories, 0, out / "trajectory.png",
                 title=f"Spiking-PPO-SD on {sim.scenario}: {trajectories.outcome[0]} after "
                       f"{trajectories.length[0]} steps")
    write_json(out / "energy.json", energy)
    plot_energy({sim.scenario: energy}, out / "energy.png", title="Spiking-PPO-SD")
    return metrics, energy


def results_markdown(metrics: dict[str, Any], reference: dict[str, Any],
                     energy: dict[str, Any], sim: SimConfig, seed: int, title: str,
                     curve: dict[str, np.ndarray] | None = None, timing: str | None = None
                     ) -> str:
    """``results.md``: how long the demo (``timing``, :func:`timing_line`) and its PPO phase
    took (from its training ``curve``, columns of :func:`~sinrl.train.callbacks.read_curve`),
    the SD row beside the goal-seeker's, then the energy per device."""
    cell = {"eval_scenario": sim.scenario, "seed": seed}
    rows = aggregate([{"algo": "spiking-ppo-sd", "train_scenario": sim.scenario,
                       "metrics": metrics, **cell},
                      {"algo": "goal-seeker", "train_scenario": UNTRAINED,
                       "metrics": reference, **cell}])
    energy_rows = ["| device | energy per inference (µJ) |", "|---|---:|"] + [
        f"| {k} | {v['energy_uj_mean']:.3f} ± {v['energy_uj_std']:.3f} |"
        for k, v in energy["devices"].items()]
    return "\n".join([
        f"# SINRL demo ({title})", "", *([timing, ""] if timing else []),
        *([_training_line(curve), ""] if curve is not None and len(curve["timesteps"]) else []),
        f"Humans: {human_settings(sim)}; the blind goal-seeker is the reference row.", "",
        markdown(rows), "", "![trajectory](trajectory.png)", "", *energy_rows, "",
        "![energy](energy.png)", ""])


def _training_line(curve: dict[str, np.ndarray]) -> str:
    minutes = curve["spent_s"][-1] / 60
    return (f"PPO phase: {int(curve['timesteps'][-1]):,} steps in {minutes:.1f} min "
            f"({curve['timesteps'][-1] / max(curve['spent_s'][-1], 1e-9):,.0f} env-steps/s on "
            f"this machine); training goal rate over its last 100 episodes: "
            f"{100 * curve['goal_rate'][-1]:.0f} %.")


def scripted_demo(out: str | Path, sim: SimConfig, seed: int = 0) -> Path:
    """One episode of the goal-seeking robot: ``trajectory.png``, ``episodes.npz``,
    ``metrics.json`` and ``config.json`` under ``out``; returns the figure's path."""
    out = output_folder(out, "demo", None)
    env = make_vec_env(sim.scenario, 1, seed=seed, sim_config=sim)
    episodes = collect_episodes(env, GoalSeekingPolicy(), 1)
    figure = plot_episode(episodes, 0, out / "trajectory.png",
                          title=f"goal-seeking robot among {sim.human_model.upper()} humans "
                                f"({sim.scenario}, seed {seed})")
    episodes.save(out / "episodes.npz")
    write_json(out / "config.json", {"command": "demo --scripted", "scenario": sim.scenario,
                                     "seed": seed, "human_model": sim.human_model,
                                     "sim": sim.to_dict()})
    write_json(out / "metrics.json", episodes.metrics[0])
    print(f"{episodes.outcome[0]} after {episodes.length[0]} steps; wrote {figure}")
    return figure
