"""End-to-end PPO training speed on ``circle_crossing`` for every algorithm.

Each algorithm trains with its paper hyperparameters (n_steps, batch 256, 4 epochs, 16 envs)
through :func:`sinrl.train.runner.learn` (checkpoints, curve CSV and TensorBoard included);
SB3's plain ``PPO("MlpPolicy", net_arch=[128, 128, 128, 128])`` (an ANN of the SAN's widths)
runs with the SD hyperparameters on the same batched env in the same process, one torch
thread. Every model is built and warmed up (one rollout and update) outside the timer.

This machine's speed drifts by 15-30 % over a minute, so the contenders take turns: each of
``--rounds`` rounds trains every model ``--steps`` more steps, and the table gives each
model's median rate and the median of its per-round ratio to the MLP measured in the same
round.

    python benchmarks/bench_train.py [--json] [--steps N] [--rounds R] [--out FILE]
                                     [--config FILE] [--threads N] [--algos A ...]

``--update`` times the PPO update alone (``SinrlPPO.train``: its epochs over one fixed
rollout, from the same weights and optimizer state each time) of Spiking-PPO-SD with
``--config``'s settings, at each ``ppo.update_precision`` and 1 and 2 threads, the cases
taking turns over ``--rounds``; the table gives each case's median seconds per update and its
speed-up over float32 on one thread measured in the same round.

``--contention`` measures how trainings share the machine instead: Spiking-PPO-SD trains
``--steps`` steps in a subprocess alone, then two identical trainings at once, then one
beside a plain CPU-bound process (a Python busy loop), each process warmed up before a
common start; the table gives each training's env-steps/s and its fraction of the alone
speed (a fair share of two cores is 50 %). ``--threads N`` is passed to every training
(default: each picks its own budget, as ``sinrl train`` does).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import torch
from common import emit, parser
from stable_baselines3 import PPO
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.vec_env import VecMonitor

import sinrl
from sinrl.train import ALGORITHMS, resolve_config
from sinrl.train.algorithms import with_overrides
from sinrl.train.runner import build_model, learn


def silent_logger() -> Logger:
    """An SB3 logger that writes nothing anywhere."""
    return Logger(folder=None, output_formats=[])


def sinrl_trainer(algo: str, root: Path, overrides: dict | None = None,
                  threads: int | None = None) -> Callable[[int], int]:
    """A warmed-up ``sinrl`` run of ``algo`` (its config sections replaced by
    ``overrides``, ``threads`` its budget); calling it trains ``steps`` more (whole rollouts)
    and returns the steps it took."""
    config = resolve_config(algo, "circle_crossing", 0, 10**9, None, "orca",
                            {**(overrides or {}), "imitation": {"episodes": 0}}, threads)
    out = root / algo
    model, _ = build_model(config, out)
    model.set_logger(silent_logger())  # SB3's default makes an SB3-<date> folder in /tmp
    model.learn(model.n_steps * model.n_envs)  # warm-up: compiled kernels, allocations
    model._custom_logger = False  # the timed training logs as sinrl's runs do (TensorBoard)

    def train(steps: int) -> int:
        before = model.num_timesteps
        learn(model, config, out, steps, progress=False)
        return model.num_timesteps - before
    return train


def mlp_trainer(ppo_overrides: dict | None = None) -> Callable[[int], int]:
    """SB3's ``PPO("MlpPolicy")`` on the same env with the SD hyperparameters (and the
    ``ppo`` section of ``--config``), warmed up."""
    ppo = with_overrides(ALGORITHMS["spiking-ppo-sd"].ppo, ppo_overrides or {})
    torch.set_num_threads(1)
    env = VecMonitor(sinrl.make_vec_env("circle_crossing", ppo.n_envs, seed=0))
    model = PPO("MlpPolicy", env, policy_kwargs={"net_arch": [128, 128, 128, 128]},
                device="cpu", seed=0, **ppo.sb3_kwargs())
    model.set_logger(silent_logger())
    model.learn(model.n_steps * model.n_envs)  # the same warm-up

    def train(steps: int) -> int:
        before = model.num_timesteps
        model.learn(steps, reset_num_timesteps=False)
        return model.num_timesteps - before
    return train


def rate(train: Callable[[int], int], steps: int) -> float:
    """Env-steps/s of one call (SB3 trains whole rollouts: the steps it took count)."""
    torch.set_num_threads(1)  # as every trainer leaves it between updates
    start = time.perf_counter()
    taken = train(steps)
    return taken / (time.perf_counter() - start)


def single(steps: int, threads: int | None, barrier: Path) -> None:
    """One contender of ``--contention``: warm up, wait for the start, train, print the rate."""
    from sinrl.train.threads import set_threads, thread_budget

    budget = set_threads(thread_budget(threads))
    with tempfile.TemporaryDirectory() as tmp:
        train = sinrl_trainer("spiking-ppo-sd", Path(tmp))
        (barrier / f"ready_{os.getpid()}").touch()
        while not (barrier / "go").exists():
            time.sleep(0.01)
        print(json.dumps({"rate": rate(train, steps), "threads": budget}), flush=True)


def busy_loop() -> None:
    while True:
        pass


def contention(steps: int, threads: int | None) -> dict:
    """Alone, two at once, beside a busy loop: each training's rate and fraction."""
    script = [sys.executable, __file__, "--single", "--steps", str(steps)] + (
        ["--threads", str(threads)] if threads else [])

    def run(trainings: int, hogs: int) -> list[dict]:
        with tempfile.TemporaryDirectory() as barrier:
            procs = [subprocess.Popen([*script, "--barrier", barrier], stdout=subprocess.PIPE,
                                      text=True) for _ in range(trainings)]
            while len(list(Path(barrier).glob("ready_*"))) < trainings:
                time.sleep(0.05)
            hog = [multiprocessing.Process(target=busy_loop, daemon=True) for _ in range(hogs)]
            for h in hog:
                h.start()
            (Path(barrier) / "go").touch()
            out = [json.loads(p.communicate()[0].strip().splitlines()[-1]) for p in procs]
            for h in hog:
                h.terminate()
            return out

    alone = run(1, 0)[0]
    cases = {"alone": [alone], "two at once": run(2, 0), "beside a busy loop": run(1, 1)}
    return {name: [{"env_steps_per_s": round(r["rate"], 1), "threads": r["threads"],
                    "fraction_of_alone": round(r["rate"] / alone["rate"], 3)} for r in rs]
            for name, rs in cases.items()}


