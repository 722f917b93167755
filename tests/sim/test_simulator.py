import numpy as np
import pytest

from sinrl.sim import CrowdSim, SimConfig


def run(seeds, steps=80, scenario="random", model="orca"):
    sim = CrowdSim(SimConfig(scenario=scenario, human_model=model), len(seeds))
    sim.seed(seeds)
    sim.reset()
    rng = np.random.default_rng(123)
    trace = []
    for _ in range(steps):
        cmd = np.tile([rng.uniform(0, 1), rng.uniform(-0.5, 0.5)], (len(seeds), 1))
        events = sim.step(cmd)
        trace.append(sim.state.pos.copy())
        ended = np.flatnonzero(events)
        sim.reset(ended)
    return np.stack(trace)


@pytest.mark.parametrize("model", ["orca", "sfm"])
def test_same_seed_same_episodes(model):
    np.testing.assert_array_equal(run([1, 2, 3], model=model), run([1, 2, 3], model=model))


def test_other_seed_other_episodes():
    assert not np.array_equal(run([1, 2, 3]), run([4, 5, 6]))


def test_env_episodes_do_not_depend_on_the_batch():
    # env 1 of a batch replays a single env with its seed, whatever its neighbours do
    batch = run([7, 8, 9], steps=5)
    single = run([8], steps=5)
    np.testing.assert_array_equal(batch[:, 1], single[:, 0])


def test_reset_replaces_arrays_instead_of_writing_them():
    sim = CrowdSim(SimConfig(), 2)
    sim.seed([0, 1])
    sim.reset()
    old = sim.state.pos
    snapshot = old.copy()
    sim.reset([0])
    np.testing.assert_array_equal(old, snapshot)
    assert not np.array_equal(sim.state.pos[0], snapshot[0])


def test_respawn_gives_humans_new_goals():
    cfg = SimConfig(scenario="random", respawn=True)
    sim = CrowdSim(cfg, 1)
    sim.seed([3])
    sim.reset()
    sim.state.pos[0, 1] = sim.state.goal[0, 1]
    old_goal = sim.state.goal[0, 1].copy()
    sim.step(np.zeros((1, 2)))
    assert not np.allclose(sim.state.goal[0, 1], old_goal)


def test_bad_n_envs():
    with pytest.raises(ValueError, match="n_envs"):
        CrowdSim(SimConfig(), 0)
