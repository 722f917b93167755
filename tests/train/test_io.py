"""policy.json: the common keys, an approach's own keys from its registry entry."""

import json

import pytest

from sinrl.train.io import FORMAT, read_spec


def _spec(tmp_path, **extra):
    path = tmp_path / "policy.json"
    path.write_text(json.dumps({"format": FORMAT, "sha256": "0" * 64, "algo": "mine",
                                "obs_config": {}, **extra}))
    return path


def test_an_approach_own_keys_are_its_entry_s_and_no_one_else_s(tmp_path):
    path = _spec(tmp_path, width=64)
    assert read_spec(path, {"mine": ("width",)})["width"] == 64
    with pytest.raises(ValueError, match="unknown key\\(s\\) 'width' for mine"):
        read_spec(path, {"mine": (), "other": ("width",)})
