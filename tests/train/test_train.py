"""Training runs end to end: smoke, save/load, statelessness, resume, bad arguments."""

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest
import torch

import sinrl
from sinrl.cli import main
from sinrl.eval.energy import devices
from sinrl.eval.evaluate import evaluate
from sinrl.train import Approach, checkpoints, load_policy, parse_seeds, resolve_config, train_run
from sinrl.train.algorithms import FAST, PPOConfig

ROOT = Path(__file__).resolve().parents[2]

ALGOS = ["spiking-ppo-sd", "spiking-ppo-cuba", "si-ppo"]
#: small runs; SD's default DAgger round on as few episodes as its imitation
SMALL = {"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4},
         "imitation": {"episodes": 4, "epochs": 1, "dagger_episodes": 4, "dagger_epochs": 1}}


def small_run(tmp_path, algo, steps=512, scenario="circle_crossing", resume=False, out=None,
              overrides=SMALL):
    config = resolve_config(algo, scenario, 0, steps, None, "orca", overrides)
    return train_run(config, out or tmp_path / algo, resume=resume, progress=False,
                     checkpoint_every=256)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    return {algo: small_run(root, algo) for algo in ALGOS}


@pytest.mark.parametrize("algo", ALGOS)
def test_learn_512_writes_the_run_folder(trained, algo):
    run = trained[algo]
    for name in ("config.json", "policy.json", "model.safetensors", "training_curve.csv"):
        assert (run / name).exists(), name
    assert any((run / "tb").rglob("events.out.tfevents.*"))
    config = json.loads((run / "config.json").read_text())
    assert config["algo"] == algo and config["steps"] == 512
    assert {"torch", "stable_baselines3", "numpy"} <= set(config["versions"])
    rows = (run / "training_curve.csv").read_text().splitlines()
    assert rows[0].startswith("timesteps,") and len(rows) >= 2


@pytest.mark.parametrize("algo", ALGOS)
def test_save_load_gives_identical_actions(trained, algo):
    run = trained[algo]
    env = sinrl.make_vec_env("random", 8, seed=3)
    obs = env.reset()
    a = load_policy(run).predict(obs, deterministic=True)[0]
    b = sinrl.load_policy(run).predict(obs, deterministic=True)[0]
    np.testing.assert_array_equal(a, b)
    assert a.shape == (8, 2) and np.all(np.abs(a) <= 1)


@pytest.mark.parametrize("algo", ALGOS)
def test_forward_is_stateless(trained, algo):
    policy = load_policy(trained[algo])
    env = sinrl.make_vec_env("random", 12, seed=1)
    obs = env.reset()
    for _ in range(3):
        obs, *_ = env.step(np.zeros((12, 2), np.float32))
    obs_t = torch.as_tensor(obs)
    perm = torch.randperm(12, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        dist = policy.get_distribution(obs_t).distribution.mean
        dist_p = policy.get_distribution(obs_t[perm]).distribution.mean
        v, v_p = policy.predict_values(obs_t), policy.predict_values(obs_t[perm])
        again = policy.get_distribution(obs_t).distribution.mean
    torch.testing.assert_close(dist[perm], dist_p, atol=1e-5, rtol=0)
    torch.testing.assert_close(v[perm], v_p, atol=1e-5, rtol=0)
    torch.testing.assert_close(dist, again)


def test_resume_continues_the_step_count(tmp_path):
    run = small_run(tmp_path, "spiking-ppo-sd", steps=256)
    first = (run / "training_curve.csv").read_text().splitlines()
    small_run(tmp_path, "spiking-ppo-sd", steps=512, resume=True, out=run)
    spec = json.loads((run / "policy.json").read_text())
    assert spec["timesteps"] == 512
    rows = (run / "training_curve.csv").read_text().splitlines()
    assert rows[: len(first)] == first and len(rows) > len(first)
    assert int(rows[-1].split(",")[0]) == 512
    assert json.loads((run / "config.json").read_text())["steps"] == 512  # the longer target


def test_resume_without_checkpoint_fails(tmp_path):
    config = resolve_config("spiking-ppo-sd", "random", 0, 256, None, "orca", SMALL)
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        train_run(config, tmp_path / "empty", resume=True, progress=False)


def test_resume_before_the_first_checkpoint_starts_over(tmp_path):
    """A run killed before its first checkpoint left only its config.json: --resume trains
    it from step 0 and gives the run an uninterrupted training gives."""
    whole = small_run(tmp_path / "whole", "spiking-ppo-sd", steps=256)
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", SMALL)
    killed = tmp_path / "killed"
    killed.mkdir()
    (killed / "config.json").write_text((whole / "config.json").read_text())
    small_run(tmp_path, "spiking-ppo-sd", steps=256, resume=True, out=killed)
    assert (killed / "model.safetensors").read_bytes() == (whole / "model.safetensors").read_bytes()
    config["sim"]["n_agents"] = 3
    with pytest.raises(ValueError, match="settings differ"):
        train_run(config, killed, resume=True, progress=False)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"algo": "dqn"}, r"unknown algo 'dqn'.*spiking-ppo-sd"),
    ({"scenario": "no_such_scene"}, r"unknown scenario 'no_such_scene'"),
    ({"steps": 0}, r"steps must be a positive integer"),
    ({"overrides": {"ppo": {"lr": 1.0}}}, r"unknown ppo setting"),
    ({"overrides": {"optimizer": {}}}, r"unknown config section"),
])
def test_bad_train_arguments(kwargs, message):
    args = {"algo": "spiking-ppo-sd", "scenario": "random", "seed": 0, "steps": 100,
            "n_envs": None, "human_model": "orca", "overrides": None, **kwargs}
    with pytest.raises(ValueError, match=message):
        resolve_config(**args)


