"""The model files of a trained policy, without pickle: safetensors weights + a JSON spec.

``<dir>/model.safetensors`` holds the weights; ``<dir>/policy.json`` holds what rebuilds the
policy (approach, observation and policy settings) and the weights' SHA-256. Rebuilding one
is its approach's business: :func:`sinrl.train.approaches.load_policy`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import torch
from safetensors.torch import save_file

from sinrl.files import read_json, replacing, sha256_of, write_json

FORMAT = "sinrl-policy-v1"
WEIGHTS, SPEC = "model.safetensors", "policy.json"


#: the keys every approach's ``policy.json`` may hold; an approach's own come from its
#: registry entry (``Approach.spec_keys``)
SPEC_KEYS = frozenset({
    "format", "sha256", "algo", "obs_config", "observation_layout", "trained_on", "seed",
    "timesteps", "human_model"})


def read_spec(path: Path, known: Mapping[str, Iterable[str]]) -> dict[str, Any]:
    """A ``policy.json``, checked: a JSON object of this format with the weights' SHA-256,
    an ``algo`` among ``known`` (approach -> its own keys beside :data:`SPEC_KEYS`) and an
    ``obs_config`` object where it has one; else a ``ValueError`` naming the file."""
    spec = read_json(path)
    if not isinstance(spec, dict):
        raise ValueError(f"{path} must hold a JSON object, got {type(spec).__name__}")
    if spec.get("format") != FORMAT:
        raise ValueError(f"{path} has format {spec.get('format')!r}, expected {FORMAT!r}")
    if not isinstance(spec.get("sha256"), str):
        raise ValueError(f"{path} has no sha256 of its weights: the model cannot be verified "
                         "(save it with sinrl.save_policy)")
    if spec.get("algo") not in known:
        raise ValueError(f"{path} has algo {spec.get('algo')!r}; valid: {', '.join(known)}")
    valid = SPEC_KEYS | set(known[spec["algo"]])
    unknown = sorted(set(spec) - valid)
    if unknown:
        raise ValueError(f"{path} has unknown key(s) {', '.join(map(repr, unknown))} for "
                         f"{spec['algo']}; valid: {', '.join(sorted(valid))}")
    if not isinstance(spec.get("obs_config", {}), dict):
        raise ValueError(f"{path} needs obs_config, an object of observation settings, got "
                         f"{spec.get('obs_config')!r}")
    return spec


def save_policy(module: torch.nn.Module, directory: str | Path, spec: dict[str, Any]) -> Path:
    """Write ``module``'s weights to ``model.safetensors`` and ``policy.json`` (``spec`` +
    format + hash)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    weights = directory / WEIGHTS
    state = {k: v.detach().cpu().contiguous().clone() for k, v in module.state_dict().items()}
    with replacing(weights) as tmp:
        save_file(state, str(tmp))
    full = {"format": FORMAT, **spec, "sha256": sha256_of(weights)}
    write_json(directory / SPEC, full)
    return directory


__all__ = ["read_spec", "save_policy", "sha256_of"]
