"""``sinrl tune``: hyperparameter search with Optuna, shared by every process that names the
same study and storage.

* **Search space:** a JSON file of dotted config paths (``pipelines/tune_space.json``: the
  PPO hyperparameters the paper tuned, and the neuron parameters of the spiking approaches;
  ``--space`` replaces it). Unset parts of a section keep the approach's defaults (a spiking
  layer's other parameters stay the paper's).
* **Trial:** ``sinrl train`` of the approach for ``budget`` steps with the suggested
  settings (in ``OUT/trials/trial_<n>/``), reporting goal % - collision % of the last
  training episodes after every rollout to the pruner; a pruned trial stops there. With
  ``seeds`` K > 1 the trial trains K runs, training seeds ``seed .. seed + K - 1``, one after
  another (``trial_<n>/seed_<k>``), and reports run k's progress at ``k x budget + steps``,
  so trials are compared run for run. A single seed's take-off is luck as much as settings
  (``docs/training.md``, "Training in minutes": the best single-seed trial failed on one
  of two fresh seeds).
* **Objective:** a deterministic evaluation on ``episodes`` episodes of their own seeds
  (``sinrl.seeds.tune_seed``: disjoint from training, from SARL's validation and from
  ``sinrl eval``'s seeds, the same for every trial): goal % - collision %, PV per episode
  / 100 as a tie-breaker; with several training seeds, the lowest of their scores (a
  setting is as good as its worst seed).
* **Pruner:** Optuna's median pruner by default (a trial is stopped when its score falls
  below the median of earlier trials at the same step, after 2 complete trials and a quarter
  of the budget); ``hyperband`` or ``none``.
* **Storage:** an SQLite file ``OUT/study.db`` by default; any SQLAlchemy URL (PostgreSQL for
  many machines); a path ending in ``.log`` (or ``journal:PATH``) is Optuna's journal file.
  Every process started with the same ``--study`` and ``--storage`` joins the study until it
  holds ``trials`` finished trials. With a database, each running trial sends a heartbeat:
  a trial whose worker was killed is marked failed once its heartbeat is ``2 x heartbeat``
  seconds old, when any worker next asks for a trial (the journal file has no heartbeat).
* **Output:** ``best.json`` (the best trial's settings: ``sinrl train --config best.json``),
  ``best_trial.json``, ``trials.csv``, ``optimization_history.png`` and
  ``param_importances.png`` under ``OUT``.
"""

from __future__ import annotations

import copy
import csv
import io
import json
import time
import warnings
from dataclasses import asdict, replace
from importlib import resources
from pathlib import Path
from typing import Any

import optuna
from optuna.storages import JournalStorage, RDBStorage
from optuna.storages.journal import JournalFileBackend
from optuna.study import MaxTrialsCallback
from optuna.trial import TrialState
from sqlalchemy.exc import SQLAlchemyError

from sinrl import seeds as run_seeds
from sinrl.configs import check_mapping
from sinrl.eval.evaluate import evaluate
from sinrl.files import parse_json, write_json, write_text
from sinrl.outputs import output_folder
from sinrl.sim import SimConfig
from sinrl.sim.config import VariationConfig
from sinrl.snn.config import PAPER_PARAMS
from sinrl.train import get_approach, load_policy, resolve_config, train_run
from sinrl.train.algorithms import ALGORITHMS, with_overrides
from sinrl.viz.figures import pyplot, save_figure

PRUNERS = ("median", "hyperband", "none")
TYPES = ("float", "int", "categorical")
FINISHED = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL)


def load_space(path: str | Path | None = None) -> dict[str, dict[str, Any]]:
    """A search space (the default one without ``path``), checked."""
    if path is None:
        text = resources.files("sinrl.pipelines").joinpath("tune_space.json").read_text()
        where = "the default search space"
    else:
        if not Path(path).exists():
            raise FileNotFoundError(f"search space file {path} does not exist")
        text, where = Path(path).read_text(), str(path)
    space = parse_json(text, where)
    space = {k: v for k, v in check_mapping(space, where).items() if not k.startswith("_")}
    for name, spec in space.items():
        check_mapping(spec, f"{where}: {name}")
        if spec.get("type") not in TYPES:
            raise ValueError(f"{where}: {name} has type {spec.get('type')!r}; valid: "
                             f"{', '.join(TYPES)}")
        need = ("choices",) if spec["type"] == "categorical" else ("low", "high")
        if any(k not in spec for k in need):
            raise ValueError(f"{where}: {name} ({spec['type']}) needs {' and '.join(need)}")
        check_parameter(spec, f"{where}: {name}")
    return space


