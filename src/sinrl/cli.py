"""The ``sinrl`` command line: argument parsing only; the work is done by the rooms below."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from safetensors import SafetensorError

from sinrl.configs import MAX_SEED, check_mapping, check_seed
from sinrl.eval.energy import add_devices_file
from sinrl.eval.suite import SUITES
from sinrl.files import read_json
from sinrl.pipelines import demo, report, reproduce, scripted_demo
from sinrl.pipelines.demo import DEMO_STEPS
from sinrl.pipelines.executors import EXECUTORS
from sinrl.pipelines.model import (
    energy_of_model,
    evaluate_model,
    evaluate_suite_model,
    export_model,
    render_model,
    train_seeds,
)
from sinrl.pipelines.tune import PRUNERS, tune
from sinrl.sim import SCENARIOS, SimConfig
from sinrl.sim.awareness import AWARENESS_PRESETS
from sinrl.sim.config import with_overrides
from sinrl.sim.motion import MOTION_MODELS
from sinrl.train import get_approach, parse_seeds, trainable, untrained
from sinrl.train.approaches import APPROACHES, export_formats
from sinrl.train.threads import set_threads, thread_budget

DEVICES_HELP = ("JSON files of more devices for the energy estimate, in devices.json's "
                "format ({\"devices\": {name: {kind, synop, neuron}}}; docs/extending.md)")
#: what --force does for the commands that write into an output folder (docs/runs.md)
FORCE_HELP = ("replace the files another sinrl command wrote in --out (never a file sinrl "
              "did not write)")

def parse_assignments(items: list[str] | None) -> dict[str, object]:
    """``["n_agents=16", "human_model=sfm"]`` -> ``{"n_agents": 16, "human_model": "sfm"}``:
    each value is read as JSON (numbers, lists, objects, true/false) or kept as text."""
    values: dict[str, object] = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--sim takes KEY=VALUE (e.g. n_agents=16), got {item!r}")
        if key.strip() in values:
            raise ValueError(f"--sim sets {key.strip()} twice; give each setting once")
        try:
            values[key.strip()] = json.loads(text)
        except json.JSONDecodeError:
            values[key.strip()] = text
    return values


def sim_config(args: argparse.Namespace, scenario: str,
               base: dict[str, object] | None = None) -> SimConfig:
    """The simulator of a command: the scenario's defaults, then ``base`` (a config file's
    ``sim`` section), then ``--human-model`` and ``--awareness`` when given, then every
    ``--sim KEY=VALUE``."""
    overrides = parse_assignments(getattr(args, "sim", None))
    if "scenario" in overrides:
        raise ValueError("--sim cannot set the scenario; use --scenario")
    flags = {"human_model": args.human_model, "awareness": getattr(args, "awareness", None)}
    for key, value in flags.items():
        if value is not None and key in overrides:
            flag = "--" + key.replace("_", "-")
            raise ValueError(f"{flag} {value} and --sim {key}={overrides[key]} both set the "
                             f"{key.replace('_', ' ')}; give it once")
    base = check_mapping(base or {}, "sim")
    if base.get("scenario", scenario) != scenario:
        raise ValueError(f"the config's sim.scenario {base['scenario']!r} differs from "
                         f"--scenario {scenario!r}; give the scenario once, with --scenario")
    config = SimConfig.from_dict({**SimConfig(scenario=scenario).to_dict(), **base,
                                  "scenario": scenario})
    return with_overrides(config, {**{k: v for k, v in flags.items() if v is not None},
                                   **overrides})


def _demo(args: argparse.Namespace) -> int:
    """Train a small Spiking-PPO-SD, evaluate, render and estimate its energy (or, with
    ``--scripted``, run a goal-seeking robot)."""
    if args.scripted:
        scripted_demo(args.out, sim_config(args, args.scenario), args.seed)
        return 0
    overrides = read_config(args.config, args.preset)
    sim = sim_config(args, args.scenario, overrides.get("sim"))
    result = demo(args.out, sim, args.seed, args.steps, args.episodes, overrides,
                  args.threads, progress=not args.no_progress, ready=args.ready,
                  started=args.started_at)
    metrics, energy = result["metrics"], result["energy"]
    print(f"goal {metrics['goal_rate']:.1f} %, collisions {metrics['collision_rate']:.1f} %; "
          f"Loihi {energy['devices']['loihi']['energy_uj_mean']:.2f} µJ per inference; "
          f"wrote {Path(args.out) / 'results.md'}")
    return 0


def read_config(path: str | None, preset: str | None = None) -> dict:
    """The overrides of a ``--config`` JSON file (none without one), with ``preset`` (the
    ``--preset`` flag) as its ``preset`` key."""
    data: dict = {}
    if path:
        if not Path(path).exists():
            raise FileNotFoundError(f"config file {path} does not exist")
        data = dict(check_mapping(read_json(path, f"config file {path}"), "config"))
    if preset is not None:
        if data.get("preset", preset) != preset:
            raise ValueError(f"--preset {preset} and the config file's preset "
                             f"{data['preset']!r} differ; give one of them")
        data["preset"] = preset
    return data


def _add_preset_arg(parser: argparse.ArgumentParser) -> None:
    own = "; ".join(f"{n}: {', '.join(p for p in a.presets if p != 'paper')}, default "
                    f"{a.default_preset}" for n, a in APPROACHES.items() if len(a.presets) > 1)
    parser.add_argument("--preset", help="named training settings under --config: paper (the "
                                         f"paper's) or an approach's own ({own})")


def training_sim(args: argparse.Namespace, algo: str, overrides: dict) -> SimConfig:
    """The simulator of a training: the approach's training distribution (its
    ``training_sim``), then the config file's ``sim`` section and the flags over it."""
    base = {**get_approach(algo).training_sim, **check_mapping(overrides.get("sim", {}), "sim")}
    return sim_config(args, args.scenario, base)


