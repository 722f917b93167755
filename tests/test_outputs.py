"""The one output rule (docs/runs.md, "Where commands write"): nothing of a user's is ever
touched, and a training run's folder stays the run's."""

import json
import os

import pytest

from sinrl.cli import main
from sinrl.outputs import OUTPUT_MANIFEST, output_folder, refuse_special

EVAL = ["eval", "--model", "goal-seeker", "--scenario", "circle_crossing", "--episodes", "2",
        "--no-progress", "--threads", "1"]


def fails(args, capsys) -> str:
    """The CLI's one-line error of ``args`` (exit 2)."""
    with pytest.raises(SystemExit) as exit_:
        main(args)
    assert exit_.value.code == 2
    return capsys.readouterr().err


@pytest.fixture
def trained_run(tmp_path):
    """A folder shaped like a finished training run (its manifest and files)."""
    run = tmp_path / "run"
    run.mkdir()
    (run / "sinrl-run.json").write_text(json.dumps({"files": ["config.json"]}))
    (run / "config.json").write_text(json.dumps({"algo": "spiking-ppo-sd", "seed": 0}))
    return run


def test_eval_never_writes_into_a_training_run(trained_run, capsys):
    before = (trained_run / "config.json").read_text()
    err = fails(EVAL + ["--out", str(trained_run)], capsys)
    assert "training run's folder" in err and str(trained_run / "eval") in err
    assert (trained_run / "config.json").read_text() == before
    energy = ["energy", "--model", "goal-seeker", "--scenario", "circle_crossing",
              "--episodes", "1", "--no-progress", "--out", str(trained_run)]
    assert "training run's folder" in fails(energy, capsys)
    assert sorted(p.name for p in trained_run.iterdir()) == ["config.json", "sinrl-run.json"]


def test_eval_never_replaces_a_users_own_files(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "metrics.json").write_text("my metrics")
    err = fails(EVAL + ["--out", str(mine)], capsys)
    assert "did not write" in err
    assert (mine / "metrics.json").read_text() == "my metrics"
    assert not (mine / OUTPUT_MANIFEST).exists()
    # --force does not either: it only replaces what sinrl wrote
    assert "did not write" in fails(EVAL + ["--out", str(mine), "--force"], capsys)


def test_eval_again_replaces_its_own_files_and_records_itself(tmp_path):
    out = tmp_path / "ev"
    assert main(EVAL + ["--out", str(out)]) == 0
    assert main(EVAL + ["--out", str(out), "--seed", "3"]) == 0
    assert json.loads((out / "config.json").read_text())["seed"] == 3
    manifest = json.loads((out / OUTPUT_MANIFEST).read_text())["written"]
    assert set(manifest["eval"]) == {"metrics.json", "config.json", "episodes.npz"}


def test_a_file_another_command_wrote_needs_force(tmp_path):
    out = output_folder(tmp_path / "shared", "eval", ["config.json"])
    (out / "config.json").write_text("{}")
    with pytest.raises(ValueError, match="written by 'sinrl eval'; pass --force"):
        output_folder(out, "energy", ["config.json"])
    output_folder(out, "energy", ["config.json"], force=True)
    written = json.loads((out / OUTPUT_MANIFEST).read_text())["written"]
    assert written == {"eval": ["config.json"], "energy": ["config.json"]}


@pytest.mark.parametrize("where", ["/", "/etc", "/usr/share", "/tmp", "~"])
def test_roots_system_shared_and_home_folders_are_refused(where):
    with pytest.raises(ValueError, match="refusing"):
        refuse_special(os.path.expanduser(where))


def test_a_link_to_a_system_folder_is_refused(tmp_path, capsys):
    link = tmp_path / "looks_harmless"
    link.symlink_to("/etc")
    assert "system folder" in fails(EVAL + ["--out", str(link)], capsys)
    assert "system folder" in fails(EVAL + ["--out", str(link / "sub")], capsys)


def test_train_refuses_the_shared_tmp(capsys):
    err = fails(["train", "--algo", "spiking-ppo-sd", "--scenario", "circle_crossing",
                 "--steps", "8", "--out", "/tmp", "--force", "--no-progress"], capsys)
    assert "shared by everyone" in err


def test_render_replaces_an_existing_file_only_with_force(tmp_path, capsys):
    figure = tmp_path / "fig.png"
    figure.write_bytes(b"my figure")
    args = ["render", "--model", "goal-seeker", "--scenario", "circle_crossing", "--out",
            str(figure)]
    assert "pass --force" in fails(args, capsys)
    assert figure.read_bytes() == b"my figure"
    assert main(args + ["--force"]) == 0
    assert figure.read_bytes()[:4] == b"\x89PNG"


def test_an_eval_folder_written_before_manifests_is_adopted(tmp_path):
    old = tmp_path / "old_eval"
    old.mkdir()
    (old / "config.json").write_text(json.dumps({"command": "eval", "seed": 0}))
    (old / "metrics.json").write_text("{}")
    output_folder(old, "eval", ["config.json", "metrics.json"])
    assert "eval" in json.loads((old / OUTPUT_MANIFEST).read_text())["written"]
    users = tmp_path / "users"
    users.mkdir()
    (users / "config.json").write_text(json.dumps({"mine": True}))
    with pytest.raises(ValueError, match="did not write"):
        output_folder(users, "eval", ["config.json"])


def test_reproduce_refuses_a_root_folder(capsys):
    err = fails(["reproduce", "--budget", "smoke", "--out", "/"], capsys)
    assert "filesystem root" in err


def test_a_full_disk_is_a_one_line_error_and_leaves_no_torn_files(tmp_path):
    """``ulimit -f``: the checkpoint cannot be written; the CLI says so in one line."""
    import resource
    import subprocess
    import sys

    config = tmp_path / "small.json"
    config.write_text(json.dumps({"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4},
                                  "imitation": {"episodes": 0}}))
    out = tmp_path / "run"

    def small_files() -> None:  # 300 KB per file: less than one checkpoint of the SD
        resource.setrlimit(resource.RLIMIT_FSIZE, (300_000, 300_000))

    done = subprocess.run(
        [sys.executable, "-m", "sinrl.cli", "train", "--algo", "spiking-ppo-sd", "--scenario",
         "circle_crossing", "--steps", "256", "--out", str(out), "--config", str(config),
         "--no-progress", "--threads", "1"],
        capture_output=True, text=True, preexec_fn=small_files, timeout=600, check=False)
    assert done.returncode == 1, done.stderr[-2000:]
    assert "sinrl train: error:" in done.stderr and "Traceback" not in done.stderr
    leftovers = [p for p in out.rglob("*") if p.name.endswith(".tmp")
                 or p.name.startswith(".tmp_ckpt_")]
    assert leftovers == []


def test_export_and_render_never_write_into_a_training_run(trained_run, capsys):
    from pathlib import Path

    sd = str(Path(__file__).resolve().parents[1] / "docs" / "results" / "spiking-ppo-sd")
    err = fails(["export", "--model", sd, "--format", "netx", "--out",
                 str(trained_run / "config.json"), "--force"], capsys)
    assert "training run's folder" in err
    assert json.loads((trained_run / "config.json").read_text())["algo"] == "spiking-ppo-sd"
    err = fails(["render", "--model", "goal-seeker", "--scenario", "circle_crossing", "--out",
                 str(trained_run / "fig.png")], capsys)
    assert "training run's folder" in err and not (trained_run / "fig.png").exists()
