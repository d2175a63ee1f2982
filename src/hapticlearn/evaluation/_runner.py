"""The config runner behind ``hapticlearn evaluate CONFIG.yaml --out DIR``: a YAML face of :class:`Evaluation`.

A config names a task, optionally a protocol and scoring, a seed, and any number of pipelines, each a list of steps
given by import path and parameters (hapticlearn, scikit-learn, or the user's own module). The pipelines are built
into scikit-learn Pipelines and compared in one :meth:`Evaluation.run`, beside the chance and majority baselines.
Into ``DIR`` go what :meth:`Results.save` writes (``results.csv``, ``results.json``, ``folds.json``), the finished
folds (``folds/``: a rerun resumes), ``config.json`` (the config as run), ``scores.png``, ``confusion.png``
(single-label and graded tasks), ``per_label_f1.png`` (multilabel tasks) and ``report.html``.

Example config::

    task: demo/material             # a registered task, or {dataset: mine.h5, target: material, kind: single}
    protocol: {name: group_kfold, n_splits: 3}     # optional; default: the task's own protocol
    scoring: [accuracy, f1_macro]   # optional; default: by the target's kind
    seed: 0                         # protocol, chance baseline, and every step's unset random_state
    pipelines:
      rf:
        - step: hapticlearn.features.ChannelStatistics
        - {step: sklearn.ensemble.RandomForestClassifier, params: {n_estimators: 50}}
"""

from __future__ import annotations

import importlib
import inspect
import os
import re
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from sklearn.pipeline import Pipeline, make_pipeline

from ..model_selection import _splits as S
from ..utils import to_jsonable, write_json
from ._evaluation import BASELINES, Evaluation
from ._report import results_figures, write_results_report
from ._results import Results
from ._scoring import SCORERS
from ._task import KINDS, Task, get_task

__all__ = ["PROTOCOLS", "load_config", "run_evaluation", "validate_config"]

#: Protocol names of a config -> splitter class (its parameters are the config's protocol parameters).
PROTOCOLS: dict[str, type] = {
    "group_kfold": S.ObjectGroupKFold,
    "stratified_group_kfold": S.ObjectStratifiedGroupKFold,
    "leave_one_object_out": S.LeaveOneObjectOut,
    "category_covering": S.CategoryCoveringObjectSplit,
    "adjective_stratified": S.AdjectiveStratifiedObjectSplit,
    "within_object": S.WithinObjectTrialSplit,
    "train_val_test": S.TrainValTestObjectSplit,
    "repeated_shuffle": S.RepeatedObjectShuffleSplit,
    "predefined": S.PredefinedObjectSplit,
}
_KEYS = {"name", "task", "protocol", "scoring", "seed", "pipelines", "python_path", "data_home", "plots", "n_boot"}
_TASK_KEYS = {"dataset", "target", "kind", "data", "name", "load_options", "objects_held_out", "description"}
_PIPELINE_NAME = re.compile(r"[A-Za-z0-9_-]+")


# -- reading and checking --------------------------------------------------------------------------------------
def load_config(path: str | os.PathLike, *, overrides: Iterable[str] = ()) -> dict[str, Any]:
    """Read a YAML (or JSON) config, apply ``dotted.key=value`` overrides and validate it.

    Relative paths in the config (a task's ``.h5`` file, ``python_path``, ``data_home``) are read from the config's
    folder, which is also where pipeline steps are imported from first.
    """
    from ..utils._yaml import load_yaml

    path = Path(path)
    config = load_yaml(path)  # plain YAML only, aliases budgeted; ConfigError names file, line and column
    return validate_config(_apply_overrides(config, overrides), base=path.parent)


