"""`Evaluation`: put any pipelines through a task's honest protocol and get one tidy table back.

The MOABB pattern: ``Evaluation(task, protocol).run({"name": estimator, ...}) -> Results``. Every fold is checked
by the straddling guard (an object on both sides raises unless the protocol declares it on purpose), a chance and a
majority baseline are scored beside the pipelines, each finished fold is stored under ``out`` (a rerun resumes),
and the manifest records train/test object and trial ids and the hyperparameters each fold chose.

Estimators that need the object ids at fit (inner object CV, object-disjoint early stopping) declare it through
scikit-learn's metadata routing (``__metadata_request__fit = {"groups": True}`` or ``set_fit_request(groups=True)``);
``groups`` then reaches them inside pipelines and meta-estimators, with no custom loop.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import zlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import sklearn
from joblib import effective_n_jobs
from sklearn.base import clone
from sklearn.dummy import DummyClassifier
from sklearn.utils.metadata_routing import get_routing_for_object

from ..model_selection import check_split, split_manifest
from ..utils import logger, progress, run_record, to_jsonable, write_json
from ..utils._parallel import run_batches
from ._results import Results, straddling_warnings, uncomputed_metric_warnings, unseen_class_warnings
from ._scoring import aligned, check_scoring, score
from ._task import Task, TaskData, get_task

__all__ = ["BASELINES", "Evaluation", "take"]

#: The baselines scored beside every pipeline: uniform random guessing and the most frequent training label.
BASELINES: dict[str, Callable[[Any], Any]] = {
    "chance": lambda seed: DummyClassifier(strategy="uniform", random_state=seed),
    "majority": lambda seed: DummyClassifier(strategy="most_frequent"),
}


def take(X, idx: np.ndarray):
    """Rows ``idx`` of any input a pipeline takes: array, DataFrame, TrialSet, MultimodalArrays, list."""
    if isinstance(X, (pd.DataFrame, pd.Series)):
        return X.iloc[idx]
    if isinstance(X, list):
        return [X[i] for i in idx]
    return X[idx]


def _consumes_groups(estimator) -> bool:
    with sklearn.config_context(enable_metadata_routing=True):
        return "groups" in get_routing_for_object(estimator).consumes("fit", ["groups"])


def _fit(estimator, X, y, groups):
    """Fit, routing ``groups`` to whatever in ``estimator`` requested it."""
    if _consumes_groups(estimator):
        with sklearn.config_context(enable_metadata_routing=True):
            return estimator.fit(X, y, groups=groups)
    return estimator.fit(X, y)


def _chosen(estimator, depth: int = 0) -> dict[str, Any]:
    """Hyperparameters a fitted estimator chose for itself (``best_*_`` attributes, epochs), nested by step."""
    out: dict[str, Any] = {}
    for name, value in vars(estimator).items():
        if (name.startswith("best_") or name in ("n_epochs_", "n_iter_")) and name.endswith("_"):
            jsonable = to_jsonable(value)
            try:
                json.dumps(jsonable)
            except TypeError:
                continue
            out[name] = jsonable
    if depth < 3:
        children: Iterable[tuple[str, Any]] = ()
        if hasattr(estimator, "steps"):
            children = estimator.steps
        elif isinstance(getattr(estimator, "estimators_", None), list):
            children = ((str(i), e) for i, e in enumerate(estimator.estimators_))
        elif hasattr(estimator, "estimator_"):
            children = (("estimator_", estimator.estimator_),)
        for name, child in children:
            if hasattr(child, "get_params"):
                sub = _chosen(child, depth + 1)
                if sub:
                    out[name] = sub
    return out


def _fold_seed(seed: int, scope: str, k: int) -> int:
    """A seed of its own for fold ``k`` of ``scope``, derived from the run's seed (same run, same seeds)."""
    return int(np.random.SeedSequence([seed, zlib.crc32(scope.encode()), k]).generate_state(1)[0])


