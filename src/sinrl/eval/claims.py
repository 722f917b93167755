"""The paper's claims, checked against a report's numbers.

Each check reads the aggregated rows of :func:`sinrl.pipelines.report.report` and says what we
measured and whether the claim holds. The paper states its claims over its whole table, so
every claim is checked in each training group of the report (the policies trained on one
scenario, beside the untrained references) and holds when it holds in every group measured;
``ours`` names each group's numbers. A claim none of whose groups has its policies is marked
not measured.

1. Spiking-PPO-SD reaches a higher training reward and success than Spiking-PPO-CUBA:
   final training reward (mean of the last tenth of the rollouts' mean episode reward,
   averaged over seeds) and goal rate on the training scenario.
2. Spiking-PPO-SD generalizes better than SI-PPO and SARL to the unseen scenarios: goal rate
   averaged over the scenarios other than the group's training scenario.
3. The socially integrated policies (trained with the socially integrated reward:
   Spiking-PPO-SD/CUBA, SI-PPO) have the lowest PV: on every scenario the lowest PV among
   them is below that of SARL and the ORCA and SFM robots (the blind goal-seeker is left
   out: its collisions end episodes early, which cuts its PV).
4. The robot slows down and passes behind humans: Spiking-PPO-SD's speed near humans is at
   least 10 % below its speed away from them, and it passes behind the human in more than
   half of its encounters (:mod:`sinrl.eval.metrics`), on circle_crossing (the scenario whose
   humans cross the robot's path; the paper's behaviour figure) for the SD of every group.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from sinrl.eval.paper import MAIN_SCENARIO, PAPER_SCENARIOS
from sinrl.train.callbacks import read_curve

SD, CUBA, SIPPO, SARL = "spiking-ppo-sd", "spiking-ppo-cuba", "si-ppo", "sarl"
SOCIALLY_INTEGRATED = (SD, CUBA, SIPPO)
OTHERS = (SARL, "orca", "sfm")
TRAINED_ON = MAIN_SCENARIO
UNTRAINED = "none (model-based)"


def unseen(train: str) -> tuple[str, ...]:
    """The paper's scenarios a policy trained on ``train`` never saw: every other one."""
    return tuple(name for name in PAPER_SCENARIOS if name != train)


#: the circle-crossing group's unseen scenarios
UNSEEN = unseen(TRAINED_ON)


def _cell(rows: Sequence[dict], algo: str, scenario: str, train: str = TRAINED_ON
          ) -> dict | None:
    for r in rows:
        if r["algo"] == algo and r["eval_scenario"] == scenario and r["train_scenario"] in (
                train, UNTRAINED):
            return r
    return None