def _apply_overrides(config: Any, overrides: Iterable[str]) -> Any:
    """``config`` with every ``"dotted.key=value"`` set; values are read as YAML, list items by index.

    ``pipelines.rf.1.params.n_estimators=50`` sets a parameter of the second step of pipeline ``rf``; missing
    mapping keys are created. The config itself is not changed.
    """
    import copy

    from ..utils._yaml import ConfigError, load_yaml

    config = copy.deepcopy(config)
    for pair in overrides:
        key, sep, text = pair.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"override {pair!r}: write it as KEY=VALUE (KEY dotted, e.g. pipelines.rf.1.params.C)")
        try:
            value = load_yaml(f"override {key}", text=text)
        except ConfigError as err:
            raise ValueError(f"override {key}: {text!r} is not a YAML value ({err})") from None
        *parents, last = key.strip().split(".")
        node = config
        for depth, part in enumerate([*parents, last]):
            where = ".".join(["config", *parents[:depth]])
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise ValueError(f"override {key}: {where} is a list of {len(node)}; {part!r} is not an index")
                index: int | str = int(part)
            elif isinstance(node, dict):
                index = part
            else:
                raise ValueError(f"override {key}: {where} is {node!r}, not a mapping or a list")
            if depth == len(parents):
                node[index] = value
            else:
                if isinstance(node, dict) and node.get(part) is None:
                    node[part] = {}
                node = node[index]
    return config


def validate_config(config: Any, *, base: str | os.PathLike | None = None) -> dict[str, Any]:
    """Check ``config``, fill defaults and resolve paths against ``base``; errors name the offending field.

    Every pipeline step is imported and built here, so a bad import path or parameter fails before any fit.
    """
    return _prepare(config, base)[0]


def _prepare(config: Any, base: str | os.PathLike | None) -> tuple[dict[str, Any], Task, Any, dict[str, Pipeline]]:
    """The validated config with its task, protocol (``None``: the task's) and built pipelines."""
    if not isinstance(config, dict):
        raise ValueError(f"a config must be a mapping, got {type(config).__name__}")
    unknown = set(config) - _KEYS
    if unknown:
        raise ValueError(f"config: unknown field(s) {sorted(unknown)}; known: {sorted(_KEYS)}")
    out = dict(config)
    resolve = (lambda p: str((Path(base) / p).resolve())) if base is not None else str
    is_int = lambda v: isinstance(v, int) and not isinstance(v, bool)  # noqa: E731
    _setting(out, "seed", 0, is_int, "an integer")
    _setting(out, "n_boot", 1000, lambda v: is_int(v) and v >= 0, "an integer >= 0 (0: no CI)")
    _setting(out, "plots", True, lambda v: isinstance(v, bool), "true or false")
    _setting(out, "python_path", ["."] if base is not None else [],
             lambda v: isinstance(v, list) and all(isinstance(p, str) for p in v), "a list of folders")
    _setting(out, "data_home", None, lambda v: v is None or isinstance(v, str), "a folder")
    out["python_path"] = [resolve(p) for p in out["python_path"]]
    if out["data_home"] is not None:
        out["data_home"] = resolve(out["data_home"])
    task = _task(out, resolve)
    out["protocol"], protocol = _protocol(out.get("protocol"), out["seed"])
    out["scoring"] = _scoring(out.get("scoring"), task.kind)
    pipes = out.get("pipelines")
    if not isinstance(pipes, dict) or not pipes:
        raise ValueError("config.pipelines is required: a mapping of pipeline name -> list of steps")
    for name in pipes:
        if not isinstance(name, str) or not _PIPELINE_NAME.fullmatch(name):
            raise ValueError(f"config.pipelines: name {name!r} must be letters, digits, '_' or '-'")
        if name in BASELINES:
            raise ValueError(f"config.pipelines.{name}: {sorted(BASELINES)} are the baselines' names")
    _setting(out, "name", task.name, lambda v: isinstance(v, str), "a string")
    with _importable(out["python_path"]):
        built = {name: _pipeline(name, steps, out["seed"]) for name, steps in pipes.items()}
    return out, task, protocol, built


def _setting(config: dict[str, Any], key: str, default: Any, valid, what: str) -> None:
    """Fill ``config[key]`` with ``default`` if absent; refuse a value ``valid`` rejects."""
    config[key] = config.get(key, default)
    if not valid(config[key]):
        raise ValueError(f"config.{key} must be {what}, got {config[key]!r}")


