"""One PPO training run, top to bottom: config -> env -> PPO -> learn -> save (the three PPO
approaches' entries in :mod:`sinrl.train.approaches`).

Run folder::

    DIR/config.json          resolved settings and library versions
    DIR/training_curve.csv   one row per rollout
    DIR/tb/                  TensorBoard logs
    DIR/checkpoints/ckpt_<steps>_steps/   pickle-free checkpoints (resume only)
    DIR/model.safetensors    final weights   } sinrl.load_policy(DIR)
    DIR/policy.json          how to rebuild  }

Threads (PD): the run's thread budget (``config["threads"]``: ``--threads``, else
``SINRL_THREADS``, else one thread, :mod:`sinrl.train.threads`) goes to the simulator's and
the neurons' numba kernels and to torch during PPO updates (large batched matmuls); torch runs
on one thread while collecting rollouts (small batches are slower on two).

Speed (``docs/threads.md``): rollouts and updates build SB3's ``Normal`` distributions
without torch's argument checks (~40 µs a rollout step); a policy whose parameters stop
being finite ends the run with an error that says so after the update that broke it.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path
from typing import Any

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import VecMonitor

from sinrl import seeds
from sinrl.envs import ActionConfig, ObservationConfig, RewardConfig
from sinrl.envs.mixture import MixConfig, make_training_env
from sinrl.envs.observation import LAYOUT
from sinrl.envs.vec_env import ACTION_SPACE, observation_space
from sinrl.files import write_json
from sinrl.sim import SimConfig
from sinrl.snn.blocks import frozen_weights
from sinrl.snn.sd_path import backward_precision
from sinrl.train import checkpoints
from sinrl.train.algorithms import (
    Algorithm,
    check_policy_kwargs,
    get_algorithm,
    policy_kwargs,
    with_overrides,
)
from sinrl.train.callbacks import CurveCallback, Report
from sinrl.train.constraint import ConstraintCallback, ConstraintConfig
from sinrl.train.curriculum import CurriculumCallback, CurriculumConfig
from sinrl.train.imitation import FOLDER as IMITATION_FOLDER
from sinrl.train.imitation import ImitationConfig, imitate
from sinrl.train.io import save_policy
from sinrl.train.threads import batch_threads, torch_threads


@contextmanager
def unchecked_distributions() -> Iterator[None]:
    """torch distributions built inside skip their argument checks."""
    before = torch.distributions.Distribution._validate_args
    torch.distributions.Distribution.set_default_validate_args(False)
    try:
        yield
    finally:
        torch.distributions.Distribution.set_default_validate_args(before)


class SinrlPPO(PPO):
    """SB3 PPO that switches torch's thread count between rollouts and updates, quantizes
    the spiking weights once per rollout (they only change in :meth:`train`), skips the
    distributions' argument checks and stops with a clear error when an update leaves
    parameters that are not finite."""

    def collect_rollouts(self, *args, **kwargs) -> bool:
        with frozen_weights(self.policy), unchecked_distributions():
            return super().collect_rollouts(*args, **kwargs)

    #: ``ppo.update_precision`` of the run (set by :func:`build_model`)
    update_precision = "float32"

    def train(self) -> None:
        with torch_threads(batch_threads()), unchecked_distributions(), backward_precision(
                self.update_precision):
            super().train()
        check_finite(self.policy, self.num_timesteps)


def check_finite(policy: torch.nn.Module, steps: int) -> None:
    """``FloatingPointError`` naming the parameters that hold NaN or infinity."""
    with torch.no_grad():
        bad = [name for name, p in policy.named_parameters() if not torch.isfinite(p).all()]
    if bad:
        raise FloatingPointError(
            f"training diverged: after the update at {steps} steps the policy's parameters "
            f"{', '.join(bad[:3])}{' ...' if len(bad) > 3 else ''} are not finite (try a "
            "smaller ppo.learning_rate or ppo.max_grad_norm); the last checkpoint is intact")


def check_device(name: str) -> str:
    """``name`` if torch can train there: ``cpu``, or an accelerator this machine has (the
    spiking neurons run in their PyTorch kernels off the CPU, :mod:`sinrl.snn.neurons`)."""
    try:
        device = torch.device(name)
    except (RuntimeError, TypeError) as err:
        raise ValueError(f"unknown device {name!r}: {err}") from err
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device {name!r}: this machine has no CUDA GPU torch can use (train "
                         "with --device cpu)")
    if device.type not in ("cpu", "cuda"):  # the PyTorch kernels compare in float64
        raise ValueError(f"device {name!r}: sinrl trains on cpu or cuda")
    return name


def build_model(config: dict[str, Any], out: str | Path, resume: bool = False,
                progress: bool = False) -> tuple[SinrlPPO, int]:
    """The PPO model of a run (fresh, its initial policy imitated when the config asks for
    it; or loaded from its last checkpoint when ``resume``) and the steps still to train."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    spec = get_algorithm(config["algo"])
    ppo = with_overrides(spec.ppo, config["ppo"])
    sim = SimConfig.from_dict(config["sim"])
    obs = ObservationConfig.from_dict(config["obs"])
    reward = RewardConfig.from_dict(config["reward"])
    mix = MixConfig.from_dict(config.get("mix", {}))
    action = ActionConfig.from_dict(config.get("action"))
    env = VecMonitor(make_training_env(sim, ppo.n_envs, seeds.train_seed(config["seed"]), obs,
                                       reward, mix, action))
    # a run killed during its imitation has no checkpoint yet: it continues the imitation
    in_imitation = resume and not checkpoints.checkpoints(out / "checkpoints") and (
        out / IMITATION_FOLDER).is_dir()
    if in_imitation:
        checkpoints.check_settings(out, config)
    found = checkpoints.check_resume(out, config) if resume and not in_imitation else None
    kwargs = policy_kwargs(spec, config["obs"], config["policy"], ppo)
    model = SinrlPPO(spec.policy, env, policy_kwargs=kwargs, seed=config["seed"],
                     device=check_device(config.get("device", "cpu")),
                     tensorboard_log=str(out / "tb"), verbose=0, **ppo.sb3_kwargs())
    model.update_precision = ppo.update_precision
    if found is not None:
        state, _, _ = checkpoints.load_newest(found.parent, {"policy": model.policy},
                                              {"policy": model.policy.optimizer}, config)
        model.num_timesteps, model._n_updates = state["num_timesteps"], state["n_updates"]
        # fresh episodes after a resume (the envs' states are not saved): their own seeds
        env.seed(seeds.resumed_seed(config["seed"], model.num_timesteps))
        return model, config["steps"] - model.num_timesteps
    if not in_imitation:
        write_json(out / "config.json", config)
    imitation = ImitationConfig.from_dict(config.get("imitation", {}))
    if imitation.episodes > 0:
        teacher_env = make_training_env(sim, ppo.n_envs, seeds.imitation_seed(config["seed"]),
                                        obs, reward, mix)  # the teacher drives every part
        with torch_threads(batch_threads()):
            imitate(model.policy, teacher_env, imitation, ppo.gamma, config["seed"], out,
                    progress, run_config=config)
        save_state(model, config, out)  # a resume after this point skips the imitation
        shutil.rmtree(out / IMITATION_FOLDER, ignore_errors=True)  # its datasets: ~30 MB
    return model, config["steps"] - model.num_timesteps