def _config_hash(*parts: Any) -> str:
    with sklearn.config_context(print_changed_only=False):
        text = json.dumps([p if isinstance(p, (str, int, float, list, tuple)) else repr(p) for p in parts])
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _fit_fold(name, scope, k, estimator, inputs, y, train, test, digest, random_state, trial_ids, groups, out) -> dict:
    """One fold of one pipeline: reused from ``out`` if it finished earlier with the same config, else fitted."""
    path = None
    if out is not None:
        path = out / "folds" / name / (scope or "_all") / f"fold_{k}.json"
        if path.exists():
            done = json.loads(path.read_text())
            if done.get("hash") == digest and done.get("test_trials") == trial_ids[test].tolist():
                logger.info("%s fold %d%s: finished earlier, reusing %s", name, k, f" [{scope}]" * bool(scope),
                            path)
                return done
    estimator = clone(estimator)
    if name == "chance":  # a fresh draw of guesses in every fold, not one draw repeated
        estimator.set_params(random_state=_fold_seed(random_state, scope, k))
    fitted = _fit(estimator, take(inputs, train), y[train], groups[train])
    pred = np.asarray(fitted.predict(take(inputs, test)))
    n_copies = int(getattr(fitted, "n_copies_", 1))  # test-time copies of every trial, copy-major
    y_true, objects = y[test], groups[test]
    if n_copies > 1:
        y_true, objects = np.concatenate([y_true] * n_copies), np.concatenate([objects] * n_copies)
    if pred.shape != y_true.shape:
        copies = f" ({n_copies} copies of {len(test)} trials)" if n_copies > 1 else ""
        raise ValueError(
            f"pipeline {name!r} predicted shape {pred.shape} for targets of shape {y_true.shape}{copies}"
        )
    entry = {
        "pipeline": name,
        "scope": scope,
        "fold": k,
        "hash": digest,
        "test_trials": trial_ids[test].tolist(),
        "object_ids": objects.tolist(),
        "n_copies": n_copies,
        "y_true": to_jsonable(y_true),
        "y_pred": to_jsonable(pred),
        "chosen": _chosen(fitted),
    }
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_json(path, entry, overwrite=True)
    return entry