def _task(config: dict[str, Any], resolve) -> Task:
    spec = config.get("task")
    if isinstance(spec, str):
        try:
            return get_task(spec)
        except KeyError as err:
            raise ValueError(f"config.task: {err.args[0]}") from None
    if not isinstance(spec, dict):
        raise ValueError("config.task is required: a registered task name (hapticlearn.evaluation.list_tasks()) "
                         "or a mapping with dataset, target and kind")
    spec = dict(spec)
    unknown = set(spec) - _TASK_KEYS
    if unknown:
        raise ValueError(f"config.task: unknown field(s) {sorted(unknown)}; known: {sorted(_TASK_KEYS)}")
    dataset, target = spec.get("dataset"), spec.get("target")
    if not isinstance(dataset, str) or not dataset:
        raise ValueError("config.task.dataset is required: a .h5 file, a registered dataset, 'demo' or 'sim:<preset>'")
    if dataset.endswith((".h5", ".hdf5")):
        spec["dataset"] = dataset = resolve(dataset)
    if isinstance(target, list) and target and all(isinstance(t, str) for t in target):
        target = tuple(target) if len(target) > 1 else target[0]
    if not isinstance(target, (str, tuple)):
        raise ValueError(f"config.task.target must be a label column or a list of them, got {target!r}")
    spec.setdefault("kind", "multioutput" if isinstance(target, tuple) else "single")
    if spec["kind"] not in KINDS:
        raise ValueError(f"config.task.kind must be one of {KINDS}, got {spec['kind']!r}")
    spec.setdefault("data", "simulated" if dataset == "demo" or dataset.startswith("sim:") else "real")
    if spec["data"] not in ("real", "simulated"):
        raise ValueError(f"config.task.data must be 'real' or 'simulated', got {spec['data']!r}")
    if not isinstance(spec.get("load_options", {}), dict):
        raise ValueError("config.task.load_options must be a mapping")
    _check_load_options(dataset, spec.get("load_options", {}))
    if not isinstance(spec.get("objects_held_out", True), bool):
        raise ValueError("config.task.objects_held_out must be true or false")
    spec.setdefault("name", f"{Path(dataset).stem}/{'+'.join(target) if isinstance(target, tuple) else target}")
    config["task"] = spec
    try:
        return Task(**{**spec, "target": target})
    except (TypeError, ValueError) as err:
        raise ValueError(f"config.task: {err}") from None


def _check_load_options(dataset: str, options: dict[str, Any]) -> None:
    """Unknown ``load_options`` keys name the key and the known ones; a simulated corpus's size is checked against
    :data:`hapticlearn.sim.MAX_OBJECTS` and :data:`~hapticlearn.sim.MAX_TRIALS_PER_OBJECT` before anything runs."""
    from ..io import read_trialset
    from ..sim import check_corpus_size, make_demo_trials, simulate

    if dataset == "demo" or dataset.startswith("sim:"):
        loader = make_demo_trials if dataset == "demo" else simulate
        known = set(inspect.signature(loader).parameters) - {"preset"}
    elif dataset.endswith((".h5", ".hdf5")):
        known = set(inspect.signature(read_trialset).parameters) - {"fname", "path", "file", "source"}
    else:
        return  # a registered dataset: its loader checks its own options
    unknown = sorted(set(options) - known)
    if unknown:
        raise ValueError(f"config.task.load_options: unknown option(s) {unknown} for dataset {dataset!r}; "
                         f"known: {sorted(known)}")
    if loader_sizes := {k: options[k] for k in ("n_objects", "n_trials") if options.get(k) is not None}:
        try:
            check_corpus_size(**loader_sizes)
        except ValueError as err:
            raise ValueError(f"config.task.load_options: {err}") from None