#: the keys a parameter of a search space may have
PARAMETER_KEYS = {"type", "low", "high", "log", "choices", "only"}


def check_parameter(spec: dict[str, Any], where: str) -> None:
    """One parameter's range, checked before any trial runs (Optuna would fail inside the
    first trial): known keys, ``low < high`` of numbers (positive for ``log``), integers for
    ``int``, non-empty ``choices``, ``only`` a list of names."""
    unknown = sorted(set(spec) - PARAMETER_KEYS)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {', '.join(unknown)}; valid: "
                         f"{', '.join(sorted(PARAMETER_KEYS))}")
    if spec["type"] == "categorical":
        choices = spec["choices"]
        if not isinstance(choices, list) or not choices:
            raise ValueError(f"{where}: choices must be a non-empty list, got {choices!r}")
    else:
        low, high = spec["low"], spec["high"]
        kind = int if spec["type"] == "int" else (int, float)
        for value in (low, high):
            if isinstance(value, bool) or not isinstance(value, kind):
                raise ValueError(f"{where}: low and high must be {spec['type']} numbers, got "
                                 f"{value!r}")
        if not low < high:
            raise ValueError(f"{where}: low ({low}) must be below high ({high})")
        if spec.get("log") and low <= 0:
            raise ValueError(f"{where}: a log range needs low > 0, got {low}")
    only = spec.get("only", [])
    if not isinstance(only, list) or not all(isinstance(a, str) for a in only):
        raise ValueError(f"{where}: only must be a list of approach names, got {only!r}")


def base_overrides(algo: str, overrides: dict[str, Any]) -> dict[str, Any]:
    """``overrides`` with the sections a search may reach into spelt out: the PPO settings
    and, for a spiking approach, both layers' neuron parameters (so that a path such as
    ``policy.snn_config.sfe.threshold`` leaves the layer's other parameters as they were)."""
    base = copy.deepcopy(dict(overrides))
    if algo in ALGORITHMS:
        spec = ALGORITHMS[algo]
        base["ppo"] = asdict(with_overrides(spec.ppo, base.get("ppo", {})))
        snn = {**spec.policy_kwargs, **base.get("policy", {})}.get("snn_config")
        if snn is not None:
            neuron = snn.get("neuron", "sd")
            policy = base.setdefault("policy", {})
            layers = policy.setdefault("snn_config", {"neuron": neuron})
            for layer in ("sfe", "san"):
                layers[layer] = {**vars(PAPER_PARAMS[neuron][layer]), **layers.get(layer, {})}
    return json.loads(json.dumps(base))  # tuples become lists, as in a JSON config file


def set_path(config: dict[str, Any], path: str, value: Any) -> None:
    """Set dotted ``path`` (a number picks a list element) of nested ``config``."""
    *parents, last = path.split(".")
    node: Any = config
    for key in parents:
        node = node.setdefault(key, {}) if isinstance(node, dict) else node[int(key)]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value


def applicable(space: dict[str, dict[str, Any]], algo: str) -> dict[str, dict[str, Any]]:
    """The parameters of ``space`` that apply to ``algo``: in one of its config sections
    (the common ``sim``, ``reward``, ``obs`` or its own) and not limited by ``only``."""
    sections = {"sim", "reward", "obs", *get_approach(algo).sections}
    return {name: spec for name, spec in space.items()
            if name.split(".")[0] in sections and algo in spec.get("only", [algo])}


