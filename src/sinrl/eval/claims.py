"""The paper's claims, checked against a report's numbers.

Each check reads the aggregated rows of :func:`sinrl.pipelines.report.report` (policies trained on
``circle_crossing``, as the paper's table) and says what we measured and whether the claim
holds; a claim whose policies are missing from the report is marked not measured.

1. Spiking-PPO-SD reaches a higher training reward and success than Spiking-PPO-CUBA:
   final training reward (mean of the last tenth of the rollouts' mean episode reward,
   averaged over seeds) and goal rate on the training scenario.
2. Spiking-PPO-SD generalizes better than SI-PPO and SARL to the unseen scenarios: goal rate
   averaged over circle_interaction and random.
3. The socially integrated policies (trained with the socially integrated reward:
   Spiking-PPO-SD/CUBA, SI-PPO) have the lowest PV: on every scenario the lowest PV among
   them is below that of SARL and the ORCA and SFM robots (the blind goal-seeker is left
   out: its collisions end episodes early, which cuts its PV).
4. The robot slows down and passes behind humans: Spiking-PPO-SD's speed near humans is at
   least 10 % below its speed away from them, and it passes behind the human in more than
   half of its encounters (:mod:`sinrl.eval.metrics`), on circle_crossing.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from sinrl.sim import SCENARIOS
from sinrl.train.callbacks import read_curve

SD, CUBA, SIPPO, SARL = "spiking-ppo-sd", "spiking-ppo-cuba", "si-ppo", "sarl"
SOCIALLY_INTEGRATED = (SD, CUBA, SIPPO)
OTHERS = (SARL, "orca", "sfm")
TRAINED_ON = "circle_crossing"
#: the scenarios a policy trained on TRAINED_ON never saw: every other one
UNSEEN = tuple(name for name in SCENARIOS if name != TRAINED_ON)


def _cell(rows: Sequence[dict], algo: str, scenario: str) -> dict | None:
    for r in rows:
        if r["algo"] == algo and r["eval_scenario"] == scenario and r["train_scenario"] in (
                TRAINED_ON, "none (model-based)"):
            return r
    return None


def final_reward(runs: Sequence[Any], algo: str) -> float | None:
    """Mean over the seeds trained on circle_crossing of the last tenth of their training
    curve's ``ep_reward_mean``."""
    values = []
    for run in runs:
        path = run.path / "training_curve.csv"
        if run.algo == algo and run.train_scenario == TRAINED_ON and path.exists():
            reward = read_curve(path).get("ep_reward_mean", np.zeros(0))
            if reward.size:
                values.append(float(reward[-max(len(reward) // 10, 1):].mean()))
    return float(np.mean(values)) if values else None


def _claim(text: str, ours: str | None, holds: bool | None) -> dict[str, Any]:
    return {"claim": text, "ours": ours or "not measured (policies missing)", "holds": holds}


def sd_beats_cuba(main: Sequence[dict], runs: Sequence[Any]) -> dict[str, Any]:
    text = "Spiking-PPO-SD reaches a higher training reward and success than Spiking-PPO-CUBA"
    reward = {a: final_reward(runs, a) for a in (SD, CUBA)}
    goal = {a: _cell(main, a, TRAINED_ON) for a in (SD, CUBA)}
    if None in reward.values() or None in goal.values():
        return _claim(text, None, None)
    ours = (f"final training reward {reward[SD]:.2f} vs {reward[CUBA]:.2f}; goal on circle "
            f"crossing {goal[SD]['goal_mean']:.1f} vs {goal[CUBA]['goal_mean']:.1f} %")
    holds = reward[SD] > reward[CUBA] and goal[SD]["goal_mean"] > goal[CUBA]["goal_mean"]
    return _claim(text, ours, holds)


def sd_generalizes(main: Sequence[dict]) -> dict[str, Any]:
    text = "Spiking-PPO-SD generalizes better than SI-PPO and SARL to the unseen scenarios"
    unseen = {}
    for algo in (SD, SIPPO, SARL):
        cells = [_cell(main, algo, sc) for sc in UNSEEN]
        if any(c is None for c in cells):
            return _claim(text, None, None)
        unseen[algo] = float(np.mean([c["goal_mean"] for c in cells]))
    ours = "goal on circle interaction and random (mean): " + ", ".join(
        f"{a} {v:.1f} %" for a, v in unseen.items())
    return _claim(text, ours, unseen[SD] > max(unseen[SIPPO], unseen[SARL]))


def lowest_pv(main: Sequence[dict]) -> dict[str, Any]:
    text = "The socially integrated policies have the lowest PV"
    parts, holds = [], True
    for sc in ("circle_interaction", TRAINED_ON, "random"):
        ours = {a: c["pv_mean"] for a in SOCIALLY_INTEGRATED if (c := _cell(main, a, sc))}
        theirs = {a: c["pv_mean"] for a in OTHERS if (c := _cell(main, a, sc))}
        if not ours or not theirs:
            return _claim(text, None, None)
        best, rival = min(ours, key=ours.get), min(theirs, key=theirs.get)
        parts.append(f"{sc.replace('_', ' ')}: {best} {ours[best]:.0f} vs {rival} "
                     f"{theirs[rival]:.0f}")
        holds = holds and ours[best] < theirs[rival]
    return _claim(text, "; ".join(parts), holds)


def slows_and_passes_behind(main: Sequence[dict]) -> dict[str, Any]:
    text = "The robot slows down near humans and passes behind them"
    sd, blind = _cell(main, SD, TRAINED_ON), _cell(main, "goal-seeker", TRAINED_ON)
    if sd is None or not np.isfinite(sd.get("speed_near_humans", np.nan)):
        return _claim(text, None, None)
    slow = 100.0 * (1.0 - sd["speed_near_humans"] / sd["speed_away"])
    ours = (f"Spiking-PPO-SD on circle crossing: speed near humans {sd['speed_near_humans']:.2f}"
            f" vs away {sd['speed_away']:.2f} of v_pref ({slow:.0f} % slower); passes behind "
            f"in {sd['pass_behind_rate']:.0f} % of encounters")
    if blind is not None:
        ours += f" (blind goal-seeker: {blind['pass_behind_rate']:.0f} %)"
    return _claim(text, ours, bool(slow >= 10.0 and sd["pass_behind_rate"] > 50.0))


def check_claims(main: Sequence[dict], runs: Sequence[Any]) -> list[dict[str, Any]]:
    """Every claim of the module docstring on a report's cross-validation rows ``main`` and
    its trained ``runs`` (for the training curves)."""
    return [sd_beats_cuba(main, runs), sd_generalizes(main), lowest_pv(main),
            slows_and_passes_behind(main)]


def claims_markdown(claims: Sequence[dict[str, Any]]) -> str:
    verdict = {True: "holds", False: "does not hold", None: "–"}
    lines = ["| the paper's claim | ours | verdict |", "|---|---|---|"]
    lines += [f"| {c['claim']} | {c['ours']} | {verdict[c['holds']]} |" for c in claims]
    return "\n".join(lines)