def _protocol(spec: Any, seed: int) -> tuple[dict[str, Any] | None, Any]:
    """The normalised protocol field and its splitter (seeded by ``seed`` unless it sets ``random_state``)."""
    if spec is None:
        return None, None
    spec = {"name": spec} if isinstance(spec, str) else spec
    if not isinstance(spec, dict) or spec.get("name") not in PROTOCOLS:
        got = spec.get("name") if isinstance(spec, dict) else spec
        raise ValueError(f"config.protocol.name must be one of {sorted(PROTOCOLS)}, got {got!r}")
    params = {k: v for k, v in spec.items() if k != "name"}
    cls = PROTOCOLS[spec["name"]]
    if "random_state" in inspect.signature(cls).parameters:
        params.setdefault("random_state", seed)
    try:
        return spec, cls(**params)
    except (TypeError, ValueError) as err:
        raise ValueError(f"config.protocol: bad parameters for {spec['name']!r}: {err}") from None


def _scoring(scoring: Any, kind: str) -> list[str] | None:
    if scoring is None:
        return None
    names = [scoring] if isinstance(scoring, str) else scoring
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise ValueError(f"config.scoring must be a scorer name or a list of them, got {scoring!r}")
    known = set(SCORERS[kind]) | (set(SCORERS["binary"]) if kind == "multilabel" else set())
    bad = [n for n in names if n not in known]
    if bad:
        raise ValueError(f"config.scoring: {bad} not defined for {kind} targets; choose from {sorted(known)}")
    return names


# -- building pipelines ----------------------------------------------------------------------------------------
@contextmanager
def _importable(folders: list[str]) -> Iterator[None]:
    """``folders`` searched first by imports inside the block."""
    added = [f for f in folders if f not in sys.path]
    sys.path[:0] = added
    try:
        yield
    finally:
        for f in added:
            sys.path.remove(f)


def _import(path: str, field: str):
    module, _, attr = path.rpartition(".")
    if not module:
        raise ValueError(f"{field}: {path!r} is not an import path such as sklearn.ensemble.RandomForestClassifier")
    try:
        return getattr(importlib.import_module(module), attr)
    except ImportError as err:
        raise ValueError(f"{field}: cannot import {module!r} for {path!r} ({err})") from None
    except AttributeError:
        raise ValueError(f"{field}: module {module!r} has no {attr!r}") from None


def _step(spec: Any, field: str, seed: int):
    """One estimator from ``{step: import.path, params: {...}}`` (or a bare import path); nested steps in params."""
    if isinstance(spec, str):
        spec = {"step": spec}
    if not isinstance(spec, dict) or not isinstance(spec.get("step"), str) or set(spec) - {"step", "params"}:
        raise ValueError(f"{field} must be an import path or a mapping with 'step' (an import path) and 'params'")
    params = spec.get("params") or {}
    if not isinstance(params, dict):
        raise ValueError(f"{field}.params must be a mapping, got {params!r}")
    params = {
        k: _step(v, f"{field}.params.{k}", seed) if isinstance(v, dict) and "step" in v else v
        for k, v in params.items()
    }
    factory = _import(spec["step"], f"{field}.step")
    if not inspect.isclass(factory) or not hasattr(factory, "fit") or not hasattr(factory, "get_params"):
        # checked before the call: a config names estimator classes, never functions to run (os.system, ...)
        raise ValueError(f"{field}.step: {spec['step']} is not a scikit-learn estimator class; nothing was called")
    _check_params(factory, params, f"{field}.params", spec["step"])
    try:
        step = factory(**params)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{field}.params: {spec['step']} refuses them: {err}") from None
    if not hasattr(step, "fit") or not hasattr(step, "get_params"):
        raise ValueError(f"{field}.step: {spec['step']} gives a {type(step).__name__}, not a scikit-learn estimator")
    if "random_state" not in params and "random_state" in step.get_params(deep=False):
        step.set_params(random_state=seed)
    if hasattr(step, "_parameter_constraints"):  # scikit-learn's declared constraints: checked before any fit
        try:
            step._validate_params()
        except (TypeError, ValueError) as err:
            raise ValueError(f"{field}.params: {err}") from None
    return step


