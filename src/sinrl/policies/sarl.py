"""SARL (Chen et al. 2019, the CrowdNav policy): an attention value network and a one-step
lookahead over a discrete unicycle action set.

* :func:`joint_state`: CrowdNav's rotated joint state, ``(..., n, 13)``: per human the robot's
  ``[d_g, v_pref, theta, r, v_x, v_y]`` in the frame whose x axis points at the goal, then the
  human's ``[p_x, p_y, v_x, v_y, r, d, r + r_0]`` relative to the robot in that frame. It uses
  only what a robot observes (positions, velocities, body radii).
* :class:`ValueNetwork`: per-human MLP embedding (150-100), attention scores from the
  embedding and the mean embedding (the global state, 100-100-1), softmax pooling of a second
  MLP's features (100-50), value MLP on the robot's state and the pooled feature
  (150-100-100-1): the sizes of CrowdNav's ``sarl`` config.
* :func:`action_set`: speed 0 and 5 speeds spaced exponentially in ``(0, v_pref]``, each with
  17 heading changes evenly in ``[-max_dtheta, max_dtheta]``: 102 actions. CrowdNav's
  unicycle set (5 x 16 + stop) is changed in two ways (PD): 17 rotations so that straight
  ahead is one, and turning in place (our unicycle can; CrowdNav's set cannot re-orient
  without moving).
* :meth:`SarlPolicy.bounded`: ``V(s')`` is clipped to the largest return the reward allows;
  without it an overestimate beside the goal made standing still beat entering the goal zone
  (measured: ``docs/decisions.md``, SARL). ``SarlConfig.ceiling`` says which largest return:
  ``undiscounted`` (the default, what the README's SARL runs trained with) or ``discounted``
  (the goal bonus discounted by :func:`steps_to_goal`, so that a clipped value still prefers
  turning toward the goal to standing still; trained once, it did not make SARL pass the
  empty room: ``docs/training.md``, the SARL empty-room check).
* :class:`SarlPolicy`: for every env and action at once, the robot moves (unicycle), the humans
  keep their velocity for one step, the reward of that step is estimated with the socially
  integrated reward (humans' proxemic radii unknown: ``assumed_proxemic``, PD 0.5 m, the
  middle of their range), and ``Q = r + gamma V(s')`` (no bootstrap where the step ends the
  episode). One forward pass of the value network covers all envs' lookaheads.

Written here because no maintained library provides SARL (CrowdNav is Python 3.6-era research
code tied to its own simulator).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from sinrl.configs import check_choice, check_range, check_types, from_mapping
from sinrl.envs.core import to_command
from sinrl.envs.reward import RewardConfig, reward_terms
from sinrl.sim.config import SimConfig
from sinrl.sim.dynamics import (
    COLLISION,
    GOAL,
    OBSTACLE,
    RUNNING,
    swept_distances,
    wrap_angle,
)
from sinrl.sim.obstacles import nearest_points, wall_hits
from sinrl.sim.state import CrowdState

SELF_FEATURES, HUMAN_FEATURES = 6, 7
JOINT_FEATURES = SELF_FEATURES + HUMAN_FEATURES
#: the largest returns ``V(s')`` may be clipped to (``SarlConfig.ceiling``, ``SarlPolicy.bounded``)
CEILINGS = ("undiscounted", "discounted")


@dataclass(frozen=True)
class SarlConfig:
    """SARL's network sizes, action set and lookahead constants (CrowdNav's where it has one).

    ``gamma`` is the discount per step, PD 0.99 as for PPO, so that both learn the same
    discounted return of the same reward (CrowdNav discounts ``0.9 ** (dt v_pref)`` per step,
    0.975-0.987 here).
    """

    mlp1: tuple[int, ...] = (150, 100)
    mlp2: tuple[int, ...] = (100, 50)
    attention: tuple[int, ...] = (100, 100)
    mlp3: tuple[int, ...] = (150, 100, 100)
    global_state: bool = True
    speeds: int = 5
    rotations: int = 17
    gamma: float = 0.99
    assumed_proxemic: float = 0.5
    ceiling: str = "undiscounted"

    def __post_init__(self) -> None:
        check_types(self, "sarl")
        check_choice("sarl.ceiling", self.ceiling, CEILINGS)
        check_range("sarl.speeds", self.speeds, 1)
        check_range("sarl.rotations", self.rotations, 1)
        check_range("sarl.gamma", self.gamma, 0.0, 1.0)
        check_range("sarl.assumed_proxemic", self.assumed_proxemic, 0.0)
        for name in ("mlp1", "mlp2", "attention", "mlp3"):
            if not getattr(self, name) or min(getattr(self, name)) < 1:
                raise ValueError(f"sarl.{name} needs at least one layer of width >= 1, got "
                                 f"{getattr(self, name)!r}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SarlConfig:
        """From JSON; unknown keys and wrong types are refused."""
        return from_mapping(cls, data, "sarl")


def action_set(speeds: int = 5, rotations: int = 17) -> np.ndarray:
    """``((speeds + 1) * rotations, 2)`` normalized actions: speed 0 (turning in place) and
    ``speeds`` exponentially spaced speeds, each with every heading change; row
    ``rotations // 2`` (odd ``rotations``) is standing still."""
    frac = (np.exp(np.arange(1, speeds + 1) / speeds) - 1.0) / (math.e - 1.0)
    frac = np.concatenate([[0.0], frac])
    turn = np.linspace(-1.0, 1.0, rotations) if rotations > 1 else np.zeros(1)
    grid = np.stack(np.meshgrid(2.0 * frac - 1.0, turn, indexing="ij"), -1).reshape(-1, 2)
    return grid.astype(np.float32)