def _train(args: argparse.Namespace) -> int:
    overrides = read_config(args.config, args.preset)
    if args.address and args.executor == "local":
        raise ValueError(f"--address {args.address} joins a Ray cluster; it needs --executor "
                         "ray (the local executor trains here)")
    if args.seeds and args.seed is not None:
        raise ValueError(f"--seed {args.seed} and --seeds {args.seeds} both choose the seeds; "
                         "give one of them")
    seeds = parse_seeds(args.seeds) if args.seeds else [args.seed or 0]
    train_seeds(args.algo, args.scenario, seeds, args.steps, args.out,
                training_sim(args, args.algo, overrides), overrides, args.n_envs,
                args.threads, one_folder=not args.seeds, resume=args.resume, force=args.force,
                checkpoint_every=args.checkpoint_every, progress=not args.no_progress,
                executor=args.executor, address=args.address, cpus_per_run=args.cpus_per_run,
                device=args.device)
    return 0


def _eval(args: argparse.Namespace) -> int:
    if args.suite:
        if args.scenario:
            raise ValueError("--suite sets the scenarios itself; leave --scenario out")
        results = evaluate_suite_model(args.model, args.suite, sim_config(args, "circle_crossing"),
                                       args.episodes, args.seed, args.out, args.n_envs,
                                       progress=not args.no_progress, force=args.force)
        for name, cells in results.items():
            print(f"{name}: " + ", ".join(f"{c} {m['goal_rate']:.1f} %"
                                          for c, m in cells.items()))
        print(f"wrote {Path(args.out) / 'suite.md'}")
        return 0
    if not args.scenario:
        raise ValueError(f"eval needs --scenario ({', '.join(SCENARIOS)}) or --suite "
                         f"({', '.join(SUITES)})")
    metrics = evaluate_model(args.model, sim_config(args, args.scenario), args.episodes,
                             args.seed, args.out, args.n_envs, progress=not args.no_progress,
                             force=args.force)
    print(json.dumps({k: metrics[k] for k in ("goal_rate", "collision_rate", "timeout_rate",
                                              "pv", "dr_mean", "dr_std")}))
    return 0


def _add_devices(files: list[str] | None) -> None:
    for path in files or ():
        add_devices_file(path)


def _energy(args: argparse.Namespace) -> int:
    _add_devices(args.devices)
    report = energy_of_model(args.model, sim_config(args, args.scenario), args.episodes,
                             args.seed, args.out, args.n_envs, progress=not args.no_progress,
                             force=args.force)
    for name, d in report["devices"].items():
        print(f"{name:>11}: {d['energy_uj_mean']:10.3f} ± {d['energy_uj_std']:.3f} µJ")
    return 0


def _render(args: argparse.Namespace) -> int:
    path = render_model(args.model, sim_config(args, args.scenario), args.seed, args.out,
                        args.video, args.force)
    print(f"wrote {path}")
    return 0