#: Largest value a config may give these estimator parameters (checked before anything is built or fitted).
PARAM_LIMITS: dict[str, int] = {
    "n_estimators": 10_000,
    "max_iter": 1_000_000,
    "max_epochs": 10_000,
    "n_epochs": 10_000,
    "epochs": 10_000,
    "n_components": 100_000,
    "n_neighbors": 100_000,
    "n_bins": 100_000,
    "n_states": 1_000,
    "hidden_size": 100_000,
    "batch_size": 1_000_000,
}


def check_param_sizes(params: dict[str, Any], field: str) -> None:
    """Refuse a size parameter above :data:`PARAM_LIMITS`, naming the field, the value and the limit."""
    for key, value in params.items():
        limit = PARAM_LIMITS.get(key)
        if limit is not None and isinstance(value, (int, float)) and not isinstance(value, bool) and value > limit:
            raise ValueError(f"{field}.{key} = {value!r} is above the limit of {limit:,}")


def _check_params(factory: Any, params: dict[str, Any], field: str, name: str) -> None:
    """Unknown parameter names (one line naming the key and the known ones) and sizes beyond the limits."""
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):  # a builtin without a signature: its constructor will say
        signature = None
    if signature is not None and not any(p.kind is p.VAR_KEYWORD for p in signature.parameters.values()):
        known = [key for key, p in signature.parameters.items() if p.kind is not p.VAR_POSITIONAL]
        unknown = sorted(set(params) - set(known))
        if unknown:
            raise ValueError(f"{field}: unknown parameter(s) {unknown} of {name}; known: {sorted(known)}")
    check_param_sizes(params, field)


def _pipeline(name: str, steps: Any, seed: int) -> Pipeline:
    field = f"config.pipelines.{name}"
    if not isinstance(steps, list) or not steps:
        raise ValueError(f"{field} must be a non-empty list of steps")
    built = [_step(spec, f"{field}.{i}", seed) for i, spec in enumerate(steps)]
    for i, step in enumerate(built[:-1]):
        if not hasattr(step, "transform"):
            raise ValueError(f"{field}.{i}: {type(step).__name__} has no transform; only the last step may predict")
    if not hasattr(built[-1], "predict"):
        raise ValueError(f"{field}.{len(built) - 1}: the last step, {type(built[-1]).__name__}, has no predict")
    return make_pipeline(*built)


# -- running ---------------------------------------------------------------------------------------------------
def run_evaluation(
    config: dict[str, Any], out_dir: str | os.PathLike, *, overwrite: bool = False, n_jobs: int | None = None
) -> Results:
    """Evaluate every pipeline of ``config`` on its task; writes into ``out_dir`` and returns the :class:`Results`.

    A rerun into the same ``out_dir`` reuses the folds that finished (same task, pipeline, protocol, scoring and
    seed); a finished ``results.json`` is replaced only with ``overwrite=True``. ``n_jobs`` fits the folds on that
    many joblib workers (:meth:`Evaluation.run`; the results do not depend on it).
    """
    config, task, protocol, pipelines = _prepare(config, None)
    out = Path(out_dir)
    evaluation = Evaluation(task, protocol, config["scoring"], out, random_state=config["seed"],
                            overwrite=overwrite, data_home=config["data_home"])
    with _importable(config["python_path"]):
        results = evaluation.run(pipelines, n_jobs=n_jobs)
    write_json(out / "config.json", to_jsonable(config), overwrite=True)
    summary = results.summary(ci=config["n_boot"] > 0, n_boot=config["n_boot"], random_state=config["seed"])
    tmp = out / ".summary.csv.tmp"
    summary.to_csv(tmp, index=False)
    os.replace(tmp, out / "summary.csv")
    figures = results_figures(results, out, summary=summary) if config["plots"] else []
    write_results_report(results, out, title=f"hapticlearn evaluation: {config['name']}", summary=summary,
                         figures=figures, n_boot=config["n_boot"], notes=["The config as run: config.json."])
    return results