def final_reward(runs: Sequence[Any], algo: str, train: str = TRAINED_ON) -> float | None:
    """Mean over the seeds trained on ``train`` of the last tenth of their training curve's
    ``ep_reward_mean``."""
    values = []
    for run in runs:
        path = run.path / "training_curve.csv"
        if run.algo == algo and run.train_scenario == train and path.exists():
            reward = read_curve(path).get("ep_reward_mean", np.zeros(0))
            if reward.size:
                values.append(float(reward[-max(len(reward) // 10, 1):].mean()))
    return float(np.mean(values)) if values else None


def _claim(text: str, ours: str | None, holds: bool | None) -> dict[str, Any]:
    return {"claim": text, "ours": ours or "not measured (policies missing)", "holds": holds}


def sd_beats_cuba(main: Sequence[dict], runs: Sequence[Any], train: str = TRAINED_ON
                  ) -> dict[str, Any]:
    text = "Spiking-PPO-SD reaches a higher training reward and success than Spiking-PPO-CUBA"
    reward = {a: final_reward(runs, a, train) for a in (SD, CUBA)}
    goal = {a: _cell(main, a, train, train) for a in (SD, CUBA)}
    if None in reward.values() or None in goal.values():
        return _claim(text, None, None)
    ours = (f"final training reward {reward[SD]:.2f} vs {reward[CUBA]:.2f}; goal on "
            f"{_name(train)} {goal[SD]['goal_mean']:.1f} vs {goal[CUBA]['goal_mean']:.1f} %")
    holds = reward[SD] > reward[CUBA] and goal[SD]["goal_mean"] > goal[CUBA]["goal_mean"]
    return _claim(text, ours, holds)


def sd_generalizes(main: Sequence[dict], train: str = TRAINED_ON) -> dict[str, Any]:
    text = "Spiking-PPO-SD generalizes better than SI-PPO and SARL to the unseen scenarios"
    goal = {}
    for algo in (SD, SIPPO, SARL):
        cells = [_cell(main, algo, sc, train) for sc in unseen(train)]
        if any(c is None for c in cells):
            return _claim(text, None, None)
        goal[algo] = float(np.mean([c["goal_mean"] for c in cells]))
    ours = f"goal on {' and '.join(_name(sc) for sc in unseen(train))} (mean): " + ", ".join(
        f"{a} {v:.1f} %" for a, v in goal.items())
    return _claim(text, ours, goal[SD] > max(goal[SIPPO], goal[SARL]))


def lowest_pv(main: Sequence[dict], train: str = TRAINED_ON) -> dict[str, Any]:
    text = "The socially integrated policies have the lowest PV"
    parts, holds = [], True
    for sc in PAPER_SCENARIOS:
        ours = {a: c["pv_mean"] for a in SOCIALLY_INTEGRATED if (c := _cell(main, a, sc, train))}
        theirs = {a: c["pv_mean"] for a in OTHERS if (c := _cell(main, a, sc, train))}
        if not ours or not theirs:
            return _claim(text, None, None)
        best, rival = min(ours, key=ours.get), min(theirs, key=theirs.get)
        parts.append(f"{_name(sc)}: {best} {ours[best]:.0f} vs {rival} {theirs[rival]:.0f}")
        holds = holds and ours[best] < theirs[rival]
    return _claim(text, "; ".join(parts), holds)


def slows_and_passes_behind(main: Sequence[dict], train: str = TRAINED_ON) -> dict[str, Any]:
    text = "The robot slows down near humans and passes behind them"
    scenario = TRAINED_ON  # where the humans cross the robot's path, in every group
    sd, blind = _cell(main, SD, scenario, train), _cell(main, "goal-seeker", scenario, train)
    if sd is None or not np.isfinite(sd.get("speed_near_humans", np.nan)):
        return _claim(text, None, None)
    slow = 100.0 * (1.0 - sd["speed_near_humans"] / sd["speed_away"])
    ours = (f"Spiking-PPO-SD on {_name(scenario)}: speed near humans "
            f"{sd['speed_near_humans']:.2f} vs away {sd['speed_away']:.2f} of v_pref "
            f"({abs(slow):.0f} % {'slower' if slow >= 0 else 'faster'}); passes behind "
            f"in {sd['pass_behind_rate']:.0f} % of encounters")
    if blind is not None:
        ours += f" (blind goal-seeker: {blind['pass_behind_rate']:.0f} %)"
    return _claim(text, ours, bool(slow >= 10.0 and sd["pass_behind_rate"] > 50.0))


def _name(scenario: str) -> str:
    return scenario.replace("_", " ")


def training_groups(main: Sequence[dict]) -> list[str]:
    """The training scenarios of ``main``'s trained rows, in the paper's order."""
    found = {r["train_scenario"] for r in main}
    return [sc for sc in PAPER_SCENARIOS if sc in found]


def _over_groups(per_group: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """One claim from its check in each training group: measured where any group is, holding
    where every measured group holds."""
    measured = {g: c for g, c in per_group.items() if c["holds"] is not None}
    text = next(iter(per_group.values()))["claim"]
    if not measured:
        return _claim(text, None, None)
    ours = " / ".join(f"trained on {_name(g)}: {c['ours']}" for g, c in measured.items())
    missing = [g for g in per_group if g not in measured]
    if missing:
        ours += " (not measured for " + ", ".join(f"trained on {_name(g)}" for g in missing) + ")"
    return {"claim": text, "ours": ours, "holds": all(c["holds"] for c in measured.values()),
            "groups": {g: c["holds"] for g, c in per_group.items()}}


def check_claims(main: Sequence[dict], runs: Sequence[Any]) -> list[dict[str, Any]]:
    """Every claim of the module docstring on a report's cross-validation rows ``main`` and
    its trained ``runs`` (for the training curves), checked in each training group."""
    groups = training_groups(main) or [TRAINED_ON]
    checks = (lambda g: sd_beats_cuba(main, runs, g), lambda g: sd_generalizes(main, g),
              lambda g: lowest_pv(main, g), lambda g: slows_and_passes_behind(main, g))
    return [_over_groups({g: check(g) for g in groups}) for check in checks]


def claims_markdown(claims: Sequence[dict[str, Any]]) -> str:
    verdict = {True: "holds", False: "does not hold", None: "–"}
    lines = ["| the paper's claim | ours | verdict |", "|---|---|---|"]
    for c in claims:
        groups = c.get("groups", {})
        failed = [_name(g) for g, holds in groups.items() if holds is False]
        note = f" (not when trained on {', '.join(failed)})" if failed and len(groups) > 1 \
            else ""
        lines.append(f"| {c['claim']} | {c['ours']} | {verdict[c['holds']]}{note} |")
    return "\n".join(lines)