def suggest(trial: optuna.Trial, space: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The trial's value of every parameter of ``space``."""
    values = {}
    for name, spec in space.items():
        if spec["type"] == "categorical":
            values[name] = trial.suggest_categorical(name, spec["choices"])
        elif spec["type"] == "int":
            values[name] = trial.suggest_int(name, spec["low"], spec["high"],
                                             log=spec.get("log", False))
        else:
            values[name] = trial.suggest_float(name, spec["low"], spec["high"],
                                               log=spec.get("log", False))
    return values


def make_storage(url: str | None, out: Path, heartbeat: int = 60):
    """The study's storage (see the module docstring)."""
    if url is not None and not url.strip():
        raise ValueError("--storage is empty; give a database URL or a journal file (*.log)")
    url = url or f"sqlite:///{(out / 'study.db').resolve()}"
    if url.startswith("journal:") or url.endswith(".log"):
        path = url.removeprefix("journal:")
        check_journal(Path(path))
        try:
            return JournalStorage(JournalFileBackend(path))
        except OSError as err:
            raise ValueError(f"--storage: cannot open the journal file {path}: "
                             f"{err.strerror or err}") from err
    if "://" not in url:
        raise ValueError(f"--storage {url!r} is neither a database URL (sqlite:///FILE, "
                         "postgresql://HOST/DB, ...) nor a journal file (*.log)")
    for attempt in range(10):  # workers started together race to create the tables
        try:
            return RDBStorage(url, heartbeat_interval=heartbeat, grace_period=2 * heartbeat)
        except ImportError as err:  # the database's driver is not installed
            missing = getattr(err.__cause__, "name", None) or err.name or "its driver"
            raise ValueError(f"--storage {url!r} needs the Python package {missing!r} "
                             f"(pip install {missing})") from err
        except SQLAlchemyError as err:
            if attempt == 9 or "parse" in str(err).lower() or "dialect" in str(err).lower():
                raise ValueError(f"--storage {url!r}: {str(err).splitlines()[0]}") from err
            time.sleep(0.2 + 0.3 * attempt)
    raise AssertionError("unreachable")


def check_journal(path: Path) -> None:
    """A journal file must be new, empty, or already an Optuna journal (one JSON object a
    line): a user's own ``.log`` is never appended to."""
    if not path.exists():
        return
    if not path.is_file():
        raise ValueError(f"--storage {path} is not a file")
    with path.open("rb") as f:
        first = f.readline(65536)
    if not first.strip():
        return
    try:
        record = json.loads(first)
    except ValueError:
        record = None
    if not (isinstance(record, dict) and "op_code" in record):
        raise ValueError(f"--storage {path} exists and is not an Optuna journal; refusing to "
                         "append to it (give a new file)")


def make_pruner(name: str, budget: int) -> optuna.pruners.BasePruner:
    if name not in PRUNERS:
        raise ValueError(f"unknown pruner {name!r}; valid: {', '.join(PRUNERS)}")
    if name == "median":
        return optuna.pruners.MedianPruner(n_startup_trials=2, n_warmup_steps=budget // 4)
    if name == "hyperband":
        return optuna.pruners.HyperbandPruner(min_resource=max(1, budget // 8),
                                              max_resource=budget)
    return optuna.pruners.NopPruner()


def score(metrics: dict[str, Any]) -> float:
    """The objective: goal % - collision % - PV per episode / 100 (a tie-breaker)."""
    return (metrics["goal_rate"] - metrics["collision_rate"]
            - 0.01 * metrics["pv"] / metrics["episodes"])


def tune(algo: str, scenario: str, trials: int, study_name: str, out: str | Path,
         budget: int, sim: SimConfig, storage: str | None = None,
         space: str | Path | None = None, overrides: dict[str, Any] | None = None,
         episodes: int = 100, seed: int = 0, pruner: str = "median", heartbeat: int = 60,
         threads: int | None = None, progress: bool = True, seeds: int = 1) -> Path:
    """Join (or start) study ``study_name`` and run trials until it holds ``trials``
    finished ones; write the outputs under ``out``; returns ``best.json``'s path.
    ``seeds``: training runs per trial (see the module docstring)."""
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ValueError(f"seeds must be a positive integer, got {seeds!r}")
    if not study_name or not study_name.strip():
        raise ValueError("--study is empty; give the study a name")
    approach = get_approach(algo)
    if not approach.trainable:
        raise ValueError(f"{algo} has nothing to tune (no training); tune one of the "
                         f"trainable approaches")
    out = output_folder(out, "tune", None)
    parameters = applicable(load_space(space), algo)
    if not parameters:
        raise ValueError(f"the search space {space or '(default)'} has no parameter for {algo} "
                         f"(its sections: {', '.join(approach.sections)}); give one with --space")
    base = base_overrides(algo, overrides or {})
    base["sim"] = sim.to_dict()
    resolve_config(algo, scenario, seed, budget, None, sim.human_model, base, threads)
    write_json(out / "tune_config.json", {
        "algo": algo, "scenario": scenario, "trials": trials, "study": study_name,
        "budget": budget, "episodes": episodes, "seed": seed, "seeds": seeds,
        "pruner": pruner,
        "storage": storage or "sqlite (OUT/study.db)", "space": parameters, "base": base})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        study = optuna.create_study(study_name=study_name, direction="maximize",
                                    storage=make_storage(storage, out, heartbeat),
                                    pruner=make_pruner(pruner, budget), load_if_exists=True)

    plain = replace(sim, variation=VariationConfig())  # trials train varied, score plain

    def objective(trial: optuna.Trial) -> float:
        config_overrides = copy.deepcopy(base)
        for path, value in suggest(trial, parameters).items():
            set_path(config_overrides, path, value)
        trial.set_user_attr("config", config_overrides)
        trial.set_user_attr("worker", str(out))
        folder = out / "trials" / f"trial_{trial.number}"
        scored = []
        for k in range(seeds):
            config = resolve_config(algo, scenario, seed + k, budget, None, sim.human_model,
                                    config_overrides, threads)

            def report(steps: int, value: float, k: int = k) -> None:
                trial.report(value, k * budget + steps)
                if trial.should_prune():
                    raise optuna.TrialPruned(f"pruned at {steps:,} of {budget:,} steps"
                                             + (f" of seed {seed + k}" if seeds > 1 else ""))

            run = train_run(config, folder / f"seed_{seed + k}" if seeds > 1 else folder,
                            force=True, progress=False, report=report)
            metrics, _ = evaluate(load_policy(run), plain, episodes,
                                  env_seed=run_seeds.tune_seed(seed))
            scored.append((score(metrics), {key: metrics[key] for key in (
                "goal_rate", "collision_rate", "timeout_rate", "pv", "episodes")}))
        worst, metrics = min(scored, key=lambda item: item[0])
        trial.set_user_attr("metrics", metrics)
        if seeds > 1:
            trial.set_user_attr("scores", [value for value, _ in scored])
        return worst

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if _finished(study) < trials:
            study.optimize(objective, callbacks=[MaxTrialsCallback(trials, states=FINISHED)],
                           catch=(ValueError, RuntimeError), show_progress_bar=progress)
        return write_outputs(study, out)


def _finished(study: optuna.Study) -> int:
    return len(study.get_trials(deepcopy=False, states=FINISHED))


def write_outputs(study: optuna.Study, out: Path) -> Path:
    """``best.json``, ``best_trial.json``, ``trials.csv`` and the two figures."""
    trials = study.get_trials(deepcopy=False)
    names = sorted({k for t in trials for k in t.params})
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["number", "state", "value", "duration_s", *names])
    for t in trials:
        duration = t.duration.total_seconds() if t.duration is not None else ""
        writer.writerow([t.number, t.state.name, "" if t.value is None else t.value,
                         duration, *(t.params.get(n, "") for n in names)])
    write_text(out / "trials.csv", buffer.getvalue())
    pyplot()  # the Agg backend before Optuna draws
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not complete:
        raise ValueError(f"study {study.study_name!r} has no complete trial yet "
                         f"({len(trials)} trials, all pruned or failed; see "
                         f"{out / 'trials.csv'})")
    best = study.best_trial
    write_json(out / "best.json", best.user_attrs["config"])
    write_json(out / "best_trial.json", {"number": best.number, "value": best.value,
                                         "params": best.params,
                                         "metrics": best.user_attrs.get("metrics")})
    history = optuna.visualization.matplotlib.plot_optimization_history(study)
    save_figure(history.figure, out / "optimization_history.png")
    if len(complete) >= 2:
        try:
            importances = optuna.visualization.matplotlib.plot_param_importances(study)
            importances.figure.set_size_inches(8, 5)
            importances.figure.tight_layout()  # dotted parameter names are long
            save_figure(importances.figure, out / "param_importances.png")
        except (RuntimeError, ValueError):  # e.g. every trial with the same parameters
            pass
    return out / "best.json"