class Evaluation:
    """Evaluate pipelines on a task with its protocol.

    Parameters
    ----------
    task : Task or str
        A :class:`Task` or a registered task name (:func:`list_tasks`).
    protocol : splitter, optional
        Any object with ``split(X, y, groups)``; default the task's (:meth:`Task.default_protocol`). Splitters
        with ``per_label = True`` evaluate every label of a multilabel task on its own splits (paper 004).
    scoring : str or list of str, optional
        Scorer names (:data:`SCORERS`); default by the target's kind.
    out : path, optional
        Folder for ``results.csv``, ``results.json``, ``folds.json`` and the finished folds (resumed on rerun).
    random_state : int, default=0
        Seed of the default protocol and the chance baseline; recorded.
    baselines : bool, default=True
        Score the chance and majority baselines beside the pipelines.
    data_home : path, optional
        Data home of registered datasets (default ``$HAPTICLEARN_DATA``).
    overwrite : bool, default=False
        Replace an existing ``results.json`` under ``out``.
    data : TaskData, optional
        Already loaded data (skips ``task.load``).
    """

    def __init__(
        self,
        task: Task | str,
        protocol=None,
        scoring=None,
        out: str | os.PathLike | None = None,
        *,
        random_state: int = 0,
        baselines: bool = True,
        data_home: str | os.PathLike | None = None,
        overwrite: bool = False,
        data: TaskData | None = None,
    ):
        self.task = get_task(task)
        self.protocol = protocol
        self.scoring = scoring
        self.out = out
        self.random_state = random_state
        self.baselines = baselines
        self.data_home = data_home
        self.overwrite = overwrite
        self.data = data

    def load(self) -> TaskData:
        """The task's data (loaded once)."""
        if self.data is None:
            self.data = self.task.load(self.data_home)
        return self.data

    def run(
        self,
        pipelines: Mapping[str, Any],
        *,
        X: Mapping[str, Any] | None = None,
        leaky: Iterable[str] = (),
        outputs: Mapping[str, Sequence[str]] | None = None,
        n_jobs: int | None = None,
    ) -> Results:
        """Fit and score every pipeline on every fold; returns :class:`Results` (also saved under ``out``).

        ``X`` maps a pipeline name to its own input (precomputed trial-wise features, or ``label -> input`` for
        per-label protocols); others get the task's input. ``leaky`` names pipelines that see test labels by
        design: their rows say ``leaky=True``, next to the honest ones. ``outputs`` maps a pipeline of a
        multioutput task to the outputs it is trained and scored on (default: all).

        A fitted pipeline with an ``n_copies_`` attribute predicts that many copies of every test trial (test-time
        augmentation, copy-major: copy 0 of every test trial, then copy 1, ...); each copy is scored against its
        trial's labels and object.

        ``n_jobs`` fits folds (of every pipeline and scope) on that many joblib workers; ``None`` is 1 unless
        inside a ``joblib.parallel_config`` (a Dask cluster: ``docs/scale-out.md``). Every fold's seed comes from
        ``(random_state, scope, fold)`` and the rows are gathered in the serial order, so the Results, the saved
        folds and resuming are the same for any ``n_jobs`` and backend.
        """
        if not pipelines:
            raise ValueError("no pipelines to evaluate")
        clash = set(pipelines) & set(BASELINES)
        if clash and self.baselines:
            raise ValueError(f"pipeline names {sorted(clash)} are reserved for the baselines")
        unknown = (set(X or {}) | set(leaky)) - set(pipelines)
        if unknown:
            raise ValueError(f"X / leaky name pipelines that are not given: {sorted(unknown)}")
        outputs = dict(outputs or {})
        if outputs and self.task.kind != "multioutput":
            raise ValueError(f"outputs: task {self.task.name!r} is {self.task.kind}, not multioutput")
        if set(outputs) - set(pipelines):
            raise ValueError(f"outputs name pipelines that are not given: {sorted(set(outputs) - set(pipelines))}")
        out = Path(self.out) if self.out is not None else None
        if out is not None and (out / "results.json").exists() and not self.overwrite:
            raise FileExistsError(f"{out / 'results.json'} exists; pass overwrite=True or choose another out")
        data = self.load()
        protocol = self.protocol if self.protocol is not None else self.task.default_protocol(data, self.random_state)
        multilabel = data.y.ndim == 2 and self.task.kind == "multilabel"
        per_label = multilabel and getattr(protocol, "per_label", False)
        kind = "binary" if per_label else self.task.kind
        scoring = check_scoring(self.scoring, kind)
        all_pipes = dict(pipelines)
        if self.baselines:
            all_pipes = {**{n: make(self.random_state) for n, make in BASELINES.items()}, **all_pipes}
        leaky = set(leaky)
        columns = {name: self._columns(name, cols, data) for name, cols in outputs.items()}

        scopes = [(str(c), j) for j, c in enumerate(data.classes)] if per_label else [("", None)]
        frames, manifest, fold_entries = [], [], []
        jobs: list[tuple] = []  # one fitted fold each, in the serial order (scope, pipeline, fold)
        layout: list[tuple] = []
        notes: list[str] = []  # Results.warnings: what a reader must know before trusting a number
        for scope, j in scopes:
            y = data.y[:, j].astype(int) if j is not None else data.y
            splitter = protocol.for_label(j) if j is not None and hasattr(protocol, "for_label") else protocol
            y_split = y if y.ndim == 1 else None
            folds = list(splitter.split(data.X, y_split, data.groups))
            for train, test in folds:  # the guard, whatever splitter the user passed
                check_split(splitter, data.groups, train, test)
            fold_manifest = split_manifest(splitter, groups=data.groups, folds=folds, trial_ids=data.trial_ids)
            for m in fold_manifest:
                m["scope"] = scope
            manifest.extend(fold_manifest)
            notes.extend(unseen_class_warnings(y, folds, data.classes, scope))
            for name, estimator in all_pipes.items():
                inputs = self._input(name, X, data, scope)
                cols = columns.get(name)
                y_pipe = y if cols is None else y[:, cols]
                digest = _config_hash(self.task.name, estimator, splitter, scoring, self.random_state, scope, cols)
                self._say_resuming(name, scope, folds, digest, data, out)
                for k, (train, test) in enumerate(folds):
                    jobs.append((name, scope, k, estimator, inputs, y_pipe, train, test, digest))
                    layout.append((cols, fold_manifest[k], name in leaky))
        entries = self._run_folds(jobs, data, out, n_jobs)
        for entry, (cols, fold, is_leaky) in zip(entries, layout):  # the serial order, whatever ran where
            if cols is not None:
                entry["outputs"] = [str(data.classes[c]) for c in cols]
            fold_entries.append(entry)
            frames.append(self._rows(entry, scoring, kind, data, fold, is_leaky))
        frame = pd.concat(frames, ignore_index=True)
        config = {
            "task": self.task.name,
            "protocol": repr(protocol),
            "scoring": list(scoring),
            "pipelines": {n: repr(p) for n, p in all_pipes.items()},
            "leaky": sorted(leaky),
            "outputs": {n: list(c) for n, c in outputs.items()},
        }
        record = run_record(config, self.random_state)
        record.update(
            task=self.task.to_dict(),
            protocol={
                "name": type(protocol).__name__,
                "description": getattr(protocol, "protocol", type(protocol).__name__),
                "object_overlap": bool(getattr(protocol, "allows_object_overlap", False)),
                "per_label": bool(per_label),
                "n_folds": len(manifest),
            },
            kind=self.task.kind,
            classes=[str(c) for c in data.classes],
            n_trials=len(data.groups),
            n_objects=len(np.unique(data.groups)),
        )
        notes.extend(straddling_warnings(manifest))
        notes.extend(uncomputed_metric_warnings(frame))
        for note in notes:
            logger.warning("warning: %s", note)
        results = Results(frame, manifest, fold_entries, record, warnings=notes)
        if out is not None:
            results.save(out, overwrite=self.overwrite)
        return results

    @staticmethod
    def _columns(name: str, names: Sequence[str], data: TaskData) -> list[int]:
        """Column positions of the outputs ``names`` of pipeline ``name``."""
        known = [str(c) for c in data.classes]
        unknown = [n for n in names if n not in known]
        if unknown or not names:
            raise ValueError(f"outputs[{name!r}]: {unknown or 'none'} are not outputs of the task; choose from {known}")
        return [known.index(n) for n in names]

    @staticmethod
    def _input(name: str, X: Mapping[str, Any] | None, data: TaskData, scope: str):
        if name in BASELINES:
            return np.zeros((len(data.groups), 1))
        given = (X or {}).get(name, data.X)
        return given(scope) if callable(given) and not hasattr(given, "__getitem__") else given

    @staticmethod
    def _say_resuming(name, scope, folds, digest, data: TaskData, out) -> None:
        """Log, before the work starts, how many folds of ``name`` finished in an earlier run and will be reused."""
        if out is None:
            return
        folder = out / "folds" / name / (scope or "_all")
        done = 0
        for k, (_, test) in enumerate(folds):
            path = folder / f"fold_{k}.json"
            if path.exists():
                entry = json.loads(path.read_text())
                done += entry.get("hash") == digest and entry.get("test_trials") == data.trial_ids[test].tolist()
        if done:
            label = f"{name} [{scope}]" if scope else name
            logger.warning("resuming: %d/%d folds done for %s (reused from %s)", done, len(folds), label, folder)

    def _run_folds(self, jobs: list[tuple], data: TaskData, out: Path | None, n_jobs: int | None) -> list[dict]:
        """Fit and predict every fold of ``jobs``, serially with a bar per pipeline, or on ``n_jobs`` workers.

        Workers get the fold's inputs, the trial and object ids and the seed, not the whole Evaluation; the
        results come back in the order of ``jobs``.
        """
        common = (self.random_state, data.trial_ids, data.groups, out)
        if effective_n_jobs(n_jobs) == 1:
            entries = []
            for (name, scope), group in itertools.groupby(jobs, key=lambda job: job[:2]):
                desc = f"{self.task.name} {name}" + (f" [{scope}]" if scope else "")
                entries.extend(_fit_fold(*job, *common) for job in progress(list(group), desc=desc))
            return entries
        return run_batches(_fit_fold, [(*job, *common) for job in jobs], n_jobs=n_jobs, desc=f"{self.task.name}: folds")

    def _rows(self, entry, scoring, kind, data: TaskData, fold: dict, leaky: bool) -> pd.DataFrame:
        yt, yp = aligned(entry["y_true"], entry["y_pred"])
        classes = np.asarray(entry.get("outputs", data.classes)) if kind != "binary" else np.asarray([0, 1])
        groups = np.asarray(entry["object_ids"], dtype=object)
        rows = []
        for metric in scoring:
            for label, value in score(metric, kind, yt, yp, classes, groups).items():
                rows.append({"metric": metric, "label": entry["scope"] or label, "value": value})
        frame = pd.DataFrame(rows)
        frame["task"], frame["data"] = self.task.name, self.task.data
        frame["pipeline"], frame["fold"] = entry["pipeline"], entry["fold"]
        frame["n_train_objects"], frame["n_test_objects"] = len(fold["train_objects"]), len(fold["test_objects"])
        frame["n_train_trials"], frame["n_test_trials"] = fold["n_train"], fold["n_test"]
        frame["leaky"], frame["object_overlap"] = leaky, bool(fold["straddling_objects"])
        return frame
