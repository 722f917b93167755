"""Atomic writes: a failure leaves the old file, never a torn one."""

import json

import pytest

from sinrl.files import append_line, replacing, write_json


def test_a_failed_write_keeps_the_old_file(tmp_path):
    path = write_json(tmp_path / "m.json", {"a": 1})
    with pytest.raises(RuntimeError), replacing(path) as tmp:
        tmp.write_text('{"a": ')
        raise RuntimeError("killed mid-write")
    assert json.loads(path.read_text()) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]  # no temporary left


def test_append_line_adds_whole_lines(tmp_path):
    for k in range(3):
        append_line(tmp_path / "c.csv", f"{k},x\n")
    assert (tmp_path / "c.csv").read_text().splitlines() == ["0,x", "1,x", "2,x"]


def test_json_readers_refuse_deep_nesting_and_huge_files(tmp_path):
    import sinrl.files as files
    from sinrl.files import read_json

    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ValueError, match="nests deeper than 64"):
        read_json(deep)
    fine = tmp_path / "fine.json"
    fine.write_text('{"a": [{"b": "[[[[["}]}')  # brackets inside strings do not count
    assert read_json(fine) == {"a": [{"b": "[[[[["}]}
    torn = tmp_path / "torn.json"
    torn.write_text('{"a": ')
    with pytest.raises(ValueError, match="not valid JSON"):
        read_json(torn)
    with pytest.raises(ValueError, match="unreadable"):
        read_json(tmp_path / "missing.json")
    big = tmp_path / "big.json"
    big.write_text("[" + "0," * 100 + "0]")
    limit = files.MAX_JSON_BYTES
    files.MAX_JSON_BYTES = 100
    try:
        with pytest.raises(ValueError, match="larger than"):
            read_json(big)
    finally:
        files.MAX_JSON_BYTES = limit


def test_a_deeply_nested_config_is_a_one_line_error(tmp_path, capsys):
    from sinrl.cli import main

    config = tmp_path / "deep.json"
    config.write_text('{"ppo": ' + "[" * 50_000 + "]" * 50_000 + "}")
    with pytest.raises(SystemExit) as exit_:
        main(["train", "--algo", "spiking-ppo-sd", "--scenario", "circle_crossing", "--steps",
              "8", "--out", str(tmp_path / "run"), "--config", str(config), "--no-progress"])
    assert exit_.value.code == 2
    assert "nests deeper than 64" in capsys.readouterr().err


def test_resume_on_a_deeply_nested_run_config_is_refused(tmp_path):
    # it used to recurse through the nesting for minutes; now the reader refuses it first
    from sinrl.train import checkpoints

    (tmp_path / "config.json").write_text('{"sim": ' + "{" * 20_000 + "}" * 20_000 + "}")
    with pytest.raises(ValueError, match="nests deeper"):
        checkpoints.check_settings(tmp_path, {"steps": 8}, 0)