def _tune(args: argparse.Namespace) -> int:
    overrides = read_config(args.config, args.preset)
    sim = training_sim(args, args.algo, overrides)
    best = tune(args.algo, args.scenario, args.trials, args.study, args.out, args.budget, sim,
                args.storage, args.space, overrides, args.episodes, args.seed, args.pruner,
                args.heartbeat, args.threads, progress=not args.no_progress, seeds=args.seeds)
    print(f"wrote {best} (sinrl train --config {best} ...)")
    return 0


def _export(args: argparse.Namespace) -> int:
    print(f"wrote {export_model(args.model, args.format, args.out, args.force)}")
    return 0


def _report(args: argparse.Namespace) -> int:
    _add_devices(args.devices)
    path = report(args.runs, args.out, args.episodes, args.seed, progress=not args.no_progress,
                  baselines=args.baselines, awareness=args.awareness,
                  robustness=not args.no_robustness, robustness_on=args.robustness_on,
                  jobs=args.jobs, reference_cache=args.reference_cache)
    print(f"wrote {path}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    path = reproduce(args.budget, args.out, not args.no_progress, args.executor, args.address,
                     args.cpus_per_run)
    print(f"wrote {path}")
    return 0


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def _seed(text: str) -> int:
    try:
        return check_seed(int(text))
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, {MAX_SEED}), got "
                                         f"{text!r}") from err


MODEL_HELP = f"a run folder written by 'sinrl train', or one of {', '.join(untrained())}"


def _add_human_args(parser: argparse.ArgumentParser, sim: bool = True
                    ) -> argparse.ArgumentParser:
    """How the humans behave: motion model, awareness preset, any simulator setting."""
    parser.add_argument("--human-model", choices=tuple(MOTION_MODELS),
                        help="the humans' motion model (default: orca)")
    parser.add_argument("--awareness", choices=list(AWARENESS_PRESETS),
                        help="how much the humans yield to the robot (default: mixed)")
    if sim:
        parser.add_argument("--sim", nargs="+", action="extend", metavar="KEY=VALUE",
                            help="any simulator setting on top of the scenario, e.g. "
                                 "n_agents=16 orca.time_horizon=3 (values read as JSON)")
    return parser


def _add_episode_args(parser: argparse.ArgumentParser, scenario_required: bool = True
                      ) -> argparse.ArgumentParser:
    """The arguments of every command that runs a trained policy for some episodes."""
    parser.add_argument("--model", required=True, help=MODEL_HELP)
    parser.add_argument("--scenario", required=scenario_required, choices=SCENARIOS)
    parser.add_argument("--episodes", type=_positive_int, default=200)
    parser.add_argument("--seed", type=_seed, default=0)
    parser.add_argument("--out", required=True)
    parser.add_argument("--n-envs", type=_positive_int, default=16)
    parser.add_argument("--no-progress", action="store_true")
    return _add_human_args(parser)


