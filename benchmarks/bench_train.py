"""End-to-end PPO training speed on ``circle_crossing`` for every algorithm.

Each algorithm trains with its default settings (its preset: Spiking-PPO-SD ``fast``, the
others ``paper``; ``--config`` over them) through :func:`sinrl.train.runner.learn`
(checkpoints, curve CSV and TensorBoard included); SB3's plain ``PPO("MlpPolicy",
net_arch=[128, 128, 128, 128])`` (an ANN of the SAN's widths) runs with each distinct PPO
section among them on the same batched env in the same process, one torch thread, and each
training is compared with the MLP of its own settings. Every model is built and warmed up
(one rollout and update) outside the timer.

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

``--floor`` asks how far Spiking-PPO-SD's update can get from outside its arithmetic: per
minibatch, its whole PPO update, the dense matrix products of its spiking path alone (at its
real minibatches' rows) and the update of the MLP with the same settings, and per rollout
step each policy's inference, the cases taking turns over ``--rounds``.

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
from sinrl.train.algorithms import PPOConfig
from sinrl.train.runner import build_model, learn


def silent_logger() -> Logger:
    """An SB3 logger that writes nothing anywhere."""
    return Logger(folder=None, output_formats=[])


def resolved(algo: str, overrides: dict | None = None, threads: int | None = None) -> dict:
    """The config of a timed training of ``algo``: its preset under ``overrides``, no
    imitation (only PPO is timed)."""
    return resolve_config(algo, "circle_crossing", 0, 10**9, None, "orca",
                          {**(overrides or {}), "imitation": {"episodes": 0}}, threads)


def warmed_up(model: PPO) -> PPO:
    """``model`` with a logger that writes nothing (SB3's default makes an SB3-<date> folder
    in /tmp) after one rollout and update: kernels compiled, buffers allocated, a rollout
    in its buffer."""
    model.set_logger(silent_logger())
    model.learn(model.n_steps * model.n_envs)
    return model


def sinrl_model(config: dict, out: Path) -> PPO:
    """The warmed-up sinrl model of a resolved ``config``."""
    return warmed_up(build_model(config, out)[0])


def mlp_model(ppo_section: dict) -> PPO:
    """SB3's ``PPO("MlpPolicy")`` (the SAN's widths) on the same batched env with a resolved
    ``ppo`` section, warmed up."""
    ppo = PPOConfig(**ppo_section)
    torch.set_num_threads(1)
    env = VecMonitor(sinrl.make_vec_env("circle_crossing", ppo.n_envs, seed=0))
    return warmed_up(PPO("MlpPolicy", env, policy_kwargs={"net_arch": [128, 128, 128, 128]},
                         device="cpu", seed=0, **ppo.sb3_kwargs()))


def sinrl_trainer(algo: str, root: Path, overrides: dict | None = None,
                  threads: int | None = None) -> Callable[[int], int]:
    """A warmed-up ``sinrl`` run of ``algo`` (its config sections replaced by
    ``overrides``, ``threads`` its budget); calling it trains ``steps`` more (whole rollouts)
    and returns the steps it took."""
    config = resolved(algo, overrides, threads)
    out = root / algo
    model = sinrl_model(config, out)
    model._custom_logger = False  # the timed training logs as sinrl's runs do (TensorBoard)

    def train(steps: int) -> int:
        before = model.num_timesteps
        learn(model, config, out, steps, progress=False)
        return model.num_timesteps - before
    return train


def mlp_trainer(ppo_section: dict) -> Callable[[int], int]:
    """:func:`mlp_model`; calling it trains ``steps`` more and returns the steps it took."""
    model = mlp_model(ppo_section)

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

    with tempfile.TemporaryDirectory() as tmp:
        model = sinrl_model(resolved("spiking-ppo-sd", overrides, 1), Path(tmp))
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


def floor_times(overrides: dict, rounds: int) -> dict[str, list[float]]:
    """Milliseconds per minibatch (``--floor``), one thread: Spiking-PPO-SD's whole PPO update,
    the dense products of its spiking path alone (the forward's synapses and the backward's
    two products per layer, at the rows of its real minibatches: the humans present x the
    batch), and the update of SB3's MlpPolicy with the same settings; per rollout step, the
    policy inference of each."""
    from sinrl.envs.observation import split_observation
    from sinrl.snn.inference import SDInference

    config = resolved("spiking-ppo-sd", overrides, 1)
    ppo = PPOConfig(**config["ppo"])
    with tempfile.TemporaryDirectory() as tmp:
        sd = sinrl_model(config, Path(tmp))
    mlp = mlp_model(config["ppo"])
    policy = sd.policy
    obs_config = policy.features_extractor.obs_config
    steps = [int(split_observation(b.observations.float(), obs_config)[2].sum(1).max())
             for b in sd.rollout_buffer.get(ppo.batch_size)]
    plan = SDInference.from_blocks(list(policy.features_extractor.sfe.blocks),
                                   list(policy.mlp_extractor.san.blocks))
    rows = max(statistics.median(steps), 1) * ppo.batch_size
    events = [torch.rand(int(rows), w.shape[0]) for w in plan.weights]
    grads = [torch.rand(int(rows), w.shape[1]) for w in plan.weights]

    def products() -> None:
        for k, (x, g, w) in enumerate(zip(events, grads, plan.weights, strict=True)):
            x @ w, g.t() @ x
            if k:
                g @ w.t()

    obs = torch.as_tensor(sd.rollout_buffer.observations[:ppo.n_envs])
    minibatches = ppo.n_epochs * ppo.n_steps * ppo.n_envs / ppo.batch_size
    cases: dict[str, Callable[[], object]] = {
        "SD update": sd.train, "SD products alone": products, "MLP update": mlp.train,
        "SD rollout inference": lambda: sd.policy.predict(obs),
        "MLP rollout inference": lambda: mlp.policy.predict(obs)}
    per = {"SD update": minibatches, "MLP update": minibatches}
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(rounds):
        for name, case in cases.items():
            repeat = 1 if name in per else 50
            begin = time.perf_counter()
            for _ in range(repeat):
                case()
            times[name].append(1e3 * (time.perf_counter() - begin) / repeat / per.get(name, 1))
    return times


def floor_markdown(times: dict[str, list[float]]) -> str:
    """``--floor``'s table: each case's median milliseconds and its median per-round ratio to
    the MLP's counterpart (the update's or the inference's)."""
    rows = ["| per minibatch / per rollout step (one thread) | ms | vs the MLP's |",
            "|---|---:|---:|"]
    for name, t in times.items():
        base = times["MLP rollout inference" if "inference" in name else "MLP update"]
        ratio = statistics.median(x / b for x, b in zip(t, base, strict=True))
        rows.append(f"| {name} | {statistics.median(t):.2f} | {ratio:.2f}x |")
    return "\n".join(rows)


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
    cli.add_argument("--floor", action="store_true",
                     help="SD's update, its dense products alone and the MLP's update, per "
                          "minibatch; each policy's rollout inference")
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
    overrides = json.loads(args.config.read_text()) if args.config else {}
    if args.update:
        times = update_times(overrides, args.rounds)
        print(update_markdown(times))
        return emit({"update_s": times, "config": overrides, "rounds": args.rounds}, args)
    if args.floor:
        times = floor_times(overrides, args.rounds)
        print(floor_markdown(times))
        return emit({"floor_ms": times, "config": overrides, "rounds": args.rounds}, args)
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
    configs = {algo: resolved(algo, overrides) for algo in args.algos}
    presets = {algo: c["preset"] for algo, c in configs.items()}
    # one MLP per distinct PPO settings, named by the preset of the first that trains them
    mlp_of, sections = {}, {}
    for algo, c in configs.items():
        key = json.dumps(c["ppo"], sort_keys=True)
        sections.setdefault(key, (f"sb3-mlp ({c['preset']})", c["ppo"]))
        mlp_of[algo] = sections[key][0]
    presets.update({name: presets[next(a for a, m in mlp_of.items() if m == name)]
                    for name, _ in sections.values()})
    with tempfile.TemporaryDirectory() as tmp:
        # every round: each MLP, then the sinrl trainings compared with them
        trainers = {name: mlp_trainer(ppo) for name, ppo in sections.values()}
        trainers.update({algo: sinrl_trainer(algo, Path(tmp), overrides, args.threads)
                         for algo in args.algos})
        rounds = [{name: rate(train, args.steps) for name, train in trainers.items()}
                  for _ in range(args.rounds)]
    rates = {name: statistics.median(r[name] for r in rounds) for name in trainers}
    ratios = {name: statistics.median(r[name] / r[mlp_of.get(name, name)] for r in rounds)
              for name in trainers}
    result = {"env_steps_per_s": {k: round(v, 1) for k, v in rates.items()},
              "vs_sb3_mlp": {k: round(v, 3) for k, v in ratios.items()},
              "presets": presets, "mlp_of": mlp_of,
              "steps": args.steps, "rounds": args.rounds, "threads": args.threads,
              "config": overrides,
              "per_round": [{k: round(v, 1) for k, v in r.items()} for r in rounds]}
    print(train_markdown(result))
    return emit(result, args)


def train_markdown(result: dict) -> str:
    """The training-speed table: every model (the MLPs as ``sb3-mlp``), its preset, its
    rate and its ratio to the MLP with its PPO settings."""
    rows = ["| algorithm | preset | training env-steps/s | vs SB3 MlpPolicy (same settings) |",
            "|---|---|---:|---:|"]
    for name, preset in result["presets"].items():
        label = "sb3-mlp" if name in result["mlp_of"].values() else name
        rows.append(f"| {label} | {preset} | {result['env_steps_per_s'][name]:,.0f} | "
                    f"{result['vs_sb3_mlp'][name]:.2f}x |")
    return "\n".join(rows)


if __name__ == "__main__":
    main(sys.argv[1:])
