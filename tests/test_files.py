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