def _add_executor_args(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Where the runs execute: here one after the other, or as Ray tasks."""
    parser.add_argument("--executor", choices=list(EXECUTORS), default="local",
                        help="local: here, one run after the other (default); ray: one Ray "
                             "task per run (pip install 'sinrl[cluster]')")
    parser.add_argument("--address", help="ray: the cluster to join ('auto': the one "
                                          "'ray start' runs here; default: start a local one)")
    parser.add_argument("--cpus-per-run", type=_positive_int, default=1, metavar="K",
                        help="ray: CPUs each run reserves, also its thread budget (default 1)")
    return parser


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sinrl", description=__doc__)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--threads", type=_positive_int, metavar="N",
                        help="threads for numba, OpenMP and torch together (default: "
                             "SINRL_THREADS, else the CPUs this process may use)")
    sub = parser.add_subparsers(dest="command", required=True)

    def command(name: str, **kwargs) -> argparse.ArgumentParser:
        return sub.add_parser(name, parents=[common], **kwargs)

    demo = command("demo", help="train a small Spiking-PPO-SD, evaluate, render and "
                                       "estimate its energy under --out")
    demo.add_argument("--out", default="runs/demo")
    demo.add_argument("--scenario", default="circle_crossing", choices=SCENARIOS)
    _add_human_args(demo)
    demo.add_argument("--seed", type=_seed, default=0)
    demo.add_argument("--steps", type=_positive_int, default=DEMO_STEPS)
    demo.add_argument("--episodes", type=_positive_int, default=200)
    demo.add_argument("--config", help="JSON file overriding ppo/sim/reward/obs/policy/"
                                        "imitation/curriculum of the training")
    _add_preset_arg(demo)
    demo.add_argument("--scripted", action="store_true",
                      help="only run a goal-seeking robot and draw its trajectory")
    demo.add_argument("--no-progress", action="store_true")
    demo.add_argument("--ready", metavar="MODEL",
                      help="a shipped trained run evaluated and drawn first, in seconds "
                           "(into OUT/ready), before the demo trains its own ('make demo': "
                           "docs/results/spiking-ppo-sd)")
    demo.add_argument("--started-at", type=float, metavar="UNIX_TIME",
                      help="when the whole command began (make demo: before installing), "
                           "so that results.md says the time in all")
    demo.set_defaults(func=_demo)

    train = command("train", help="train a policy (PPO algorithms or SARL)")
    train.add_argument("--algo", required=True, choices=list(trainable()))
    train.add_argument("--scenario", required=True, choices=SCENARIOS)
    train.add_argument("--seed", type=_seed, help="the seed (default 0; or --seeds)")
    train.add_argument("--seeds", help="several seeds one after another, e.g. 0-9 or 1,3")
    train.add_argument("--steps", type=_positive_int, required=True)
    train.add_argument("--out", required=True)
    train.add_argument("--n-envs", type=_positive_int)
    train.add_argument("--config", help="JSON file overriding ppo/sim/reward/obs/policy/"
                                         "imitation/curriculum (sarl: sarl/sarl_train/...)")
    _add_preset_arg(train)
    _add_human_args(train)
    train.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    train.add_argument("--checkpoint-every", type=_positive_int, metavar="STEPS",
                       help="steps between checkpoints (default: whichever comes first of "
                            "100,000 steps and 5 minutes)")
    train.add_argument("--force", action="store_true",
                       help="start over in a folder that holds a run (deletes its run files)")
    train.add_argument("--no-progress", action="store_true")
    _add_executor_args(train)
    train.add_argument("--device", default="cpu",
                       help="where a PPO policy trains: cpu (default, tested) or a torch "
                            "device such as cuda (the spiking neurons then run their PyTorch "
                            "kernels)")
    train.set_defaults(func=_train)

    ev = _add_episode_args(command("eval", help="evaluate a trained policy on a scenario, "
                                                "or on every condition of a suite"),
                           scenario_required=False)
    ev.add_argument("--suite", choices=list(SUITES),
                    help="conditions no training scenario shows (docs/generalization.md), "
                         "beside the goal-seeker and the ORCA robot; instead of --scenario")
    ev.add_argument("--force", action="store_true", help=FORCE_HELP)
    ev.set_defaults(func=_eval)

    en = _add_episode_args(command(
        "energy", help="energy per inference of a trained policy on every device of "
                   "devices.json (the paper's six, and any added there)"))
    en.add_argument("--force", action="store_true", help=FORCE_HELP)
    en.add_argument("--devices", nargs="+", metavar="FILE", help=DEVICES_HELP)
    en.set_defaults(func=_energy)

    re_ = command("render", help="trajectory figure (PNG/PDF) or animation (GIF/MP4)")
    re_.add_argument("--model", required=True, help=MODEL_HELP)
    re_.add_argument("--scenario", required=True, choices=SCENARIOS)
    re_.add_argument("--seed", type=_seed, default=0)
    re_.add_argument("--out", required=True, help="file: .png/.pdf, or .gif/.mp4 with --video")
    re_.add_argument("--video", action="store_true")
    re_.add_argument("--force", action="store_true", help="replace an existing file")
    _add_human_args(re_)
    re_.set_defaults(func=_render)

    tu = command("tune", help="hyperparameter search with Optuna (several processes may "
                              "share one study)")
    tu.add_argument("--algo", required=True, choices=list(trainable()))
    tu.add_argument("--scenario", required=True, choices=SCENARIOS)
    tu.add_argument("--trials", type=_positive_int, required=True,
                    help="finished trials the study should hold (all workers together)")
    tu.add_argument("--study", required=True, help="study name; workers with the same name "
                                                     "and storage share it")
    tu.add_argument("--storage", help="SQLAlchemy URL (postgresql://...), or a journal file "
                                      "(*.log); default: sqlite file OUT/study.db")
    tu.add_argument("--out", required=True)
    tu.add_argument("--budget", type=_positive_int, default=500_000,
                    help="training steps per trial (default 500,000)")
    tu.add_argument("--space", help="search space JSON (default: the packaged one)")
    tu.add_argument("--config", help="JSON file of settings every trial starts from")
    _add_preset_arg(tu)
    tu.add_argument("--episodes", type=_positive_int, default=100,
                    help="scoring episodes per trial (their own seeds)")
    tu.add_argument("--seed", type=_seed, default=0)
    tu.add_argument("--seeds", type=_positive_int, default=1,
                    help="training runs per trial, seeds SEED..SEED+K-1; the trial scores "
                         "its worst (default 1)")
    tu.add_argument("--pruner", choices=list(PRUNERS), default="median")
    tu.add_argument("--heartbeat", type=_positive_int, default=60, metavar="SECONDS",
                    help="a killed worker's trial is failed after 2x this (database storage)")
    _add_human_args(tu)
    tu.add_argument("--no-progress", action="store_true")
    tu.set_defaults(func=_tune)

    ex = command("export", help="the trained spiking path for neuromorphic hardware: lava-dl "
                                "netx HDF5 (SD, CUBA) or NIR (CUBA)")
    ex.add_argument("--model", required=True, help="a run folder of spiking-ppo-sd or "
                                                   "spiking-ppo-cuba")
    ex.add_argument("--format", required=True, choices=export_formats())
    ex.add_argument("--out", required=True, help="the file to write (.net / .nir)")
    ex.add_argument("--force", action="store_true", help="overwrite an existing file")
    ex.set_defaults(func=_export)

    rp = command("report", help="evaluate all runs on all scenarios; tables, figures")
    rp.add_argument("runs", help="folder holding trained runs (searched recursively)")
    rp.add_argument("--out", required=True)
    rp.add_argument("--episodes", type=_positive_int, default=200)
    rp.add_argument("--seed", type=_seed, default=0)
    rp.add_argument("--baselines", nargs="*", default=list(untrained()), choices=untrained(),
                    help="untrained reference policies evaluated beside the runs (default: "
                         f"{' '.join(untrained())}; none with an empty list)")
    rp.add_argument("--awareness", choices=list(AWARENESS_PRESETS), default="mixed",
                    help="the humans of the cross-validation table (default: mixed)")
    rp.add_argument("--no-robustness", action="store_true",
                    help="skip the awareness presets x scenarios table, the density sweep "
                         "and the generalization suite")
    rp.add_argument("--robustness-on", nargs="+", choices=list(SCENARIOS), metavar="SCENARIO",
                    help="only the runs trained on these scenarios (and the references) in "
                         "the robustness table, the density sweep and the suite (default: "
                         f"every run; choices: {' '.join(SCENARIOS)})")
    rp.add_argument("--jobs", type=_positive_int, default=1,
                    help="worker processes evaluating the cells, one thread each (the "
                         "numbers do not depend on it; default 1)")
    rp.add_argument("--reference-cache", metavar="DIR",
                    help="kept evaluations of the reference policies (a report's "
                         "eval_cache, copied elsewhere), read where the report's own cache "
                         "lacks a cell")
    rp.add_argument("--devices", nargs="+", metavar="FILE", help=DEVICES_HELP)
    rp.add_argument("--no-progress", action="store_true")
    rp.set_defaults(func=_report)

    rr = command("reproduce", help="train the paper's grid, then report")
    rr.add_argument("--budget", required=True, choices=["smoke", "full"])
    rr.add_argument("--out", default="runs/reproduce")
    rr.add_argument("--no-progress", action="store_true")
    _add_executor_args(rr)
    rr.set_defaults(func=_reproduce)
    return parser


def _message(err: Exception) -> str:
    """One line for an error: an OS error's reason and the path it concerns."""
    if isinstance(err, OSError) and err.strerror:
        where = str(err.filename or "")
        return err.strerror if where in err.strerror else f"{err.strerror}: {where}"
    return str(err)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        set_threads(thread_budget(args.threads))
        return args.func(args)
    except (ValueError, FileNotFoundError) as err:
        parser.exit(2, f"sinrl {args.command}: error: {_message(err)}\n")
    except FloatingPointError as err:  # a run that diverged: not bad input, no traceback
        parser.exit(1, f"sinrl {args.command}: error: {err}\n")
    except (OSError, SafetensorError) as err:  # permissions, a file for a folder, a full disk
        parser.exit(1, f"sinrl {args.command}: error: {_message(err)}\n")
    except MemoryError as err:
        parser.exit(1, f"sinrl {args.command}: error: not enough memory ({err}); ask for "
                       "fewer envs, agents, episodes or steps\n")


if __name__ == "__main__":
    sys.exit(main())