def update_times(overrides: dict, rounds: int) -> dict[str, list[float]]:
    """Seconds of each ``(precision, threads)`` case's update per round (``--update``)."""
    import copy

    from sinrl.snn.sd_path import PRECISIONS
    from sinrl.train.threads import set_threads

    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 10**9, None, "orca",
                            {**overrides, "imitation": {"episodes": 0}}, 1)
    with tempfile.TemporaryDirectory() as tmp:
        model, _ = build_model(config, Path(tmp))
    model.set_logger(silent_logger())
    model.learn(model.n_steps * model.n_envs)  # a rollout to update on, kernels compiled
    start = copy.deepcopy(model.policy.state_dict())
    optimizer = copy.deepcopy(model.policy.optimizer.state_dict())
    cases = {f"{p}, {t} thread{'s' * (t > 1)}": (p, t) for p in PRECISIONS for t in (1, 2)}
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(rounds):
        for name, (precision, threads) in cases.items():
            model.policy.load_state_dict(start)
            model.policy.optimizer.load_state_dict(optimizer)
            model.update_precision = precision
            set_threads(threads)  # the budget SinrlPPO.train gives torch (and numba)
            begin = time.perf_counter()
            model.train()
            times[name].append(time.perf_counter() - begin)
    set_threads(1)
    return times