def joint_state(pos: np.ndarray, vel: np.ndarray, heading: np.ndarray, goal: np.ndarray,
                v_pref: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """CrowdNav's rotated joint state ``(..., n, 13)`` float32.

    Args:
        pos, vel: ``(..., N, 2)`` agents (robot at 0); heading: ``(...)`` robot heading;
        goal: ``(..., 2)`` robot goal; v_pref: ``(...)`` robot speed; radius: ``(..., N)``.
    """
    dx, dy = goal[..., 0] - pos[..., 0, 0], goal[..., 1] - pos[..., 0, 1]
    rot = np.arctan2(dy, dx)
    c, s = np.cos(rot)[..., None], np.sin(rot)[..., None]

    def rotate(x, y):
        return x * c + y * s, y * c - x * s

    rvx, rvy = rotate(vel[..., :1, 0], vel[..., :1, 1])
    n = pos.shape[-2] - 1
    own = [np.hypot(dx, dy)[..., None], v_pref[..., None], (heading - rot)[..., None],
           radius[..., :1], rvx, rvy]
    rel_x, rel_y = pos[..., 1:, 0] - pos[..., :1, 0], pos[..., 1:, 1] - pos[..., :1, 1]
    px, py = rotate(rel_x, rel_y)
    hvx, hvy = rotate(vel[..., 1:, 0], vel[..., 1:, 1])
    human = [px, py, hvx, hvy, radius[..., 1:], np.hypot(rel_x, rel_y),
             radius[..., 1:] + radius[..., :1]]
    own_n = [np.broadcast_to(f, f.shape[:-1] + (n,)) for f in own]
    return np.stack(own_n + human, axis=-1).astype(np.float32)


#: how far behind a robot alone its stand-in human stands, on the line from its goal through
#: it (metres): far beyond every scenario's arena and any lookahead reward
#: (``docs/decisions.md``, SARL: 10 m left a robot turned away from its goal standing still)
ALONE_DISTANCE = 100.0


def state_joint(state: CrowdState) -> np.ndarray:
    """:func:`joint_state` of a simulator state: ``(E, n, 13)``.

    A robot alone gets one standing stand-in human ``ALONE_DISTANCE`` behind it, on the
    line from its goal through it (the attention needs someone to attend to). In the
    network's goal-aligned frame the stand-in is then the same for every action of the
    lookahead, so it favours none, and it never stands between the robot and its goal,
    whichever way the robot faces. A human absent
    from the episode (``state.present`` false, parked kilometres away by a training
    distribution's ``variation``) is such a stand-in too, so that the network never sees
    the parking place's distances (``docs/decisions.md``, SARL). Each obstacle polygon adds
    a standing human of radius 0 at its boundary point nearest to the robot (none in an
    obstacle-free scenario)."""
    pos, vel, radius = state.pos, state.vel, state.radius
    if state.n_polygons:
        near = np.empty((state.n_envs, state.n_polygons, 3))
        nearest_points(np.ascontiguousarray(pos[:, 0]), state.obstacle_vertex,
                       state.obstacle_next, state.obstacle_polygon, state.n_polygons, near)
        points = np.where(np.isfinite(near[..., 2:]), near[..., :2], _stand_in(state))
        pos = np.concatenate([pos, points], axis=1)
        vel = np.concatenate([vel, np.zeros_like(points)], axis=1)
        radius = np.concatenate([radius, np.zeros(points.shape[:2])], axis=1)
        present = np.concatenate([state.present, np.ones(points.shape[:2], np.bool_)], axis=1)
        return _joint_with_absent(state, pos, vel, radius, present)
    return _joint_with_absent(state, pos, vel, radius, state.present)


def _joint_with_absent(state: CrowdState, pos: np.ndarray, vel: np.ndarray,
                       radius: np.ndarray, present: np.ndarray) -> np.ndarray:
    """:func:`joint_state` with the stand-in of :func:`state_joint` for absent agents."""
    if pos.shape[1] == 1:
        pos = np.concatenate([pos, _stand_in(state)], axis=1)
        vel = np.concatenate([vel, np.zeros_like(vel)], axis=1)
        radius = np.concatenate([radius, radius], axis=1)
    elif not present.all():  # the robot (index 0) is always present
        absent = ~present[:, :, None]
        pos = np.where(absent, _stand_in(state), pos)
        vel = np.where(absent, 0.0, vel)
    return joint_state(pos, vel, state.heading, state.goal[:, 0], state.v_pref[:, 0], radius)


def _stand_in(state: CrowdState) -> np.ndarray:
    """``(E, 1, 2)``: the point ``ALONE_DISTANCE`` behind each robot, seen from its goal (a
    robot on its goal: towards -x, as :func:`joint_state`'s frame is then unrotated)."""
    to_goal = state.goal[:, 0] - state.pos[:, 0]
    length = np.linalg.norm(to_goal, axis=-1, keepdims=True)
    ahead = np.where(length > 0.0, to_goal / np.where(length > 0.0, length, 1.0), [1.0, 0.0])
    return (state.pos[:, 0] - ALONE_DISTANCE * ahead)[:, None]


def mlp(sizes: list[int], last_relu: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if last_relu or i < len(sizes) - 2:
            layers.append(nn.ReLU(inplace=True))
    return nn.Sequential(*layers)


class ValueNetwork(nn.Module):
    """SARL's value network: ``(B, n, 13)`` joint states to ``(B,)`` values."""

    def __init__(self, config: SarlConfig | None = None) -> None:
        super().__init__()
        c = config or SarlConfig()
        self.config = c
        self.mlp1 = mlp([JOINT_FEATURES, *c.mlp1], last_relu=True)
        self.mlp2 = mlp([c.mlp1[-1], *c.mlp2], last_relu=False)
        width = c.mlp1[-1] * (2 if c.global_state else 1)
        self.attention = mlp([width, *c.attention, 1], last_relu=False)
        self.mlp3 = mlp([SELF_FEATURES + c.mlp2[-1], *c.mlp3, 1], last_relu=False)

    def forward(self, joint: torch.Tensor) -> torch.Tensor:
        if joint.shape[1] == 0:
            raise ValueError("ValueNetwork needs at least one human (state_joint gives a robot "
                             "alone a stand-in)")
        own = joint[:, 0, :SELF_FEATURES]
        embed = self.mlp1(joint)  # (B, n, 100)
        feature = self.mlp2(embed)  # (B, n, 50)
        weights = self.attention_weights(joint, embed)  # (B, n)
        crowd = (weights[:, :, None] * feature).sum(dim=1)
        return self.mlp3(torch.cat([own, crowd], dim=1)).squeeze(-1)

    def attention_weights(self, joint: torch.Tensor,
                          embed: torch.Tensor | None = None) -> torch.Tensor:
        """``(B, n)`` softmax attention over the humans.

        The score MLP's first layer sees ``[e_i, mean_j e_j]``; it is applied as
        ``W_e e_i + W_g mean(e)`` (the same linear map, without building the concatenation).
        """
        embed = self.mlp1(joint) if embed is None else embed
        first, rest = self.attention[0], self.attention[1:]
        width = embed.shape[-1]
        hidden = nn.functional.linear(embed, first.weight[:, :width], first.bias)
        if self.config.global_state:
            pooled = nn.functional.linear(embed.mean(dim=1), first.weight[:, width:])
            hidden = hidden + pooled[:, None]
        return torch.softmax(rest(hidden).squeeze(-1), dim=1)


def one_step_lookahead(state: CrowdState, actions: np.ndarray, sim_config: SimConfig,
                       reward_config: RewardConfig, assumed_proxemic: float
                       ) -> tuple[CrowdState, np.ndarray, np.ndarray]:
    """Every env's state after each action with humans at constant velocity.

    Returns the predicted states flattened to ``E * A`` envs (env-major), the estimated
    rewards ``(E, A)`` and whether each step would end the episode ``(E, A)``.
    """
    e, a, n = state.n_envs, len(actions), state.n_agents
    command = to_command(np.tile(actions, (e, 1)), np.repeat(state.v_pref[:, 0], a),
                         sim_config.max_dtheta).reshape(e, a, 2)  # (v, dtheta) as the env
    v = command[..., 0]
    heading = wrap_angle(state.heading[:, None] + command[..., 1])  # (E, A)
    robot_vel = np.stack([v * np.cos(heading), v * np.sin(heading)], -1)  # (E, A, 2)
    pred = CrowdState.zeros(e * a, n, state.obstacle_vertex.shape[1], state.n_polygons)
    pos = np.repeat(state.pos[:, None], a, axis=1)  # (E, A, N, 2)
    vel = np.repeat(state.vel[:, None], a, axis=1)
    vel[:, :, 0] = robot_vel
    gap = swept_distances(pos[:, :, 1:] - pos[:, :, :1], vel[:, :, 1:] - vel[:, :, :1],
                          sim_config.dt)  # (E, A, n)
    pos = pos + vel * sim_config.dt
    pred.pos, pred.vel = pos.reshape(e * a, n, 2), vel.reshape(e * a, n, 2)
    pred.heading = heading.reshape(-1)
    for name in ("goal", "radius", "v_pref", "present", "obstacle_vertex", "obstacle_next",
                 "obstacle_prev", "obstacle_convex", "obstacle_direction", "obstacle_polygon",
                 "obstacle_used"):
        setattr(pred, name, np.repeat(getattr(state, name), a, axis=0))
    pred.proxemic = np.full((e * a, n), assumed_proxemic)
    pred.proxemic[:, 0] = 0.0
    collide = (gap <= state.radius[:, None, :1] + state.radius[:, None, 1:]).any(-1)
    reached = np.linalg.norm(pos[:, :, 0] - state.goal[:, None, 0], axis=-1) \
        <= sim_config.goal_tolerance
    walled = _hits_walls(state, pos[:, :, 0])
    events = np.where(collide, COLLISION, np.where(
        walled, OBSTACLE, np.where(reached, GOAL, RUNNING))).astype(np.int8)
    prev = np.repeat(state.goal_distance(), a)
    reward = reward_terms(prev, pred, events.reshape(-1), reward_config).sum(1).reshape(e, a)
    return pred, reward, events != RUNNING


def _hits_walls(state: CrowdState, after: np.ndarray) -> np.ndarray:
    """``(E, A)``: whether the robot's straight move to each of ``after`` ``(E, A, 2)``
    touches an obstacle (the simulator's check)."""
    hit = np.zeros(after.shape[:2], np.bool_)
    if state.obstacle_vertex.shape[1]:
        wall_hits(state.obstacle_vertex, state.obstacle_next,
                  np.ascontiguousarray(state.pos[:, 0]), np.ascontiguousarray(after),
                  np.ascontiguousarray(state.radius[:, 0]), hit)
    return hit


def steps_to_goal(distance: torch.Tensor, v_pref: torch.Tensor, heading_offset: torch.Tensor,
                  sim_config: SimConfig) -> torch.Tensor:
    """The fewest steps ``(B,)`` in which a unicycle robot ``distance`` from its goal, its
    heading ``heading_offset`` off the goal's direction, can enter the goal zone (all ``(B,)``).

    A step whose heading (turned by at most ``max_dtheta`` first) is 90° or more off the goal
    takes the robot no nearer, and driving only turns the goal further aside, so the first
    ``floor((|offset| - 90°) / max_dtheta)`` steps make no progress; then covering
    ``distance - goal_tolerance`` at ``v_pref`` per ``dt`` takes the rest (at least one).
    """
    reach = (distance - sim_config.goal_tolerance).clamp(min=0.0)
    travel = torch.ceil(reach / (v_pref * sim_config.dt)).clamp(min=1.0)
    offset = torch.remainder(heading_offset + math.pi, 2.0 * math.pi) - math.pi
    turn = torch.floor((offset.abs() - math.pi / 2).clamp(min=0.0) / sim_config.max_dtheta)
    return travel + turn


class SarlPolicy:
    """SARL acting by one-step lookahead (batched over envs and actions).

    ``predict_state(state, sim_config)`` gives ``(E, 2)`` normalized actions; ``epsilon`` > 0
    explores (uniformly random actions, from ``rng``).
    """

    #: what it acts on (declared; read by the rollout): observations or the simulator state
    acts_on = "state"

    def __init__(self, network: ValueNetwork, reward_config: RewardConfig | None = None,
                 spec: dict[str, Any] | None = None) -> None:
        self.network = network
        self.config = network.config
        self.reward_config = reward_config or RewardConfig()
        self.actions = action_set(self.config.speeds, self.config.rotations)
        self.spec = spec or {"algo": "sarl", "obs_config": {}}

    @torch.no_grad()
    def values(self, joint: np.ndarray, sim_config: SimConfig | None = None) -> np.ndarray:
        """``V`` of ``(B, n, 13)`` joint states, ``(B,)``, clipped by :meth:`bounded`."""
        x = torch.from_numpy(joint)
        return self.bounded(self.network(x), x, sim_config).numpy()

    def q_values(self, state: CrowdState, sim_config: SimConfig) -> np.ndarray:
        """``(E, A)`` lookahead values ``r + gamma V(s')`` of every action."""
        pred, reward, terminal = one_step_lookahead(
            state, self.actions, sim_config, self.reward_config, self.config.assumed_proxemic)
        nxt = self.values(state_joint(pred), sim_config).reshape(reward.shape)
        return reward + np.where(terminal, 0.0, self.config.gamma * nxt)

    def bounded(self, values: torch.Tensor, joint: torch.Tensor,
                sim_config: SimConfig | None = None) -> torch.Tensor:
        """``values`` ``(B,)`` of the joint states ``(B, n, 13)`` clipped to the largest
        return the reward allows from each state: the progress reward for the whole distance
        plus the goal bonus (every other term is a penalty), the bonus discounted by the
        fewest steps to the goal (:func:`steps_to_goal`, which needs ``sim_config``) when
        ``config.ceiling`` is ``discounted``. Beside the goal an overestimated ``V`` would
        otherwise make standing still look better than entering the goal zone."""
        c = self.reward_config
        distance = joint[:, 0, 0]
        goal = c.goal
        if self.config.ceiling == "discounted":
            if sim_config is None:
                raise ValueError("the discounted ceiling needs the simulator's step "
                                 "(sim_config)")
            steps = steps_to_goal(distance, joint[:, 0, 1], joint[:, 0, 2], sim_config)
            goal = c.goal * self.config.gamma ** (steps - 1.0)
        return torch.minimum(values, goal + c.progress * distance)

    def predict_state(self, state: CrowdState, sim_config: SimConfig,
                      deterministic: bool = True, epsilon: float = 0.0,
                      rng: np.random.Generator | None = None) -> np.ndarray:
        """``(E, 2)`` normalized actions: the best lookahead action (or a random one with
        probability ``epsilon``)."""
        choice = self.q_values(state, sim_config).argmax(axis=1)
        if epsilon > 0.0:
            rng = rng or np.random.default_rng()
            explore = rng.random(len(choice)) < epsilon
            choice = np.where(explore, rng.integers(len(self.actions), size=len(choice)),
                              choice)
        return self.actions[choice]