def test_missing_model_dir(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_policy(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="policy.json is missing"):
        load_policy(tmp_path / "empty")


def test_corrupt_model_file(trained, tmp_path):
    import shutil

    run = shutil.copytree(trained["spiking-ppo-sd"], tmp_path / "copy")
    (run / "model.safetensors").write_bytes(b"not a model")
    with pytest.raises(ValueError, match="corrupt"):
        load_policy(run)
    rehash(run)
    with pytest.raises(ValueError, match="not a readable safetensors file"):
        load_policy(run)


def rehash(run):
    """Write the weights' true hash into policy.json (to reach the checks after it)."""
    import hashlib

    spec = json.loads((run / "policy.json").read_text())
    spec["sha256"] = hashlib.sha256((run / "model.safetensors").read_bytes()).hexdigest()
    (run / "policy.json").write_text(json.dumps(spec))


@pytest.mark.parametrize("change, message", [
    (lambda s: s.pop("sha256"), "has no sha256 of its weights"),
    (lambda s: s.pop("algo"), "has algo None; valid: spiking-ppo-sd"),
    (lambda s: s.update(algo="dqn"), "has algo 'dqn'"),
    (lambda s: s.pop("obs_config"), "needs obs_config"),
    (lambda s: s.update(obs_config=[9]), "needs obs_config, an object"),
    (lambda s: s.update(obs_config={"max_humans": 9.5}), "obs.max_humans must be an integer"),
    (lambda s: s.update(policy={"snn_config": {"neurons": "sd"}}), "unknown snn_config"),
    (lambda s: s.update(observation_layout="sinrl-obs-v0"), "observation layout 'sinrl-obs-v0'"),
    (lambda s: s.update(sarl={}), "unknown key\\(s\\) 'sarl' for spiking-ppo-sd"),
])
def test_malformed_policy_json_is_one_clear_error(trained, tmp_path, change, message):
    import shutil

    run = shutil.copytree(trained["spiking-ppo-sd"], tmp_path / "bad")
    spec = json.loads((run / "policy.json").read_text())
    change(spec)
    (run / "policy.json").write_text(json.dumps(spec))
    with pytest.raises(ValueError, match=message) as err:
        load_policy(run)
    assert "policy.json" in str(err.value)
    (run / "policy.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match="must hold a JSON object"):
        load_policy(run)


def test_mismatched_model_file(trained, tmp_path):
    import shutil

    run = shutil.copytree(trained["spiking-ppo-sd"], tmp_path / "mix")
    shutil.copy(trained["si-ppo"] / "model.safetensors", run / "model.safetensors")
    rehash(run)
    with pytest.raises(ValueError, match="does not fit the policy"):
        load_policy(run)


def test_parse_seeds():
    assert parse_seeds("3") == [3]
    assert parse_seeds("0-3") == [0, 1, 2, 3]
    assert parse_seeds("1,4-5") == [1, 4, 5]
    with pytest.raises(ValueError, match="bad seed"):
        parse_seeds("x")


def test_cli_train_several_seeds_and_eval(tmp_path, capsys):
    cfg = tmp_path / "small.json"
    cfg.write_text(json.dumps(SMALL))
    assert main(["train", "--algo", "spiking-ppo-sd", "--scenario", "circle_crossing",
                 "--seeds", "0-1", "--steps", "128", "--out", str(tmp_path / "runs"),
                 "--config", str(cfg), "--no-progress"]) == 0
    assert (tmp_path / "runs/seed_0/policy.json").exists()
    assert (tmp_path / "runs/seed_1/policy.json").exists()
    out = tmp_path / "eval"
    assert main(["eval", "--model", str(tmp_path / "runs/seed_0"), "--scenario", "random",
                 "--episodes", "5", "--n-envs", "2", "--out", str(out), "--no-progress"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert {"goal_rate", "collision_rate", "timeout_rate", "pv", "dr_mean", "dr_std",
            "episodes"} <= set(metrics)
    assert metrics["episodes"] == 5
    assert metrics["goal_rate"] + metrics["collision_rate"] + metrics["timeout_rate"] == \
        pytest.approx(100.0)
    ep = np.load(out / "episodes.npz")
    assert ep["robot_pos"].shape == (5, 201, 2) and ep["human_pos"].shape == (5, 201, 9, 2)
    for key in ("robot_vel", "human_vel", "length", "outcome", "goal", "robot_radius",
                "human_radius", "proxemic_radius", "awareness"):
        assert key in ep.files
    assert np.isnan(ep["robot_pos"][0, ep["length"][0] + 1:]).all()


def test_cli_reports_bad_input_cleanly(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["eval", "--model", str(tmp_path / "missing"), "--scenario", "random",
              "--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    assert "does not exist" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["train", "--algo", "spiking-ppo-sd", "--scenario", "random", "--steps", "0",
              "--out", str(tmp_path / "x")])


@pytest.mark.parametrize("algo", ["spiking-ppo-sd", "si-ppo"])
def test_cli_energy_writes_report_and_chart(trained, tmp_path, algo):
    out = tmp_path / "energy"
    assert main(["energy", "--model", str(trained[algo]), "--scenario", "circle_crossing",
                 "--episodes", "3", "--n-envs", "3", "--out", str(out), "--no-progress"]) == 0
    report = json.loads((out / "energy.json").read_text())
    kinds = {name: dev.kind for name, dev in devices().items()}
    expected = {n for n, k in kinds.items() if k == "conventional"}
    if algo == "spiking-ppo-sd":
        expected |= {n for n, k in kinds.items() if k == "neuromorphic"}
        assert report["layers"] and report["layers"][0]["layer"] == "sfe.0"
        # event-driven devices cost less than their dense synops would
        d = report["devices"]
        assert d["loihi"]["synops_mean"] <= d["gpu"]["synops_mean"]
    assert set(report["devices"]) == expected
    for v in report["devices"].values():
        assert v["energy_uj_mean"] > 0 and v["energy_uj_std"] >= 0
    assert (out / "energy.png").stat().st_size > 5000


def test_cli_render_png_and_gif(trained, tmp_path):
    run = str(trained["spiking-ppo-sd"])
    png, gif = tmp_path / "t.png", tmp_path / "t.gif"
    assert main(["render", "--model", run, "--scenario", "random", "--seed", "2",
                 "--out", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert main(["render", "--model", run, "--scenario", "random", "--seed", "2",
                 "--out", str(gif), "--video"]) == 0
    assert gif.read_bytes()[:3] == b"GIF"


def test_a_folder_holding_a_run_needs_resume_or_force(tmp_path, capsys):
    run = small_run(tmp_path, "spiking-ppo-sd", steps=64)
    spec = (run / "policy.json").read_text()
    with pytest.raises(ValueError, match="already holds a run .*--resume.*--force"):
        small_run(tmp_path, "spiking-ppo-sd", steps=64, out=run)
    assert (run / "policy.json").read_text() == spec  # nothing lost
    (run / "notes.txt").write_text("mine")
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 1, 64, None, "orca", SMALL)
    train_run(config, run, progress=False, force=True)
    assert json.loads((run / "policy.json").read_text())["seed"] == 1
    assert (run / "notes.txt").read_text() == "mine"  # --force deletes run files only
    assert len((run / "training_curve.csv").read_text().splitlines()) == 2  # a fresh curve


@pytest.mark.parametrize("spec_text, message", [
    ("{broken", "policy.json is not valid JSON"),
    ('{"format": "sinrl-policy-v1", "algo": "spiking-ppo-sd", "obs_config": {}}',
     "has no sha256"),
])
def test_cli_names_the_broken_model_file(trained, tmp_path, capsys, spec_text, message):
    import shutil

    run = shutil.copytree(trained["spiking-ppo-sd"], tmp_path / "m")
    (run / "policy.json").write_text(spec_text)
    with pytest.raises(SystemExit) as exc:
        main(["eval", "--model", str(run), "--scenario", "random", "--out",
              str(tmp_path / "e"), "--no-progress"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and message in err and str(run) in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_cli_resume_with_other_settings_lists_them(tmp_path, capsys):
    cfg = tmp_path / "small.json"
    cfg.write_text(json.dumps(SMALL))
    base = ["train", "--algo", "spiking-ppo-sd", "--steps", "128", "--config", str(cfg),
            "--out", str(tmp_path / "run"), "--no-progress"]
    assert main([*base, "--scenario", "random"]) == 0
    spec = (tmp_path / "run/policy.json").read_text()
    with pytest.raises(SystemExit) as exc:
        main([*base, "--scenario", "circle_crossing", "--resume"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "scenario ('random' -> 'circle_crossing')" in err
    with pytest.raises(SystemExit):
        main([*base, "--scenario", "random"])  # neither --resume nor --force
    assert "already holds a run" in capsys.readouterr().err
    assert (tmp_path / "run/policy.json").read_text() == spec  # nothing lost


@pytest.mark.parametrize("ppo, message", [({"batch_size": 1}, "from 2"),
                                          ({"batch_size": 1_000_000}, "to the rollout")])
def test_a_batch_size_sb3_would_only_warn_about_is_refused(ppo, message):
    with pytest.raises(ValueError, match=message):
        resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", {"ppo": ppo})


def test_a_resumed_run_agrees_up_to_its_checkpoint_then_meets_other_episodes(tmp_path):
    """What docs/runs.md says a resume keeps: up to the checkpoint the run is the
    uninterrupted one (the same weights there); after it the environments start fresh
    episodes, so the final weights differ. (A constant learning rate: a decaying one runs
    over the run's steps, which the resume changes here.)"""
    from safetensors.torch import load_file

    constant = {**SMALL, "ppo": {**SMALL["ppo"], "lr_final_fraction": 1.0}}
    whole = small_run(tmp_path, "spiking-ppo-sd", steps=1024, out=tmp_path / "whole",
                      overrides=constant)
    half = small_run(tmp_path, "spiking-ppo-sd", steps=512, out=tmp_path / "resumed",
                     overrides=constant)
    small_run(tmp_path, "spiking-ppo-sd", steps=1024, out=half, resume=True, overrides=constant)

    def weights(path):
        return load_file(str(path))

    at = "checkpoints/ckpt_512_steps/policy.safetensors"
    same, later = weights(whole / at), weights(half / at)
    assert same.keys() == later.keys()
    assert all(torch.equal(same[k], later[k]) for k in same)
    end_a, end_b = weights(whole / "model.safetensors"), weights(half / "model.safetensors")
    assert any(not torch.equal(end_a[k], end_b[k]) for k in end_a)


MIXED = {**SMALL, "obs": {"max_obstacles": 2},
         "mix": {"parts": [{"share": 0.25, "sim": {"scenario": "room"}},
                           {"share": 0.25, "sim": {"scenario": "univ",
                                                   "human_model": "replay_reactive"}}]}}


def test_a_mixed_run_trains_on_every_part_and_resumes(tmp_path):
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", MIXED)
    assert config["mix"]["parts"][1]["sim"]["scenario"] == "univ"
    run = train_run(config, tmp_path / "mixed", progress=False, checkpoint_every=128)
    assert json.loads((run / "config.json").read_text())["mix"] == config["mix"]
    longer = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 384, None, "orca", MIXED)
    train_run(longer, run, resume=True, progress=False)
    assert json.loads((run / "policy.json").read_text())["timesteps"] == 384
    other = json.loads(json.dumps(longer))
    other["mix"]["parts"][0]["share"] = 0.5
    with pytest.raises(ValueError, match="settings differ"):
        train_run(other, run, resume=True, progress=False)


def test_a_run_saved_before_mixes_existed_resumes(tmp_path):
    run = small_run(tmp_path, "spiking-ppo-sd", steps=256)
    saved = json.loads((run / "config.json").read_text())
    del saved["mix"]  # what a config.json from before the mix holds
    (run / "config.json").write_text(json.dumps(saved))
    small_run(tmp_path, "spiking-ppo-sd", steps=384, resume=True, out=run)
    assert json.loads((run / "policy.json").read_text())["timesteps"] == 384


@pytest.mark.parametrize(("overrides", "message"), [
    ({"mix": MIXED["mix"], "curriculum": {"fraction": 0.5}}, "cannot be combined"),
    ({"mix": {"parts": [{"share": 0.5, "sim": {"scenario": "nowhere"}}]}},
     "unknown scenario 'nowhere'"),
    ({"mix": MIXED["mix"], "ppo": {"n_envs": 2, "batch_size": 64}}, "need more than"),
])
def test_bad_mixes_are_refused_before_training(overrides, message):
    with pytest.raises(ValueError, match=message):
        resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", overrides)


RESIDUAL = {**SMALL, "imitation": {"episodes": 0}, "action": {"base": "orca"},
            "obs": {"extra": ["planner_action"]}}


def test_a_residual_run_corrects_the_orca_robot_and_is_evaluated_as_one(tmp_path):
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", RESIDUAL)
    assert config["action"]["base"] == "orca" and tuple(config["ppo"]["action_bias_init"]) == (0, 0)
    run = train_run(config, tmp_path / "residual", progress=False)
    policy = load_policy(run)
    assert policy.action_config.residual and policy.spec["action"] == config["action"]
    out = policy.mlp_extractor.san.blocks[-1]
    with torch.no_grad():  # no correction left: the ORCA robot's episodes
        out.synapse.weight.zero_()
        out.bias.zero_()
    ours, _ = evaluate(policy, "circle_crossing", 12, seed=3)
    orca, _ = evaluate(load_policy("orca"), "circle_crossing", 12, seed=3)
    for key in ("goal_rate", "collision_rate", "dr_mean", "pv"):
        assert ours[key] == pytest.approx(orca[key]), key


@pytest.mark.parametrize("overrides, message", [
    ({"action": {"base": "orca"}, "imitation": {"episodes": 4}}, "without imitation"),
    ({"action": {"base": "orca", "scale": 0}}, "action.scale"),
])
def test_bad_residual_settings_are_refused(overrides, message):
    with pytest.raises(ValueError, match=message):
        resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", overrides)


def test_a_direct_action_run_keeps_the_papers_config():
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", {})
    assert "action" not in config and tuple(config["ppo"]["action_bias_init"]) == (1, 0)


def test_a_preset_lies_between_the_defaults_and_the_overrides():
    def resolve(algo, overrides):
        return resolve_config(algo, "circle_crossing", 0, 256, None, "orca", overrides)

    paper = resolve("spiking-ppo-sd", {"preset": "paper"})
    assert paper["preset"] == "paper" and paper["ppo"] == asdict(PPOConfig())
    assert paper["imitation"]["dagger_rounds"] == 0
    fast = resolve("spiking-ppo-sd", {})  # SD's default: the confirmed study settings
    assert fast["preset"] == "fast"
    trial = json.loads((ROOT / "docs/experiments/fast/seeds2_trial_7.json").read_text())
    for name, values in trial.items():
        assert {k: fast[name][k] for k in values} == values, name
    mine = resolve("spiking-ppo-sd", {"ppo": {"n_epochs": 3}})
    assert mine["ppo"]["n_epochs"] == 3 and mine["ppo"]["n_envs"] == FAST["ppo"]["n_envs"]
    for other in ("spiking-ppo-cuba", "si-ppo", "sarl"):  # no study of theirs: the paper's
        assert resolve(other, {})["preset"] == "paper"
    with pytest.raises(ValueError, match="spiking-ppo-cuba preset.*'quick'.*paper"):
        resolve("spiking-ppo-cuba", {"preset": "quick"})


def test_a_preset_sets_only_its_approach_s_own_sections():
    with pytest.raises(ValueError, match="preset 'x' sets \\['sim'\\]"):
        Approach("a", "b", "observation", lambda spec: None, sections=("ppo",),
                 presets={"paper": {}, "x": {"sim": {"scenario": "random"}}})
    with pytest.raises(ValueError, match="presets need 'paper'"):
        Approach("a", "b", "observation", lambda spec: None, presets={"x": {}})


def test_a_run_saved_before_presets_resumes_as_the_paper_s(tmp_path):
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca",
                            {"preset": "paper"})
    old = {k: v for k, v in config.items() if k != "preset"}
    assert checkpoints.config_differences(checkpoints.without_added(old),
                                          checkpoints.without_added(config)) == []
    fast = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", {})
    assert "preset (None -> 'fast')" in checkpoints.config_differences(
        checkpoints.without_added(old), checkpoints.without_added(fast))


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has a GPU")
def test_a_gpu_this_machine_lacks_is_refused_before_training():
    with pytest.raises(ValueError, match="no CUDA GPU"):
        resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", {},
                       device="cuda")
    with pytest.raises(ValueError, match="unknown device"):
        resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", {},
                       device="gpu0")
    with pytest.raises(ValueError, match="CPU only"):
        resolve_config("sarl", "circle_crossing", 0, 256, None, "orca", {}, device="cuda")


@pytest.mark.parametrize("algo", ["spiking-ppo-sd", "spiking-ppo-cuba"])
def test_a_run_trains_with_the_kernels_a_gpu_runs(tmp_path, algo):
    from sinrl.snn.neurons import torch_kernels_on_cpu

    with torch_kernels_on_cpu():  # the PyTorch kernels and the blocks, as on a GPU
        run = small_run(tmp_path, algo, steps=256)
    policy = load_policy(run)
    obs = sinrl.make_vec_env("circle_crossing", 4, seed=0).reset()
    action = policy.predict(obs, deterministic=True)[0]
    assert action.shape == (4, 2) and np.isfinite(action).all()


def test_a_decaying_learning_rate_ends_at_its_fraction(tmp_path):
    from sinrl.train.runner import build_model, learn

    lr = 3e-4
    overrides = {**SMALL, "ppo": {**SMALL["ppo"], "learning_rate": lr,
                                  "lr_final_fraction": 0.25}, "imitation": {"episodes": 0}}
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", overrides)
    model, remaining = build_model(config, tmp_path)
    assert model.lr_schedule(1.0) == pytest.approx(lr)
    assert model.lr_schedule(0.5) == pytest.approx(lr * 0.625)
    learn(model, config, tmp_path, remaining, progress=False)  # two rollouts of 128 steps
    # the last update ran with the whole run's steps taken: the final fraction
    assert model.policy.optimizer.param_groups[0]["lr"] == pytest.approx(lr * 0.25)
    constant = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca",
                              {**SMALL, "preset": "paper"})
    assert constant["ppo"]["lr_final_fraction"] == 1.0  # the paper's: a constant rate


def test_a_bfloat16_update_runs_its_backward_in_bfloat16(tmp_path, monkeypatch):
    from sinrl.snn import sd_path
    from sinrl.train.runner import build_model, learn

    overrides = {**SMALL, "ppo": {**SMALL["ppo"], "update_precision": "bfloat16"},
                 "imitation": {"episodes": 0}}
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", overrides)
    model, remaining = build_model(config, tmp_path)
    seen = []
    real = sd_path._SDPath.forward

    def forward(ctx, *args):
        seen.append(sd_path._BACKWARD_DTYPE[-1])
        return real(ctx, *args)

    monkeypatch.setattr(sd_path._SDPath, "forward", staticmethod(forward))
    learn(model, config, tmp_path, remaining, progress=False)
    assert seen and set(seen) == {torch.bfloat16}  # every update's minibatch
    assert sd_path._BACKWARD_DTYPE == [torch.float32]  # and back to float32 after it
    with pytest.raises(ValueError, match="update_precision"):
        resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca",
                       {"ppo": {"update_precision": "float16"}})
