"""The cross-validation table in the paper's layout, as CSV, Markdown and LaTeX.

Rows: (training scenario, approach), the training groups in the paper's order (circle
interaction, circle crossing, random) and the untrained references last; column groups:
evaluation scenarios, each with Goal %, Col. %, TO %, PV and DR (mean ± std).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sinrl.eval.paper import PAPER_SCENARIOS, run_label
from sinrl.eval.suite import Condition
from sinrl.files import write_text
from sinrl.sim import SCENARIOS, SimConfig
from sinrl.sim.awareness import ROBUSTNESS_PRESETS

COLUMNS = ("goal", "collision", "timeout", "pv", "dr")
#: beside the distance ratio in every markdown table (means over seeds): the efficiency of
#: the successful episodes and the turning side (of the moving steps with the goal more than
#: 45° off the heading, the share with the goal on the left: a one-sided orbit shows as a
#: number near 0 or 100); the paper's LaTeX layout keeps :data:`COLUMNS`
EFFICIENCY = {"time": "time_to_goal_s", "path": "path_length_success",
              "left": "goal_left_share"}
HEADERS = {"goal": "Goal (%)", "collision": "Col. (%)", "timeout": "TO (%)", "pv": "PV",
           "dr": "DR", "time": "time to goal (s)", "path": "path (m)",
           "left": "goal left (%)"}


def human_settings(sim: SimConfig, agents: bool = True) -> str:
    """One line saying how the humans of ``sim`` behave, for table captions."""
    mix = sim.awareness_mix
    name = sim.awareness if isinstance(sim.awareness, str) else "custom"
    text = f"{sim.human_model.upper()} humans, awareness `{name}` ({mix.describe()})"
    return text + (f", {sim.agents} agents" if agents else "")


def suite_details_markdown(rows: Sequence[dict[str, Any]], labels: dict[str, str]) -> str:
    """Every metric of a suite, one row per policy and condition: Goal, collisions with
    humans and with obstacles, TO (%), PV, DR, time to goal (s), path length (m, over the
    successful episodes) and the turning side (% of the off-goal steps with the goal on the
    robot's left: a one-sided orbit is near 0 or 100)."""
    lines = ["| policy | condition | Goal (%) | Col. humans (%) | Col. obstacles (%) | TO (%) "
             "| PV | DR | time to goal (s) | path (m) | goal on the left (%) |",
             "|---|---|" + "---:|" * 9]
    for r in sorted(rows, key=lambda r: (r["train_scenario"].startswith("none"), r["algo"],
                                         list(labels).index(r["condition"]))):
        label = run_label(r["algo"], r["train_scenario"])
        cells = [number(r.get(key, float("nan")), fmt) for key, fmt in DETAILS]
        lines.append(f"| {label} | {labels[r['condition']]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


#: the columns of :func:`suite_details_markdown` after the policy and the condition
DETAILS = (("goal_mean", ".1f"), ("collision_human_mean", ".1f"),
           ("collision_obstacle_mean", ".1f"), ("timeout_mean", ".1f"), ("pv_mean", ".0f"),
           ("dr_mean", ".2f"), ("time_to_goal_s", ".1f"), ("path_length_success", ".1f"),
           ("goal_left_share", ".0f"))


def number(value: float | None, fmt: str) -> str:
    """``value`` formatted, ``–`` where it is missing or NaN (nothing to measure: no
    success, no step off the goal's direction)."""
    return "–" if value is None or value != value else format(value, fmt)


def suite_humans(conditions: Sequence[Condition], base: SimConfig) -> str:
    """How a suite's humans behave, for its captions: ``base``'s, with the human models its
    conditions set themselves."""
    models = sorted({c.settings["human_model"] for c in conditions
                     if "human_model" in c.settings})
    text = human_settings(base, agents=False)
    if not models:
        return text
    mix = base.awareness_mix
    name = base.awareness if isinstance(base.awareness, str) else "custom"
    return ("the suite's own human models, " + ", ".join(f"`{m}`" for m in models)
            + f"; awareness `{name}` ({mix.describe()}) where they react")


def _cell(entry: dict[str, Any], key: str, latex: bool = False) -> str:
    pm = r" $\pm$ " if latex else " ± "
    if key in EFFICIENCY:
        return number(entry.get(EFFICIENCY[key]), ".1f")
    mean, std = entry[f"{key}_mean"], entry[f"{key}_std"]
    if key == "pv":
        return f"{mean:.0f}" + (f"{pm}{std:.0f}" if entry["seeds"] > 1 else "")
    if key == "dr":
        return f"{mean:.2f}{pm}{std:.2f}"
    return f"{mean:.2f}" + (f"{pm}{std:.2f}" if entry["seeds"] > 1 else "")


#: column order: the paper's scenarios, then the rest of the registry
_ORDER = (*PAPER_SCENARIOS, *(s for s in SCENARIOS if s not in PAPER_SCENARIOS))


def _scenarios(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The evaluation scenarios of ``rows`` in the paper's order."""
    found = {r["eval_scenario"] for r in rows}
    return [s for s in _ORDER if s in found] + sorted(found - set(_ORDER))


def _grid(rows: Sequence[dict[str, Any]]) -> tuple[list[tuple[str, str]], list[str]]:
    """The row keys ``(train_scenario, algo)`` and the evaluation scenarios of ``rows``."""
    order = {sc: i for i, sc in enumerate(_ORDER)}
    keys = sorted({(r["train_scenario"], r["algo"]) for r in rows},
                  key=lambda k: (order.get(k[0], len(order)), k[0], k[1]))
    return keys, _scenarios(rows)


def _lookup(rows, train, algo, ev):
    for r in rows:
        if (r["train_scenario"], r["algo"], r["eval_scenario"]) == (train, algo, ev):
            return r
    return None


def write_csv(rows: Sequence[dict[str, Any]], path: str | Path,
              extra: Sequence[str] = ()) -> Path:
    """One line per row; ``extra``: the columns that tell the row's cell apart beside the
    scenarios (``awareness``, ``n_agents``)."""
    fields = ["train_scenario", "algo", "eval_scenario", *extra, "seeds", "episodes"] + [
        f"{k}_{s}" for k in COLUMNS for s in ("mean", "std")] + list(EFFICIENCY.values())
    buffer = io.StringIO()
    w = csv.DictWriter(buffer, fieldnames=fields, extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    return write_text(path, buffer.getvalue())


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    keys, evals = _grid(rows)
    columns = (*COLUMNS, *EFFICIENCY)
    head = ["training scenario", "approach", "seeds"] + [
        f"{ev.replace('_', ' ')}: {HEADERS[c]}" for ev in evals for c in columns]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for train, algo in keys:
        seeds = {r["seeds"] for r in rows if (r["train_scenario"], r["algo"]) == (train, algo)}
        cells = [train.replace("_", " "), algo, "/".join(str(n) for n in sorted(seeds))]
        for ev in evals:
            r = _lookup(rows, train, algo, ev)
            cells += [_cell(r, c) if r else "–" for c in columns]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def latex(rows: Sequence[dict[str, Any]]) -> str:
    """The table in the paper's layout: one ``multirow`` group per training scenario, split by
    double rules, the highest goal rate of each group and evaluation scenario in bold (needs
    ``\\usepackage{multirow}``)."""
    keys, evals = _grid(rows)
    spec = "|c|c||" + "||".join(["c|c|c|c|c"] * len(evals)) + "|"
    out = [r"\begin{tabular}{" + spec + "}", r"\hline",
           r"\multirow{2}{*}{\textbf{Training Scenario}} & \multirow{2}{*}{\textbf{Approach}} & "
           + " & ".join(rf"\multicolumn{{5}}{{c{'||' if i < len(evals) - 1 else '|'}}}"
                        rf"{{\textbf{{Eval. Scenario: {ev.replace('_', ' ').title()}}}}}"
                        for i, ev in enumerate(evals)) + r" \\",
           rf"\cline{{3-{2 + 5 * len(evals)}}}",
           " & & " + " & ".join(
               " & ".join(HEADERS[c].replace("%", r"\%") for c in COLUMNS) for _ in evals)
           + r" \\", r"\hline"]
    for train in dict.fromkeys(t for t, _ in keys):
        algos = [a for t, a in keys if t == train]
        best = {ev: max((r["goal_mean"] for a in algos if (r := _lookup(rows, train, a, ev))),
                        default=None) for ev in evals}
        out.append(r"\hline")
        for i, algo in enumerate(algos):
            title = train.replace("_", " ").title()
            group = rf"\multirow{{{len(algos)}}}{{*}}{{\textbf{{{title}}}}}" if i == 0 else ""
            cells = [group, algo]
            for ev in evals:
                r = _lookup(rows, train, algo, ev)
                row = [_cell(r, c, latex=True) for c in COLUMNS] if r else ["--"] * len(COLUMNS)
                if r and len(algos) > 1 and r["goal_mean"] == best[ev]:
                    row[0] = rf"\textbf{{{row[0]}}}"
                cells += row
            out.append(" & ".join(cells) + r" \\")
        out.append(r"\hline")
    out.append(r"\end{tabular}")
    return "\n".join(out)


def _outcome(entry: dict[str, Any]) -> str:
    """``Goal / Col. / TO / PV`` of one cell (means over seeds)."""
    return (f"{entry['goal_mean']:.1f} / {entry['collision_mean']:.1f} / "
            f"{entry['timeout_mean']:.1f} / {entry['pv_mean']:.0f}")


def robustness_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Rows (approach, training scenario, awareness preset) x evaluation scenarios, each
    cell ``Goal / Col. / TO (%) / PV`` (means over seeds)."""
    order = {p: k for k, p in enumerate(ROBUSTNESS_PRESETS)}
    keys = sorted({(r["train_scenario"], r["algo"], r["awareness"]) for r in rows},
                  key=lambda k: (k[0].startswith("none"), k[0], k[1], order.get(k[2], 99)))
    evals = _scenarios(rows)
    head = ["approach", "training scenario", "awareness", "seeds"] + [
        f"{ev.replace('_', ' ')}: Goal / Col. / TO / PV" for ev in evals]
    lines = ["| " + " | ".join(head) + " |", "|---|---|---|---:|" + "---|" * len(evals)]
    for train, algo, preset in keys:
        cells = {r["eval_scenario"]: r for r in rows
                 if (r["train_scenario"], r["algo"], r["awareness"]) == (train, algo, preset)}
        seeds = max(r["seeds"] for r in cells.values())
        lines.append("| " + " | ".join([algo, train.replace("_", " "), preset, str(seeds)] + [
            _outcome(cells[ev]) if ev in cells else "–" for ev in evals]) + " |")
    return "\n".join(lines)


def suite_markdown(rows: Sequence[dict[str, Any]], labels: dict[str, str],
                   caption: str = "") -> str:
    """A suite's table: one row per policy, one column per condition (``labels``: condition
    name -> column title), ``Goal / Col. / TO`` (%) means over seeds, the goal's std after
    it when there are several. ``rows`` are aggregated rows with a ``condition``."""
    lines = [caption, ""] if caption else []
    lines.append("| policy | " + " | ".join(labels.values()) + " |")
    lines.append("|---|" + "---|" * len(labels))
    policies = sorted({(r["train_scenario"], r["algo"]) for r in rows},
                      key=lambda k: (k[0].startswith("none"), k))
    for train, algo in policies:
        cells = {r["condition"]: r for r in rows
                 if (r["train_scenario"], r["algo"]) == (train, algo)}
        row = []
        for name in labels:
            r = cells.get(name)
            if r is None:
                row.append("")
                continue
            spread = f" ± {r['goal_std']:.1f}" if r["seeds"] > 1 else ""
            row.append(f"{r['goal_mean']:.1f}{spread} / {r['collision_mean']:.1f} / "
                       f"{r['timeout_mean']:.1f}")
        label = run_label(algo, train)
        lines.append(f"| {label} | " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"
