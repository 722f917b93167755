"""Simulator throughput: env-steps/s of the batched VecEnv next to a loop of pyrvo simulators.

Setting: ``random`` scenario (10 agents), ORCA humans, uniformly random actions, episodes
auto-reset. The pyrvo loop is the CrowdNav way of stepping ORCA: one RVO2 simulator per env,
stepped from Python; it only moves the agents (no observation, reward or collision check),
so the comparison favours it.

Obstacles: ``room`` (the same 10 agents, four walls and four columns, routes around them,
the observation with 4 obstacle slots) beside ``random`` at 256 envs, measured alternately
in the same run; the cost of obstacles is their ratio.

Residual actions: circle crossing at 16 envs (the training's batch) with the ORCA robot's
action as the residual's base (``action.base = "orca"``, its action in the observation)
beside the plain env, alternated; the planner's cost is their ratio.

    python benchmarks/bench_sim.py [--json] [--seconds S] [--out FILE]
"""

from __future__ import annotations

import os
import platform
import sys
import time

import numba
import numpy as np
from common import emit, parser

import sinrl
from sinrl.envs.action import PLANNER_FEATURE
from sinrl.sim import SimConfig, sample_layout


def vec_env_rate(n_envs: int, seconds: float, scenario: str = "random",
                 max_obstacles: int = 0, residual: bool = False) -> float:
    extra = (PLANNER_FEATURE,) if residual else ()
    obs = sinrl.envs.ObservationConfig(max_obstacles=max_obstacles, extra=extra)
    action = sinrl.envs.ActionConfig(base="orca") if residual else None
    env = sinrl.make_vec_env(scenario, n_envs, seed=0, obs_config=obs, action_config=action)
    env.reset()
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (64, n_envs, 2)).astype(np.float32)
    for k in range(20):  # warm-up (numba dispatch, caches)
        env.step(acts[k % 64])
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for k in range(16):
            env.step(acts[(steps + k) % 64])
        steps += 16
    return steps * n_envs / (time.perf_counter() - start)


def pyrvo_loop_rate(n_envs: int, seconds: float) -> float:
    import pyrvo

    cfg = SimConfig(scenario="random")
    o = cfg.orca
    rng = np.random.default_rng(0)
    sims, goals, speeds = [], [], []
    for _ in range(n_envs):
        lay = sample_layout(cfg, rng)
        sim = pyrvo.RVOSimulator()
        sim.set_time_step(cfg.dt)
        for i in range(cfg.agents):
            sim.add_agent(tuple(lay.start[i]), o.neighbor_dist, o.max_neighbors, o.time_horizon,
                          o.time_horizon, cfg.radius + lay.proxemic[i], float(lay.v_pref[i]))
        sims.append(sim)
        goals.append(lay.goal)
        speeds.append(lay.v_pref)
    n = cfg.agents
    pos = np.zeros((n_envs, n, 2))
    vel = np.zeros((n_envs, n, 2))
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        robot_v = rng.uniform(0, 1, (n_envs, 2))
        for e, sim in enumerate(sims):
            p0 = sim.get_agent_position(0).to_tuple()
            sim.set_agent_velocity(0, tuple(robot_v[e]))
            sim.set_agent_position(0, (p0[0] + 0.25 * robot_v[e, 0], p0[1] + 0.25 * robot_v[e, 1]))
            for i in range(1, n):
                p = sim.get_agent_position(i).to_tuple()
                d = goals[e][i] - p
                dist = float(np.hypot(d[0], d[1]))
                scale = min(speeds[e][i], dist / 0.25) / dist if dist > 1e-9 else 0.0
                sim.set_agent_pref_velocity(i, (d[0] * scale, d[1] * scale))
            sim.do_step()
            for i in range(n):
                pos[e, i] = sim.get_agent_position(i).to_tuple()
                vel[e, i] = sim.get_agent_velocity(i).to_tuple()
        steps += 1
    return steps * n_envs / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> dict:
    cli = parser(__doc__)
    cli.add_argument("--seconds", type=float, default=3.0, help="time per measurement")
    args = cli.parse_args(argv)
    rates = {str(n): vec_env_rate(n, args.seconds) for n in (1, 16, 256)}
    loop = pyrvo_loop_rate(64, args.seconds)
    open_floor, walled, plain, residual = [], [], [], []
    for _ in range(3):  # alternated, so that a change of machine speed hits both alike
        open_floor.append(vec_env_rate(256, args.seconds))
        walled.append(vec_env_rate(256, args.seconds, "room", 4))
        plain.append(vec_env_rate(16, args.seconds, "circle_crossing"))
        residual.append(vec_env_rate(16, args.seconds, "circle_crossing", residual=True))
    result = {"sinrl_env_steps_per_s": {k: round(v, 1) for k, v in rates.items()},
              "pyrvo_loop_env_steps_per_s": round(loop, 1),
              "ratio_at_256": round(rates["256"] / loop, 2),
              "room_env_steps_per_s_at_256": round(float(np.median(walled)), 1),
              "random_env_steps_per_s_at_256": round(float(np.median(open_floor)), 1),
              "obstacle_cost_ratio": round(float(np.median(open_floor) / np.median(walled)), 2),
              "residual_env_steps_per_s_at_16": round(float(np.median(residual)), 1),
              "plain_env_steps_per_s_at_16": round(float(np.median(plain)), 1),
              "residual_cost_ratio": round(float(np.median(plain) / np.median(residual)), 2)}
    machine = f"{platform.machine()}, {os.cpu_count()} cores, numba {numba.__version__}"
    print("| n_envs | sinrl VecEnv env-steps/s | pyrvo loop env-steps/s | ratio |")
    print("|---:|---:|---:|---:|")
    for n, v in rates.items():
        print(f"| {n} | {v:,.0f} | {loop:,.0f} | {v / loop:.1f}x |")
    print(f"\nroom (walls, columns, routes, 4 obstacle slots) at 256 envs: "
          f"{result['room_env_steps_per_s_at_256']:,.0f} env-steps/s against random's "
          f"{result['random_env_steps_per_s_at_256']:,.0f}: obstacles cost "
          f"{result['obstacle_cost_ratio']:.2f}x the obstacle-free step")
    print(f"residual on the ORCA robot, circle crossing at 16 envs: "
          f"{result['residual_env_steps_per_s_at_16']:,.0f} env-steps/s against the plain env's "
          f"{result['plain_env_steps_per_s_at_16']:,.0f}: the planner costs "
          f"{result['residual_cost_ratio']:.2f}x the plain step")
    return emit(result, args, saved={**result, "machine": machine})


if __name__ == "__main__":
    main(sys.argv[1:])
