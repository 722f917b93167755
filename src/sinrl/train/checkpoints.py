"""Pickle-free checkpoints: safetensors for tensors, JSON for everything else.

A checkpoint is a folder ``checkpoints/ckpt_<steps>_steps/``:

* ``<module>.safetensors``: the state dict of each module (policy, value networks);
* ``<optimizer>.optim.safetensors``: each optimizer's per-parameter tensors (Adam's moments
  and step counts), flattened as ``<param index>.<name>``;
* ``rng.safetensors``: torch's CPU generator state;
* ``state.json``: counters and schedules of the trainer, the optimizers' hyperparameters,
  numpy's and Python's global generator states, and the SHA-256 of the run's settings
  (:func:`config_hash`), which ``--resume`` checks against the run's ``config.json``.

Nothing is unpickled on load (SB3's own zips hold cloudpickled fields; a crafted one runs
code). Each checkpoint is written to a hidden temporary folder and renamed into place, so a
run killed at any moment leaves only complete checkpoints; the newest :data:`KEEP` stay.
"""

from __future__ import annotations

import hashlib
import json
import math
import random
import re
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from sinrl.files import read_json, write_json
from sinrl.train.constraint import ConstraintConfig
from sinrl.train.runs import starts

KEEP = 3
#: the default interval between checkpoints: whichever comes first
CHECKPOINT_STEPS, CHECKPOINT_SECONDS = 100_000, 300.0
#: settings that may change between a run and its resume
RESUMABLE = ("steps", "versions", "threads", "device")
PATTERN = re.compile(r"ckpt_(\d+)_steps")


def interval(every: int | None) -> tuple[int, float]:
    """``(steps, seconds)`` between checkpoints: ``every`` steps, or by default whichever comes
    first of :data:`CHECKPOINT_STEPS` steps and :data:`CHECKPOINT_SECONDS` of wall time."""
    if every is None:
        return CHECKPOINT_STEPS, CHECKPOINT_SECONDS
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ValueError(f"checkpoint_every must be a positive number of steps, got {every!r}")
    return every, math.inf


class Schedule:
    """When the next checkpoint is due: after :func:`interval`'s steps or seconds since the
    last one, whichever comes first (one schedule for PPO's callback and SARL's loop)."""

    def __init__(self, every: int | None, steps: int = 0) -> None:
        self.steps, self.seconds = interval(every)
        self.mark(steps)

    def mark(self, steps: int) -> None:
        """A checkpoint was taken (or the run started) at ``steps``."""
        self.last_steps, self.last_time = steps, time.monotonic()

    def due(self, steps: int) -> bool:
        return steps > self.last_steps and (
            steps - self.last_steps >= self.steps
            or time.monotonic() - self.last_time >= self.seconds)


#: settings a later sinrl added, in the order they came, each with the value that does what
#: a run saved before it did: a saved run without the key resumes when the new value is this
ADDED_SETTINGS: tuple[tuple[tuple[str, ...], Any], ...] = (
    (("imitation", "dagger_rounds"), 0), (("imitation", "dagger_episodes"), 250),
    (("imitation", "dagger_epochs"), 5), (("sim", "variation", "alone"), 0.0),
    (("sim", "variation", "standing_at"), "start"),
    # obstacles and recorded crowds: none of them changes an obstacle-free, unrecorded run
    (("sim", "orca", "time_horizon_obst"), 5.0), (("sim", "sfm", "wall_strength"), 10.0),
    (("sim", "sfm", "wall_range"), 0.2), (("sim", "react_distance"), 1.5),
    (("obs", "max_obstacles"), 0), (("reward", "time"), 0.0),
    (("reward", "proxemic_entry"), 0.0), (("mix",), {"parts": []}),
    (("constraint",), ConstraintConfig().to_dict()), (("reward", "extra"), {}),
    (("obs", "target"), "goal"), (("obs", "extra"), []), (("ppo", "lr_final_fraction"), 1.0),
    (("action", "walls"), False), (("preset",), "paper"))


def without_added(config: dict[str, Any], since: int = 0) -> dict[str, Any]:
    """``config`` without the :data:`ADDED_SETTINGS` (those from index ``since`` on) that
    hold their old-behaviour value (compared as JSON: a tuple equals its list)."""
    config = json.loads(json.dumps(config))
    for path, value in ADDED_SETTINGS[since:]:
        config = _strip_leaf(config, path, value)
    return config


def _strip_leaf(config: dict[str, Any], path: tuple[str, ...], value: Any) -> dict[str, Any]:
    head, *rest = path
    if not rest:
        return {k: v for k, v in config.items() if k != head} \
            if config.get(head, value) == value else config
    inner = config.get(head)
    if not isinstance(inner, dict):
        return config
    return {**config, head: _strip_leaf(inner, tuple(rest), value)}


def config_hash(config: dict[str, Any]) -> str:
    """SHA-256 of a run's settings, without those a resume may change (:data:`RESUMABLE`)."""
    kept = {k: v for k, v in config.items() if k not in RESUMABLE}
    return hashlib.sha256(json.dumps(kept, sort_keys=True).encode()).hexdigest()