def save_state(model: SinrlPPO, config: dict[str, Any], out: Path) -> Path:
    """A pickle-free checkpoint of a PPO run (:mod:`sinrl.train.checkpoints`)."""
    return checkpoints.save_checkpoint(
        out / "checkpoints", model.num_timesteps, {"policy": model.policy},
        {"policy": model.policy.optimizer},
        {"num_timesteps": int(model.num_timesteps), "n_updates": int(model._n_updates)}, config)


class CheckpointEvery(BaseCallback):
    """A checkpoint whenever :class:`~sinrl.train.checkpoints.Schedule` says one is due,
    taken between PPO updates (SB3 callback)."""

    def __init__(self, save, every: int | None) -> None:
        super().__init__()
        self.save, self.schedule = save, checkpoints.Schedule(every)

    def _on_training_start(self) -> None:
        self.schedule.mark(self.num_timesteps)

    def _on_rollout_start(self) -> None:  # the weights hold every update so far
        if self.schedule.due(self.num_timesteps):
            self.save()
            self.schedule.mark(self.num_timesteps)

    def _on_step(self) -> bool:
        return True


def learn(model: SinrlPPO, config: dict[str, Any], out: str | Path, remaining: int,
          progress: bool = True, checkpoint_every: int | None = None,
          report: Report | None = None) -> None:
    """Train ``remaining`` more steps with checkpoints and the training curve."""
    out = Path(out)
    if remaining <= 0:
        return
    callbacks = [
        CheckpointEvery(lambda: save_state(model, config, out), checkpoint_every),
        CurveCallback(out / "training_curve.csv", config["steps"], progress=progress,
                      report=report),
    ]
    curriculum = CurriculumConfig.from_dict(config.get("curriculum", {}))
    if curriculum.fraction > 0.0:
        callbacks.append(CurriculumCallback(curriculum, SimConfig.from_dict(config["sim"]),
                                            config["steps"]))
    constraint = ConstraintConfig.from_dict(config.get("constraint", {}))
    if constraint.active:
        callbacks.append(ConstraintCallback(constraint, config["reward"][constraint.term], out))
    model.learn(remaining, callback=CallbackList(callbacks),
                reset_num_timesteps=model.num_timesteps == 0, tb_log_name="ppo")