def update_markdown(times: dict[str, list[float]]) -> str:
    """``--update``'s table: each case's median seconds and its median per-round speed-up
    over float32 on one thread."""
    base = times["float32, 1 thread"]
    rows = ["| update | s per update | speed-up |", "|---|---:|---:|"]
    for name, t in times.items():
        ratio = statistics.median(b / x for b, x in zip(base, t, strict=True))
        rows.append(f"| {name} | {statistics.median(t):.3f} | {ratio:.2f}x |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> dict:
    cli = parser(__doc__)
    cli.add_argument("--steps", type=int, default=32_768,
                     help="steps per model per round (8 SD rollouts of 256 x 16)")
    cli.add_argument("--rounds", type=int, default=5)
    cli.add_argument("--update", action="store_true",
                     help="the PPO update alone: float32/bfloat16 x 1/2 threads")
    cli.add_argument("--contention", action="store_true",
                     help="alone / two at once / beside a busy loop (Spiking-PPO-SD)")
    cli.add_argument("--threads", type=int,
                     help="each sinrl training's thread budget (its updates' torch threads; "
                          "the MLP stays on one)")
    cli.add_argument("--config", type=Path,
                     help="JSON config sections for every sinrl training (the MLP takes its "
                          "ppo section)")
    cli.add_argument("--algos", nargs="+", choices=list(ALGORITHMS), default=list(ALGORITHMS))
    cli.add_argument("--single", action="store_true", help=argparse.SUPPRESS)
    cli.add_argument("--barrier", type=Path, help=argparse.SUPPRESS)
    args = cli.parse_args(argv)
    if args.single:
        single(args.steps, args.threads, args.barrier)
        return {}
    if args.update:
        overrides = json.loads(args.config.read_text()) if args.config else {}
        times = update_times(overrides, args.rounds)
        print(update_markdown(times))
        return emit({"update_s": times, "config": overrides, "rounds": args.rounds}, args)
    if args.contention:
        result = contention(args.steps, args.threads)
        print("| case | training | threads | env-steps/s | fraction of alone |")
        print("|---|---:|---:|---:|---:|")
        for case, rows in result.items():
            for k, r in enumerate(rows):
                print(f"| {case} | {k + 1} | {r['threads']} | {r['env_steps_per_s']:,.0f} | "
                      f"{100 * r['fraction_of_alone']:.0f} % |")
        return emit({"contention": result, "steps": args.steps, "threads": args.threads},
                    args)
    with tempfile.TemporaryDirectory() as tmp:
        # the MLP first in every round, right before the spiking SD run it is compared with
        overrides = json.loads(args.config.read_text()) if args.config else {}
        trainers = {"sb3-mlp": mlp_trainer(overrides.get("ppo"))}
        trainers.update({algo: sinrl_trainer(algo, Path(tmp), overrides, args.threads)
                         for algo in args.algos})
        rounds = [{name: rate(train, args.steps) for name, train in trainers.items()}
                  for _ in range(args.rounds)]
    names = [*args.algos, "sb3-mlp"]
    rates = {name: statistics.median(r[name] for r in rounds) for name in names}
    ratios = {name: statistics.median(r[name] / r["sb3-mlp"] for r in rounds) for name in names}
    print("| algorithm | env-steps/s | vs sb3-mlp |")
    print("|---|---:|---:|")
    for name, v in rates.items():
        print(f"| {name} | {v:,.0f} | {ratios[name]:.2f}x |")
    result = {"env_steps_per_s": {k: round(v, 1) for k, v in rates.items()},
              "vs_sb3_mlp": {k: round(v, 3) for k, v in ratios.items()},
              "steps": args.steps, "rounds": args.rounds, "threads": args.threads,
              "config": overrides,
              "per_round": [{k: round(v, 1) for k, v in r.items()} for r in rounds]}
    return emit(result, args)


if __name__ == "__main__":
    main(sys.argv[1:])