def belongs(meta: dict[str, Any], config: dict[str, Any]) -> bool:
    """Whether a checkpoint's ``config_sha256`` is ``config``'s, saved by this sinrl or by
    one from before any of the :data:`ADDED_SETTINGS` existed."""
    return meta.get("config_sha256") in {config_hash(without_added(config, since))
                                         for since in range(len(ADDED_SETTINGS) + 1)}


def config_differences(saved: dict[str, Any], new: dict[str, Any], prefix: str = ""
                       ) -> list[str]:
    """Dotted keys whose values differ between two run configs (resumable keys left out),
    compared as JSON (a tuple equals its list)."""
    if not prefix:
        saved, new = json.loads(json.dumps(saved)), json.loads(json.dumps(new))
    keys = sorted(set(saved) | set(new))
    out = []
    for key in keys:
        if not prefix and key in RESUMABLE:
            continue
        a, b = saved.get(key), new.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            out += config_differences(a, b, f"{prefix}{key}.")
        elif a != b:
            out.append(f"{prefix}{key} ({a!r} -> {b!r})")
    return out


def _flatten_optimizer(optimizer: torch.optim.Optimizer
                       ) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    state = optimizer.state_dict()
    tensors, scalars = {}, {}
    for index, values in state["state"].items():
        for name, value in values.items():
            if torch.is_tensor(value):
                tensors[f"{index}.{name}"] = value.detach().cpu().contiguous().clone()
            else:
                scalars[f"{index}.{name}"] = value
    groups = [{k: list(v) if isinstance(v, tuple) else v for k, v in g.items()}
              for g in state["param_groups"]]
    return tensors, {"param_groups": groups, "scalars": scalars}


def _restore_optimizer(optimizer: torch.optim.Optimizer, tensors: dict[str, torch.Tensor],
                       meta: dict[str, Any]) -> None:
    state: dict[int, dict[str, Any]] = {}
    for key, value in [*tensors.items(), *meta["scalars"].items()]:
        index, name = key.split(".", 1)
        state.setdefault(int(index), {})[name] = value
    groups = [{k: tuple(v) if k == "betas" else v for k, v in g.items()}
              for g in meta["param_groups"]]
    optimizer.load_state_dict({"state": state, "param_groups": groups})


