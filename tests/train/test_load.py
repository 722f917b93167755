"""Saved policies are checked on load: keys of policy.json, dtype and finiteness of weights."""

import json
import shutil
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file, save_file

from sinrl.train import load_policy
from sinrl.train.io import sha256_of

SAVED = Path(__file__).resolve().parents[2] / "docs" / "results" / "spiking-ppo-sd"


def copy_with(tmp_path, change):
    folder = tmp_path / "model"
    shutil.copytree(SAVED, folder)
    weights = load_file(str(folder / "model.safetensors"))
    change(weights)
    save_file(weights, str(folder / "model.safetensors"))
    spec = json.loads((folder / "policy.json").read_text())
    spec["sha256"] = sha256_of(folder / "model.safetensors")  # a consistent, bad file
    (folder / "policy.json").write_text(json.dumps(spec))
    return folder


def first_weight(weights):
    return next(k for k, v in weights.items() if v.is_floating_point() and v.ndim == 2)


def test_nan_weights_are_refused(tmp_path):
    def poison(w):
        w[first_weight(w)][0, 0] = float("nan")
    with pytest.raises(ValueError, match="NaN or infinity"):
        load_policy(copy_with(tmp_path, poison))


def test_integer_weights_are_refused(tmp_path):
    def retype(w):
        key = first_weight(w)
        w[key] = w[key].to(torch.int64)
    with pytest.raises(ValueError, match="holds torch.int64, the policy needs torch.float32"):
        load_policy(copy_with(tmp_path, retype))


def test_unknown_keys_in_policy_json_are_refused(tmp_path):
    folder = copy_with(tmp_path, lambda w: None)
    spec = json.loads((folder / "policy.json").read_text())
    (folder / "policy.json").write_text(json.dumps({**spec, "surprise": 1}))
    with pytest.raises(ValueError, match="unknown key.*'surprise'"):
        load_policy(folder)


def test_a_folder_where_a_file_should_be(tmp_path):
    folder = copy_with(tmp_path, lambda w: None)
    (folder / "model.safetensors").unlink()
    (folder / "model.safetensors").mkdir()
    with pytest.raises(ValueError, match="is not a file"):
        load_policy(folder)