def finish(model: SinrlPPO, config: dict[str, Any], out: str | Path) -> Path:
    """Save the resumable checkpoint and the final policy files."""
    out = Path(out)
    save_state(model, config, out)
    action = {"action": config["action"]} if "action" in config else {}
    save_policy(model.policy, out, {"algo": config["algo"], "obs_config": config["obs"],
                                    "observation_layout": LAYOUT,
                                    "ppo": config["ppo"], "policy": config["policy"],
                                    "trained_on": config["scenario"], "seed": config["seed"],
                                    "timesteps": int(model.num_timesteps),
                                    "human_model": config["sim"]["human_model"], **action})
    return out


def ppo_sections(algo: Algorithm):
    """The ``configure`` of a PPO approach's registry entry: its ``ppo``, ``policy``,
    ``imitation``, ``curriculum``, ``mix`` and ``constraint`` sections, defaults filled in
    and validated, and ``action`` where it makes the action a residual (absent: the paper's
    direct action, so the paper's configs stay as they were)."""

    def configure(section, n_envs: int | None) -> dict[str, Any]:
        ppo_values = section("ppo")
        if n_envs is not None:
            ppo_values["n_envs"] = n_envs
        action = ActionConfig.from_dict(section("action"))
        if action.residual:  # a residual starts at its planner: zero correction
            ppo_values.setdefault("action_bias_init", [0.0, 0.0])
        ppo = with_overrides(algo.ppo, ppo_values)
        policy = section("policy", algo.policy_kwargs)
        check_policy_kwargs(algo, policy)
        curriculum = CurriculumConfig.from_dict(section("curriculum", algo.curriculum))
        mix = MixConfig.from_dict(section("mix"))
        if mix.parts and curriculum.fraction > 0.0:
            raise ValueError("a mix and a curriculum cannot be combined (the curriculum "
                             "changes the run's own scene only); give one of them")
        mix.configs(SimConfig(), ppo.n_envs)  # enough environments for the parts
        imitation = ImitationConfig.from_dict(section("imitation", algo.imitation))
        if action.residual and imitation.episodes > 0:
            raise ValueError("a residual action (action.base) trains without imitation: its "
                             "planner already drives the robot; set imitation.episodes = 0")
        resolved = {"ppo": asdict(ppo), "policy": policy, "imitation": imitation.to_dict(),
                    "curriculum": curriculum.to_dict(), "mix": mix.to_dict(),
                    "constraint": ConstraintConfig.from_dict(section("constraint")).to_dict()}
        return resolved if action.direct else {**resolved, "action": action.to_dict()}

    return configure


def build_ppo_policy(spec: dict[str, Any]) -> ActorCriticPolicy:
    """A fresh (untrained) PPO policy from a ``policy.json`` spec."""
    algo = get_algorithm(spec["algo"])
    obs_config = spec["obs_config"]
    ppo = with_overrides(algo.ppo, spec.get("ppo", {}))
    kwargs = policy_kwargs(algo, obs_config, spec.get("policy", {}), ppo)
    space = observation_space(ObservationConfig.from_dict(obs_config))
    policy = algo.policy(space, ACTION_SPACE, lambda _: ppo.learning_rate, **kwargs)
    policy.set_training_mode(False)
    return policy


def train_ppo(config: dict[str, Any], out: Path, resume: bool = False, progress: bool = True,
              checkpoint_every: int | None = None, report: Report | None = None) -> Path:
    """The ``train`` of a PPO approach's registry entry: build (or resume), learn, save;
    ``report`` gets the score of every rollout."""
    model, remaining = build_model(config, out, resume, progress)
    learn(model, config, out, remaining, progress, checkpoint_every, report)
    return finish(model, config, out)
