"""The algorithm registry: name -> policy class, policy arguments and PPO hyperparameters.

Defaults are the paper's (Table "PPO Hyperparameters"); where it is silent, and the initial
policy every PPO approach starts from (an action bias toward the goal, a small log-std, then
imitation of the cautious ORCA robot), the choices and their measurements are in
``docs/design.md`` (The approaches) and ``docs/training.md``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from stable_baselines3.common.policies import ActorCriticPolicy

from sinrl.configs import check_choice, check_keys, check_range, check_types, describe, fits
from sinrl.policies import LSTMFeaturesExtractor, SIPPOPolicy, SpikingActorCriticPolicy
from sinrl.snn.config import SNNConfig
from sinrl.snn.sd_path import PRECISIONS

#: the training distribution of the PPO approaches: half the episodes the scenario's own, half
#: varied as the generalization suite probes (``docs/generalization.md``)
NAVIGATION = {"share": 0.5, "crowd": [0.0, 1.0], "heading": [0.0, 3.141592653589793],
              "human_speed": [0.5, 1.3], "standing": 0.2, "alone": 0.25}

#: Spiking-PPO-CUBA's network: graded spikes, thresholds of 1/16, decays of 1 and a surrogate
#: with the graded forward's slope (why: ``docs/training.md``, "The CUBA network that PPO
#: improves")
CUBA_LAYER = {"threshold": 1 / 16, "tau_grad": 0.01, "scale_grad": 10.0, "current_decay": 1.0,
              "voltage_decay": 1.0}
CUBA_SNN = {"neuron": "cuba", "fixed_point": True, "graded_spike": True,
            "sfe": dict(CUBA_LAYER), "san": dict(CUBA_LAYER)}

#: the action's size (speed, turn), and what one run may ask of this machine's memory
ACTION_DIM = 2
MAX_ENVS = 10_000
MAX_ROLLOUT = 10_000_000
MAX_WIDTH = 4096

#: weight of the bounds loss on the action mean (PD, :mod:`sinrl.policies.bounds`)
BOUNDS_COEF = 10.0


@dataclass(frozen=True)
class LinearDecay:
    """A learning rate falling linearly from ``start`` to ``start * final`` over the run (an
    SB3 schedule: called with the progress remaining, 1 at the first update, 0 at the end;
    SB3 counts it over the run's whole ``steps``, so a resumed run continues the same line)."""

    start: float
    final: float

    def __call__(self, progress_remaining: float) -> float:
        return self.start * (self.final + (1.0 - self.final) * progress_remaining)


@dataclass(frozen=True)
class PPOConfig:
    """PPO hyperparameters (SB3 names), and ``lr_final_fraction``: where the learning rate
    ends, as a fraction of ``learning_rate`` (1: constant, the paper's; below: a linear decay,
    :class:`LinearDecay`). ``update_precision``: the dtype of the SD update's backward
    products (``float32``, the default; ``bfloat16``: faster on CPUs with AVX512-BF16, the
    forward and the saved policy unchanged, :func:`sinrl.snn.sd_path.backward_precision`)."""

    learning_rate: float = 2e-4
    lr_final_fraction: float = 1.0
    n_steps: int = 256
    batch_size: int = 256
    n_epochs: int = 4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.1
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    target_kl: float | None = None
    n_envs: int = 16
    log_std_init: tuple[float, ...] = (-1.0, -3.0)
    action_bias_init: tuple[float, ...] = (1.0, 0.0)
    bounds_coef: float = BOUNDS_COEF
    update_precision: str = "float32"

    def __post_init__(self) -> None:
        check_types(self, "ppo")
        check_choice("ppo.update_precision", self.update_precision, tuple(PRECISIONS))
        check_range("ppo.learning_rate", self.learning_rate, 0.0, 1.0, low_open=True)
        check_range("ppo.lr_final_fraction", self.lr_final_fraction, 0.0, 1.0)
        for name, high in (("n_steps", 100_000), ("batch_size", 1_000_000), ("n_epochs", 1000),
                           ("n_envs", MAX_ENVS)):
            check_range(f"ppo.{name}", getattr(self, name), 1, high)
        if self.n_steps * self.n_envs > MAX_ROLLOUT:
            raise ValueError(f"ppo.n_steps x ppo.n_envs = {self.n_steps * self.n_envs:,} "
                             f"steps per rollout; at most {MAX_ROLLOUT:,} fit in memory")
        if not 2 <= self.batch_size <= self.n_steps * self.n_envs:
            raise ValueError(f"ppo.batch_size {self.batch_size:,} must be from 2 (advantages are "
                             "normalized over a minibatch) to the rollout's "
                             f"ppo.n_steps x ppo.n_envs = {self.n_steps * self.n_envs:,} steps")
        check_range("ppo.gamma", self.gamma, 0.0, 1.0)
        check_range("ppo.gae_lambda", self.gae_lambda, 0.0, 1.0)
        check_range("ppo.clip_range", self.clip_range, 0.0, low_open=True)
        check_range("ppo.ent_coef", self.ent_coef, 0.0)
        check_range("ppo.vf_coef", self.vf_coef, 0.0)
        check_range("ppo.max_grad_norm", self.max_grad_norm, 0.0, low_open=True)
        check_range("ppo.bounds_coef", self.bounds_coef, 0.0)
        for name, size in (("log_std_init", (1, ACTION_DIM)), ("action_bias_init", (ACTION_DIM,))):
            values = getattr(self, name)
            if len(values) not in size:
                raise ValueError(f"ppo.{name} needs {' or '.join(map(str, size))} values (one "
                                 f"per action dimension), got {list(values)!r}")
            for k, v in enumerate(values):
                check_range(f"ppo.{name}[{k}]", v, -20.0, 20.0)
        if self.target_kl is not None:
            check_range("ppo.target_kl", self.target_kl, 0.0, low_open=True)

    def sb3_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for ``stable_baselines3.PPO``."""
        d = asdict(self)
        for key in ("n_envs", "log_std_init", "action_bias_init", "bounds_coef",
                    "lr_final_fraction", "update_precision"):
            d.pop(key)
        if self.lr_final_fraction < 1.0:
            d["learning_rate"] = LinearDecay(self.learning_rate, self.lr_final_fraction)
        return d


def spiking_kwargs(kw: dict[str, Any], obs_config: dict[str, Any]) -> dict[str, Any]:
    """The spiking policies' own SB3 ``policy_kwargs`` from their ``policy`` section."""
    return {"obs_config": obs_config, "snn_config": kw["snn_config"],
            "critic_arch": kw["critic_arch"]}


def lstm_kwargs(kw: dict[str, Any], obs_config: dict[str, Any]) -> dict[str, Any]:
    """SI-PPO's own SB3 ``policy_kwargs`` from its ``policy`` section."""
    return {"features_extractor_class": LSTMFeaturesExtractor,
            "features_extractor_kwargs": {"obs_config": obs_config,
                                          "hidden_size": kw["lstm_hidden"]},
            "net_arch": kw["net_arch"]}


#: the type of every ``policy`` setting of the built-in PPO variants
POLICY_TYPES: dict[str, Any] = {"snn_config": dict, "critic_arch": tuple[int, ...],
                                "lstm_hidden": int, "net_arch": dict[str, Any]}


@dataclass(frozen=True)
class Algorithm:
    """One PPO variant: ``policy`` class, JSON-able ``policy_kwargs`` (its ``policy`` section's
    defaults), PPO defaults, the defaults of the imitation that gives the initial policy
    (:mod:`sinrl.train.imitation`) and of the awareness curriculum
    (:mod:`sinrl.train.curriculum`).

    ``kwargs(settings, obs_config)`` turns the resolved ``policy`` section into the policy
    class's own SB3 ``policy_kwargs`` (beside the common log-std, action bias and bounds);
    ``types`` gives each ``policy`` setting's type and ``check(settings)`` refuses bad values
    (both before training). ``presets``: named settings beside ``paper`` (the defaults), and
    ``default_preset`` the one a run gets when its config names none
    (:attr:`sinrl.train.approaches.Approach.presets`). Its approach
    entry (:func:`sinrl.train.approaches.register_ppo`) adds what it can do: its energy
    counter and its exporters.
    """

    name: str
    summary: str
    policy: type[ActorCriticPolicy]
    policy_kwargs: dict[str, Any]
    ppo: PPOConfig
    kwargs: Callable[[dict[str, Any], dict[str, Any]], dict[str, Any]] = spiking_kwargs
    types: Mapping[str, Any] = field(default_factory=lambda: dict(POLICY_TYPES))
    check: Callable[[dict[str, Any]], None] | None = None
    curriculum: dict[str, Any] = field(default_factory=dict)
    imitation: dict[str, Any] = field(default_factory=dict)
    presets: Mapping[str, Mapping[str, Mapping[str, Any]]] = field(default_factory=dict)
    default_preset: str = "paper"


#: every PPO approach starts from an imitation of the cautious ORCA robot (PD, measured:
#: ``docs/training.md``)
def check_builtin_policy(kwargs: dict[str, Any]) -> None:
    """The ranges of the built-in variants' ``policy`` settings (their types checked)."""
    for width in kwargs.get("critic_arch", ()):
        check_range("policy.critic_arch widths", width, 1, MAX_WIDTH)
    if "lstm_hidden" in kwargs:
        check_range("policy.lstm_hidden", kwargs["lstm_hidden"], 1, MAX_WIDTH)
    if "snn_config" in kwargs:
        SNNConfig.from_dict(kwargs["snn_config"])
    for head, sizes in kwargs.get("net_arch", {}).items():
        if head not in ("pi", "vf") or not fits(sizes, tuple[int, ...]) or any(
                not 1 <= w <= MAX_WIDTH for w in sizes):
            raise ValueError(f"policy.net_arch must map pi and vf to lists of layer widths in "
                             f"[1, {MAX_WIDTH}], got {kwargs['net_arch']!r}")


IMITATION = {"episodes": 1000}

#: Spiking-PPO-SD's default, ``fast``: the best trial of the two-seed Optuna study
#: ``fast-seeds2``, confirmed on five fresh seeds (first 95 % training goal rate by 0.6M PPO
#: steps on each, where the paper's settings took 1.4-2.4M; docs/training.md, "Training in
#: minutes"). The paper's settings stay the preset ``paper`` (``sinrl reproduce``).
#: The values are the trial's own, digit for digit (docs/experiments/fast/seeds2_trial_7.json).
FAST = {"ppo": {"n_envs": 8, "n_epochs": 5, "learning_rate": 0.0007755416150965826,
                "lr_final_fraction": 0.3412587403486802, "ent_coef": 0.001533996529574752,
                "clip_range": 0.08290826811687778, "gae_lambda": 0.8022561277169714},
        "imitation": {"episodes": 1000, "dagger_rounds": 1, "value_weight": 0.0}}

ALGORITHMS = {
    "spiking-ppo-sd": Algorithm(
        "spiking-ppo-sd", "PPO with a sigma-delta spiking actor and an ANN critic",
        SpikingActorCriticPolicy, {"snn_config": {"neuron": "sd", "fixed_point": True},
                                   "critic_arch": [128, 128]},
        PPOConfig(), check=check_builtin_policy, imitation=IMITATION,
        presets={"fast": FAST}, default_preset="fast"),
    "spiking-ppo-cuba": Algorithm(
        "spiking-ppo-cuba", "PPO with a CUBA-LIF spiking actor and an ANN critic",
        SpikingActorCriticPolicy, {"snn_config": CUBA_SNN, "critic_arch": [128, 128]},
        # SD's PPO settings: with the paper's CUBA ones (9e-5, 128 steps per env) no CUBA
        # network climbed (docs/training.md)
        PPOConfig(), check=check_builtin_policy, imitation=IMITATION),
    "si-ppo": Algorithm(
        "si-ppo", "SI-PPO: PPO with an LSTM over the agents and tanh MLP heads",
        SIPPOPolicy, {"lstm_hidden": 128, "net_arch": {"pi": [128, 128], "vf": [128, 128]}},
        PPOConfig(), kwargs=lstm_kwargs, check=check_builtin_policy, imitation=IMITATION),
}


def get_algorithm(name: str) -> Algorithm:
    check_choice("algo", name, tuple(ALGORITHMS))
    return ALGORITHMS[name]


def policy_kwargs(algo: Algorithm, obs_config: dict[str, Any], overrides: dict[str, Any],
                  ppo: PPOConfig) -> dict[str, Any]:
    """The SB3 ``policy_kwargs`` built from JSON-able settings (no pickled objects)."""
    kw = {**algo.policy_kwargs, **overrides}
    common = {"log_std_init": list(ppo.log_std_init), "optimizer_kwargs": {"fused": True},
              "action_bias_init": list(ppo.action_bias_init), "bounds_coef": ppo.bounds_coef}
    return {**common, **algo.kwargs(kw, obs_config)}


def check_policy_kwargs(algo: Algorithm, kwargs: dict[str, Any]) -> None:
    """Refuse a ``policy`` section with keys the algorithm does not take or values of the
    wrong type (the spiking network's settings are checked by :class:`SNNConfig`)."""
    check_keys(kwargs, algo.policy_kwargs, "policy")
    types = algo.types
    for key, value in kwargs.items():
        if key in types and not fits(value, types[key]):
            raise ValueError(f"policy.{key} must be {describe(types[key])}, got {value!r}")
    if algo.check is not None:
        algo.check(kwargs)
    own = algo.policy_kwargs.get("snn_config")
    if own is not None and "snn_config" in kwargs:  # the approach's name says its neuron
        want, got = SNNConfig.from_dict(own).neuron, SNNConfig.from_dict(kwargs["snn_config"])
        if got.neuron != want:
            raise ValueError(
                f"policy.snn_config replaces {algo.name}'s whole snn_config, and this one runs "
                f"{got.neuron!r} neurons (the default where none is named), not {want!r}: give "
                f"\"neuron\": \"{want}\" beside the settings it changes")


def with_overrides(ppo: PPOConfig, values: dict[str, Any]) -> PPOConfig:
    """``ppo`` with fields replaced; unknown names and wrong types raise ``ValueError``."""
    check_keys(values, asdict(ppo), "ppo")
    return replace(ppo, **values)