def save_checkpoint(folder: str | Path, steps: int, modules: dict[str, torch.nn.Module],
                    optimizers: dict[str, torch.optim.Optimizer], state: dict[str, Any],
                    config: dict[str, Any], extra: dict[str, dict[str, torch.Tensor]]
                    | None = None) -> Path:
    """Write checkpoint ``ckpt_<steps>_steps`` under ``folder``; returns its path.

    ``state``: JSON-able trainer state; ``extra``: further named tensor dicts (e.g. SARL's
    best weights so far).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    final = folder / f"ckpt_{steps}_steps"
    tmp = folder / f".tmp_{final.name}_{time.time_ns()}"
    tmp.mkdir()
    try:
        tensors: dict[str, dict[str, torch.Tensor]] = {
            name: {k: v.detach().cpu().contiguous().clone() for k, v in m.state_dict().items()}
            for name, m in modules.items()}
        tensors.update(extra or {})
        optim_meta = {}
        for name, optimizer in optimizers.items():
            tensors[f"{name}.optim"], optim_meta[name] = _flatten_optimizer(optimizer)
        tensors["rng"] = {"torch": torch.get_rng_state()}
        for name, values in tensors.items():
            save_file(values, str(tmp / f"{name}.safetensors"))
        # SB3 shuffles its minibatches with numpy's legacy global generator
        kind, keys, pos, has_gauss, gauss = np.random.get_state()  # noqa: NPY002
        write_json(tmp / "state.json", {
            "steps": steps, "config_sha256": config_hash(config), "state": state,
            "optimizers": optim_meta, "numpy_global": [kind, keys.tolist(), pos, has_gauss,
                                                        gauss],
            "python_random": _jsonable(random.getstate())})
        if final.exists():
            shutil.rmtree(final)
        tmp.rename(final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    for old in checkpoints(folder)[:-KEEP]:
        shutil.rmtree(old, ignore_errors=True)
    return final


def _jsonable(value: Any) -> Any:
    return [_jsonable(v) for v in value] if isinstance(value, tuple | list) else value


def _tupled(value: Any) -> Any:
    return tuple(_tupled(v) for v in value) if isinstance(value, list) else value


def checkpoints(folder: str | Path) -> list[Path]:
    """Complete checkpoints under ``folder``, oldest first."""
    found = [p for p in Path(folder).glob("ckpt_*_steps")
             if p.is_dir() and PATTERN.fullmatch(p.name) and (p / "state.json").exists()]
    return sorted(found, key=lambda p: int(PATTERN.fullmatch(p.name).group(1)))


def latest(folder: str | Path) -> Path | None:
    """The newest complete checkpoint under ``folder``, or ``None``."""
    found = checkpoints(folder)
    return found[-1] if found else None


def load_checkpoint(path: str | Path, modules: dict[str, torch.nn.Module],
                    optimizers: dict[str, torch.optim.Optimizer], config: dict[str, Any],
                    extra: tuple[str, ...] = ()) -> tuple[dict[str, Any], dict[str, Any]]:
    """Restore ``modules``, ``optimizers`` and the global generators from checkpoint ``path``
    after checking that it belongs to a run with ``config``.

    Returns the trainer ``state`` and the ``extra`` tensor dicts by name.

    Raises:
        ValueError: the checkpoint is unreadable or belongs to other settings.
    """
    path = Path(path)
    try:
        meta = read_json(path / "state.json")
        tensors = {p.name.removesuffix(".safetensors"): load_file(str(p))
                   for p in path.glob("*.safetensors")}
    except (OSError, ValueError, SafetensorError) as err:
        raise ValueError(f"checkpoint {path} is unreadable: {err}") from err
    if not belongs(meta, config):
        raise ValueError(f"checkpoint {path} belongs to other settings than this run's "
                         "config.json (its settings hash differs)")
    try:
        for name, module in modules.items():
            module.load_state_dict(tensors[name])
        for name, optimizer in optimizers.items():
            _restore_optimizer(optimizer, tensors[f"{name}.optim"], meta["optimizers"][name])
    except (KeyError, IndexError, TypeError, AttributeError, RuntimeError, ValueError) as err:
        raise ValueError(f"checkpoint {path} does not fit this run's networks: {err!r}") from err
    try:
        generators = (tensors["rng"]["torch"], meta["numpy_global"], meta["python_random"])
        kind, keys, pos, has_gauss, gauss = generators[1]
        torch.set_rng_state(generators[0])
        np.random.set_state((kind, np.asarray(keys, dtype=np.uint32), pos,  # noqa: NPY002
                             has_gauss, gauss))
        random.setstate(_tupled(generators[2]))
        return meta["state"], {name: tensors[name] for name in extra}
    except (KeyError, IndexError, TypeError, AttributeError, RuntimeError, ValueError) as err:
        raise ValueError(f"checkpoint {path} has a corrupt state file: {err!r}") from err


def load_newest(folder: str | Path, modules: dict[str, torch.nn.Module],
                optimizers: dict[str, torch.optim.Optimizer], config: dict[str, Any],
                extra: tuple[str, ...] = ()) -> tuple[dict[str, Any], dict[str, Any], Path]:
    """:func:`load_checkpoint` of the newest checkpoint under ``folder`` that loads; a
    broken one is reported on stderr and the one before it is tried. Returns the state, the
    extra tensors and the checkpoint used.

    Raises:
        ValueError: no checkpoint under ``folder`` loads (each one's reason is listed).
    """
    reasons = []
    for path in reversed(checkpoints(folder)):
        try:
            state, tensors = load_checkpoint(path, modules, optimizers, config, extra)
        except ValueError as err:
            reasons.append(str(err))
            print(f"sinrl: skipping checkpoint {path.name}: {err}", file=sys.stderr)
            continue
        return state, tensors, path
    raise ValueError("--resume: no checkpoint in " + str(folder) + " loads: "
                     + "; ".join(reasons or ["there is none"]))


def check_resume(out: Path, config: dict[str, Any]) -> Path | None:
    """The newest checkpoint of the run in ``out``, after :func:`check_settings`; ``None``
    for a run stopped before its first checkpoint (its ``config.json`` is there and agrees:
    it starts again from step 0, as the same seed gives the same run)."""
    found = latest(out / "checkpoints")
    if found is None:
        if (out / "config.json").is_file():
            check_settings(out, config)
            return None
        if starts(out) >= 2:  # an earlier start was killed before its config.json: step 0
            return None
        raise FileNotFoundError(f"--resume: no checkpoint in {out / 'checkpoints'} and no "
                                f"run's config.json in {out}")
    check_settings(out, config, int(PATTERN.fullmatch(found.name).group(1)))
    return found


def check_settings(out: Path, config: dict[str, Any], trained: int = 0) -> None:
    """Check that ``config`` is the run's own in ``out`` (only :data:`RESUMABLE` settings
    may change, and ``steps`` not below the ``trained`` steps of the checkpoint resumed);
    the saved ``config.json`` then records the new target, so it always agrees with the
    policy the run saves."""
    try:
        saved = read_json(out / "config.json")
    except ValueError as err:
        raise ValueError(f"--resume: {err}") from err
    if not isinstance(saved, dict):
        raise ValueError(f"--resume: {out / 'config.json'} must hold a JSON object")
    changed = config_differences(without_added(saved), without_added(config))
    if changed:
        raise ValueError(f"--resume: the settings differ from the run in {out}: "
                         f"{'; '.join(changed[:8])}; resume with the run's own settings or "
                         "train into another folder")
    if config["steps"] < trained:
        raise ValueError(f"--resume: the run in {out} has trained {trained:,} steps already; "
                         f"--steps {config['steps']:,} is fewer (give at least {trained}, or "
                         "use its checkpoint as it is)")
    if saved.get("steps") != config["steps"]:
        write_json(out / "config.json", {**saved, "steps": config["steps"]})
