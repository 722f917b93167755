"""The approach registry: the one plug point of a navigation approach.

An :class:`Approach` says, as data, everything the rest of the package needs to know about
one way of driving the robot: its config sections and how they are resolved, how it trains
(or that it needs no training), how a saved ``policy.json`` becomes a policy, and what it can
do (act on observations or on the simulator state, a spiking path with an energy estimate).
``sinrl train``, ``load_policy``, ``evaluate``, ``sinrl energy`` and ``sinrl report`` read
these entries and nothing else; adding an approach is one :func:`register` call with its
own module and tests (``docs/extending.md``).

Registered here: the three PPO approaches of :mod:`sinrl.train.algorithms`, SARL, the ORCA
and social-force robots and the blind goal-seeker.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load_file

from sinrl.configs import check_choice, check_mapping, check_seed
from sinrl.envs.action import ActionConfig
from sinrl.envs.observation import LAYOUT, ObservationConfig
from sinrl.envs.reward import RewardConfig, reward_preset
from sinrl.export import export_netx, export_nir
from sinrl.plugins import declare
from sinrl.plugins import load as plugin_load
from sinrl.policies import ROBOT_MODELS, GoalSeekingPolicy, ModelBasedPolicy
from sinrl.policies.counting import dense_ops, spiking_ops
from sinrl.policies.sarl import SarlConfig, SarlPolicy, ValueNetwork
from sinrl.sim import SimConfig
from sinrl.sim.scenarios import SCENARIOS
from sinrl.snn.counting import OpCounts
from sinrl.train import checkpoints, runner, sarl
from sinrl.train.algorithms import ALGORITHMS, NAVIGATION, Algorithm
from sinrl.train.callbacks import Report
from sinrl.train.io import SPEC, WEIGHTS, read_spec, sha256_of
from sinrl.train.runs import run_folder, versions
from sinrl.train.threads import set_threads, thread_budget

#: a function that reads one config section of the overrides (``{}`` when absent)
Section = Callable[..., dict[str, Any]]
#: the preset every approach has: its defaults, the paper's settings
PAPER = "paper"


@dataclass(frozen=True)
class Approach:
    """One navigation approach.

    Attributes:
        name: the ``--algo`` / ``--model`` name.
        summary: one line for help texts and the docs.
        acts_on: ``"observation"`` (SB3's ``predict(obs)``) or ``"state"`` (plans on the
            simulator state with ``predict_state(state, sim_config)``).
        build: a spec (``policy.json``'s contents) -> a policy with untrained weights (or
            the named policy itself when there is nothing to train).
        sections: its own config sections, beside the common ``sim``, ``reward`` and ``obs``.
        configure: ``(section, n_envs) -> {name: resolved section}``: its sections with
            defaults filled in and validated; ``section(name, defaults)`` reads the overrides.
        train: ``(config, out, resume, progress, checkpoint_every, report) -> out``; ``None``
            when the approach needs no training. ``report(steps, score)``, when not ``None``,
            wants the training's progress now and then (goal % - collision %; a tuner prunes
            with it) and may raise to stop the run.
        module: ``policy -> torch module`` holding the saved weights (``None``: no weights).
        count_ops: ``(policy, obs (B, D)) -> OpCounts``: its operations per inference, from
            which ``sinrl energy`` and the report estimate its energy on every device
            (:mod:`sinrl.policies.counting`); ``None``: no estimate.
        exporters: ``format -> (policy, path, force) -> path``: the files ``sinrl export
            --format`` writes of it (:mod:`sinrl.export`); an exporter refuses a policy it
            cannot write with its reason.
        spec_keys: its own keys of ``policy.json`` beside the common ones
            (:data:`sinrl.train.io.SPEC_KEYS`); a saved policy with any other key is refused.
        training_sim: defaults of the ``sim`` section of its training runs, under the
            user's (the training distribution, e.g. a ``variation``; evaluation never
            sees them).
        presets: named sets of training settings, ``name -> {section: {key: value}}`` of its
            own sections, lying between the defaults and the user's overrides; ``paper``
            (the defaults themselves, the paper's settings) is always one of them. A config's
            ``preset`` key names one (``sinrl train --preset``).
        default_preset: the preset of a config that names none.
    """

    name: str
    summary: str
    acts_on: Literal["observation", "state"]
    build: Callable[[dict[str, Any]], Any]
    sections: tuple[str, ...] = ()
    configure: Callable[[Section, int | None], dict[str, Any]] | None = None
    train: Callable[..., Path] | None = None
    module: Callable[[Any], torch.nn.Module] | None = None
    count_ops: Callable[[Any, np.ndarray], OpCounts] | None = None
    exporters: Mapping[str, Callable[[Any, Path, bool], Path]] = field(default_factory=dict)
    training_sim: Mapping[str, Any] = field(default_factory=dict)
    spec_keys: tuple[str, ...] = ()
    presets: Mapping[str, Mapping[str, Mapping[str, Any]]] = field(
        default_factory=lambda: {PAPER: {}})
    default_preset: str = PAPER

    def __post_init__(self) -> None:
        if PAPER not in self.presets or self.presets[PAPER]:
            raise ValueError(f"{self.name}: presets need {PAPER!r}, the defaults themselves")
        check_choice(f"{self.name} default preset", self.default_preset, tuple(self.presets))
        for name, preset in self.presets.items():
            foreign = set(preset) - set(self.sections)
            if foreign:
                raise ValueError(f"{self.name} preset {name!r} sets {sorted(foreign)}, not "
                                 f"sections of its own ({', '.join(self.sections)})")

    @property
    def trainable(self) -> bool:
        return self.train is not None


APPROACHES: dict[str, Approach] = {}


def register(approach: Approach, replace: bool = False) -> Approach:
    """Add ``approach`` to the registry (``replace`` an entry of the same name)."""
    if approach.name in APPROACHES and not replace:
        raise ValueError(f"approach {approach.name!r} is already registered")
    if approach.acts_on not in ("observation", "state"):
        raise ValueError(f"acts_on must be 'observation' or 'state', got {approach.acts_on!r}")
    if approach.trainable and (approach.configure is None or approach.module is None):
        raise ValueError(f"trainable approach {approach.name!r} needs configure and module")
    APPROACHES[approach.name] = approach
    return approach


def unregister(name: str) -> None:
    """Remove an entry (tests that register a throwaway approach clean up with this)."""
    APPROACHES.pop(name, None)


def get_approach(name: str) -> Approach:
    """The registered approach ``name``; else a ``ValueError`` listing the valid names."""
    check_choice("approach", name, tuple(APPROACHES))
    return APPROACHES[name]


def trainable() -> tuple[str, ...]:
    """Names of the approaches ``sinrl train`` accepts."""
    return tuple(n for n, a in APPROACHES.items() if a.trainable)


def untrained() -> tuple[str, ...]:
    """Names of the approaches that are policies by name (no training, no files)."""
    return tuple(n for n, a in APPROACHES.items() if not a.trainable)


def export_formats() -> tuple[str, ...]:
    """Every format some registered approach exports (``sinrl export --format``)."""
    return tuple(sorted({fmt for a in APPROACHES.values() for fmt in a.exporters}))


def resolve_reward(settings: Mapping[str, Any]) -> RewardConfig:
    """The reward of a run: the preset ``settings["preset"]`` names (default ``paper``) with
    the other settings over it."""
    settings = dict(settings)
    base = reward_preset(settings.pop("preset", "paper")).to_dict()
    return RewardConfig.from_dict({**base, **settings})


def resolve_config(algo: str, scenario: str, seed: int, steps: int, n_envs: int | None,
                   human_model: str, overrides: Mapping[str, Any] | None,
                   threads: int | None = None, device: str = "cpu") -> dict[str, Any]:
    """Every setting of a run of approach ``algo``, validated; JSON-ready.

    ``device``: where a PPO approach's policy trains (``cpu``, the tested default, or a
    torch device such as ``cuda``; recorded only when it is not the CPU).

    ``overrides`` maps config sections (the common ``sim``, ``reward``, ``obs`` and the
    approach's own) to the settings that replace the defaults; unknown sections and keys
    and wrong types are ``ValueError`` naming them. Its ``preset`` key names the
    :attr:`Approach.presets` entry whose settings lie between the defaults and the overrides
    (default: the approach's ``default_preset``); the resolved config records it.
    """
    check_choice("algo", algo, trainable())
    check_choice("scenario", scenario, SCENARIOS)
    check_seed(seed)
    if isinstance(steps, bool) or not isinstance(steps, int) or steps <= 0:
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    approach = APPROACHES[algo]
    sections = {"sim", "reward", "obs", *approach.sections}
    overrides = dict(check_mapping(overrides or {}, "config"))
    preset_name = overrides.pop("preset", approach.default_preset)
    check_choice(f"{algo} preset", preset_name, tuple(approach.presets))
    preset = approach.presets[preset_name]
    unknown = set(overrides) - sections
    if unknown:
        raise ValueError(f"unknown config section(s) {sorted(unknown)} for {algo}; valid: "
                         f"{', '.join(sorted(sections | {'preset'}))}")

    def section(name: str, defaults: Mapping[str, Any] | None = None) -> dict[str, Any]:
        return {**(defaults or {}), **preset.get(name, {}),
                **check_mapping(overrides.get(name, {}), name)}

    sim = SimConfig.from_dict({**SimConfig(scenario=scenario, human_model=human_model).to_dict(),
                               **section("sim", approach.training_sim), "scenario": scenario})
    common = {"algo": algo, "scenario": scenario, "seed": seed, "steps": steps,
              "preset": preset_name, "threads": thread_budget(threads), "sim": sim.to_dict(),
              "reward": resolve_reward(section("reward")).to_dict(),
              "obs": asdict(ObservationConfig.from_dict(section("obs"))),
              "versions": versions()}
    if device != "cpu":
        if "ppo" not in approach.sections:
            raise ValueError(f"{algo} trains on the CPU only (--device is for the PPO approaches)")
        common["device"] = runner.check_device(device)
    return {**common, **approach.configure(section, n_envs)}


def train_run(config: dict[str, Any], out: str | Path, resume: bool = False,
              progress: bool = True, checkpoint_every: int | None = None,
              force: bool = False, report: Report | None = None) -> Path:
    """Train one run described by :func:`resolve_config` into ``out``; returns ``out``.

    A folder that already holds a run needs ``resume`` (continue) or ``force`` (start over).
    Checkpoints: every ``checkpoint_every`` steps, or by default whichever comes first of
    100k steps and 5 minutes; a resume loses at most that much.
    """
    checkpoints.interval(checkpoint_every)
    check_seed(config["seed"])
    approach = get_approach(config["algo"])
    if not approach.trainable:
        raise ValueError(f"{approach.name} needs no training")
    set_threads(config.get("threads") or thread_budget())
    with run_folder(out, resume, force) as folder:
        return approach.train(config, folder, resume, progress, checkpoint_every, report)


def load_policy(directory: str | Path) -> Any:
    """Rebuild a saved policy, or name one that needs no training (``orca``, ``sfm``,
    ``goal-seeker``).

    The policy carries ``spec`` (its ``policy.json``), ``approach`` (its registry entry),
    ``observation_config`` (the observation it was trained on) and ``action_config`` (how its
    actions become commands: a residual on a planner's, or direct), so
    ``evaluate(policy, ...)`` needs nothing else. Policies whose approach acts on observations have
    ``predict(obs, deterministic=True)``; the others plan on the simulator state with
    ``predict_state(state, sim_config)``.

    Raises:
        FileNotFoundError: no such directory or no saved model in it.
        ValueError: a corrupt or mismatched model file (the message says which).
    """
    if str(directory) in untrained() and not Path(directory).is_dir():
        approach = APPROACHES[str(directory)]
        policy = approach.build({"algo": approach.name})
        policy.spec = {"obs_config": {}, **(getattr(policy, "spec", None) or {}),
                       "algo": approach.name}  # the name it was asked by
        return _carry(policy, approach)
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise ValueError(f"--model {str(directory)!r} is a file; give the run folder that "
                         f"holds policy.json and model.safetensors, or one of "
                         f"{', '.join(untrained())}")
    if not directory.is_dir():
        raise FileNotFoundError(f"model directory {str(directory)!r} does not exist (give a "
                                f"run folder written by 'sinrl train', or one of "
                                f"{', '.join(untrained())})")
    spec_path, weights = directory / SPEC, directory / WEIGHTS
    for path in (spec_path, weights):
        if not path.exists():
            raise FileNotFoundError(f"{str(directory)!r} holds no saved policy: {path.name} is "
                                    "missing (train one with 'sinrl train')")
        if not path.is_file():
            raise ValueError(f"{path} is not a file (a folder of that name?)")
    spec = read_spec(spec_path, {n: APPROACHES[n].spec_keys for n in trainable()})
    approach = APPROACHES[spec["algo"]]
    if approach.acts_on == "observation" and "obs_config" not in spec:
        raise ValueError(f"{spec_path} needs obs_config, an object of observation settings "
                         f"(approach {approach.name} acts on observations)")
    layout = spec.get("observation_layout", LAYOUT)  # saved before layouts had names: v1
    if approach.acts_on == "observation" and layout != LAYOUT:
        raise ValueError(f"{spec_path} was trained on observation layout {layout!r}; this "
                         f"version builds {LAYOUT!r} (retrain it, or load it with the sinrl "
                         "that saved it)")
    if spec["sha256"] != sha256_of(weights):
        raise ValueError(f"{weights} does not match the hash in {SPEC}: the file is corrupt "
                         "or was replaced")
    try:
        state = load_file(str(weights))
    except (SafetensorError, OSError) as err:
        raise ValueError(f"{weights} is not a readable safetensors file: {err}") from err
    try:
        policy = approach.build(spec)
    except (ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{spec_path} does not describe a policy this version can build: "
                         f"{err}") from err
    module = approach.module(policy)
    expected = module.state_dict()
    missing, extra = set(expected) - set(state), set(state) - set(expected)
    wrong = [k for k in set(expected) & set(state) if expected[k].shape != state[k].shape]
    bad_type = sorted(k for k in set(expected) & set(state)
                      if state[k].dtype != expected[k].dtype)
    if bad_type:
        raise ValueError(f"{weights}: {bad_type[0]} holds {state[bad_type[0]].dtype}, the "
                         f"policy needs {expected[bad_type[0]].dtype}")
    not_finite = sorted(k for k, v in state.items() if v.is_floating_point()
                        and not torch.isfinite(v).all())
    if not_finite:
        raise ValueError(f"{weights}: {', '.join(not_finite[:3])} hold NaN or infinity")
    if missing or extra or wrong:
        raise ValueError(f"{weights} does not fit the policy of {SPEC} (algo "
                         f"{spec['algo']!r}): missing {sorted(missing)[:5]}, unexpected "
                         f"{sorted(extra)[:5]}, wrong shapes {sorted(wrong)[:5]}")
    module.load_state_dict(state)
    policy.spec = spec
    return _carry(policy, approach)


def _carry(policy: Any, approach: Approach) -> Any:
    """``policy`` with its registry entry, observation and action settings attached."""
    policy.approach = approach
    policy.observation_config = ObservationConfig.from_dict(policy.spec.get("obs_config") or {})
    policy.action_config = ActionConfig.from_dict(policy.spec.get("action"))
    return policy


def _sarl_sections(section: Section, n_envs: int | None) -> dict[str, Any]:
    train = section("sarl_train")
    if n_envs is not None:
        train["n_envs"] = n_envs
    return {"sarl": SarlConfig.from_dict(section("sarl")).to_dict(),
            "sarl_train": asdict(sarl.SarlTrainConfig.from_dict(train))}


def _build_sarl(spec: dict[str, Any]) -> SarlPolicy:
    network = ValueNetwork(SarlConfig.from_dict(spec.get("sarl", {})))
    network.eval()
    return SarlPolicy(network, RewardConfig.from_dict(spec.get("reward", {})), spec)


def register_ppo(algo: Algorithm, count_ops: Callable[[Any, np.ndarray], OpCounts] | None = None,
                 exporters: Mapping[str, Callable[[Any, Path, bool], Path]] | None = None,
                 replace: bool = False) -> Approach:
    """Register a PPO variant: its :class:`~sinrl.train.algorithms.Algorithm` (policy class,
    settings, PPO defaults) and the approach entry that trains, loads, counts and exports it
    as every PPO approach is (``docs/extending.md``)."""
    if algo.name in APPROACHES and not replace:
        raise ValueError(f"approach {algo.name!r} is already registered")
    ALGORITHMS[algo.name] = algo
    return register(Approach(
        algo.name, algo.summary, "observation", runner.build_ppo_policy,
        sections=("ppo", "policy", "imitation", "curriculum", "mix", "constraint", "action"),
        configure=runner.ppo_sections(algo), train=runner.train_ppo,
        module=lambda policy: policy, count_ops=count_ops, exporters=dict(exporters or {}),
        training_sim={"variation": NAVIGATION}, spec_keys=("ppo", "policy", "action"),
        presets={PAPER: {}, **algo.presets}, default_preset=algo.default_preset), replace)


SPIKING_EXPORTS = {"netx": export_netx, "nir": export_nir}
for _name, _count, _exports in (("spiking-ppo-sd", spiking_ops, SPIKING_EXPORTS),
                                ("spiking-ppo-cuba", spiking_ops, SPIKING_EXPORTS),
                                ("si-ppo", dense_ops, {})):
    register_ppo(ALGORITHMS[_name], _count, _exports)
register(Approach("sarl", "SARL: attention value network, ORCA imitation, one-step lookahead",
                  "state", _build_sarl, sections=("sarl", "sarl_train"),
                  configure=_sarl_sections, train=sarl.train_sarl,
                  module=lambda policy: policy.network,
                  spec_keys=("sarl", "sarl_train", "reward", "il_losses", "selected_step",
                             "validation")))
for _model in ROBOT_MODELS:
    register(Approach(_model, f"the {_model.upper()} robot (model-based, reads the "
                      "simulator state; no training)", "state",
                      lambda spec, model=_model: ModelBasedPolicy(model)))
register(Approach("goal-seeker", "the blind goal-seeker: drives straight to its goal, "
                  "ignoring every human (the canary of a saturated benchmark)",
                  "observation", lambda spec: GoalSeekingPolicy()))


#: the Python entry-point group of third-party approaches: each entry point names a module
#: (imported: its import registers) or a callable returning an :class:`Approach`
PLUGIN_GROUP = "sinrl.approaches"


def load_plugins() -> list[str]:
    """Import every installed plug-in of :data:`PLUGIN_GROUP` not loaded yet (``import
    sinrl`` does it once, :func:`sinrl.plugins.load`); returns the names loaded now."""
    return plugin_load(PLUGIN_GROUP)


def _register_new(approach: Approach) -> None:
    if approach.name not in APPROACHES:
        register(approach)


_PLUGINS = declare(PLUGIN_GROUP, Approach, _register_new).loaded
