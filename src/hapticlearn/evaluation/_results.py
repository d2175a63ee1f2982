"""`Results`: the tidy table of an :class:`~hapticlearn.evaluation.Evaluation`, its manifest and predictions.

One row per pipeline × fold × metric × label, with the numbers of train/test objects and trials and the flags
``leaky`` (the pipeline saw test labels by design) and ``object_overlap`` (objects straddle train and test in that
fold). Beside the table: the split manifest (train/test object **and** trial ids of every fold), the pooled
predictions (for confidence intervals over objects), the hyperparameters each fold chose, and the run record.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..model_selection import bootstrap_ci
from ..utils import to_jsonable, write_json
from ._scoring import score

__all__ = ["Results", "straddling_warnings", "uncomputed_metric_warnings", "unseen_class_warnings"]

COLUMNS = (
    "task",
    "data",
    "pipeline",
    "fold",
    "metric",
    "label",
    "value",
    "n_train_objects",
    "n_test_objects",
    "n_train_trials",
    "n_test_trials",
    "leaky",
    "object_overlap",
)
_FILES = ("results.csv", "results.json", "folds.json")


class Results:
    """Outcome of :meth:`Evaluation.run`.

    Attributes
    ----------
    frame : DataFrame
        The tidy table (columns :data:`COLUMNS`); ``label`` is ``""`` for a value over all labels (a per-label
        metric's mean over labels) and the label or output name otherwise.
    manifest : list of dict
        Every fold of every scope: ``scope`` (``""``, or the label evaluated on its own splits), ``fold``,
        train/test object ids and trial ids, straddling objects.
    folds : list of dict
        Per pipeline, scope and fold: test trial ids, object ids, true and predicted labels, chosen hyperparameters.
    record : dict
        Run record (config, versions, seed, time), the task, the protocol, the target's kind and classes.
    warnings : list of str
        What a reader must know before trusting a number: a test class never seen in training, objects that
        straddle train and test, a requested metric that could not be computed. Never silently dropped: saved in
        ``results.json`` and shown in every report.
    """

    def __init__(self, frame: pd.DataFrame, manifest: list[dict], folds: list[dict], record: dict[str, Any],
                 warnings: list[str] | None = None):
        self.frame = frame.reindex(columns=list(COLUMNS))
        self.manifest = manifest
        self.folds = folds
        self.record = record
        self.warnings = list(warnings or [])

    def __repr__(self) -> str:
        pipes = list(dict.fromkeys(self.frame["pipeline"]))
        return (
            f"<Results | task {self.record['task']['name']!r} ({self.record['task']['data']} data) | "
            f"{self.record['protocol']['description']} | pipelines {pipes}>"
        )

    def to_frame(self) -> pd.DataFrame:
        """A copy of the tidy table."""
        return self.frame.copy()

    # -- summary ---------------------------------------------------------------------------------------------
    def summary(self, *, ci: bool = True, n_boot: int = 1000, level: float = 0.95, random_state=0) -> pd.DataFrame:
        """Mean and std over folds per pipeline, metric and label, with a bootstrap CI over test objects.

        The CI resamples the test objects of the pooled predictions (all folds), so it bounds ``pooled``, the
        metric on those pooled predictions; that can differ from the fold ``mean`` (F1 over leave-one-object-out
        folds, say, where a fold without positives scores 0), and then the mean may lie outside the CI. Where
        every label was evaluated on its own splits, the ``""`` row is the mean over labels of their fold means
        and has no CI.
        """
        f = self.frame
        keys = ["pipeline", "metric", "label"]
        grouped = f.groupby(keys, sort=False)
        out = grouped["value"].agg(mean="mean", std="std", n_folds="count").reset_index()
        flags = grouped[["leaky", "object_overlap"]].any().reset_index(drop=True)
        out[["leaky", "object_overlap"]] = flags
        scopes = {m["scope"] for m in self.manifest}
        if scopes != {""}:  # every label on its own splits: headline = mean over labels
            heads = (
                out[out["label"] != ""]
                .groupby(["pipeline", "metric"], sort=False)
                .agg(mean=("mean", "mean"), leaky=("leaky", "any"), object_overlap=("object_overlap", "any"))
                .reset_index()
            )
            heads["label"], heads["std"], heads["n_folds"] = "", np.nan, np.nan
            out = pd.concat([heads, out], ignore_index=True)
        out.insert(0, "data", self.record["task"]["data"])
        out.insert(0, "task", self.record["task"]["name"])
        if ci:
            bounds = [self._ci(r.pipeline, r.metric, r.label, n_boot, level, random_state) for r in out.itertuples()]
            out["ci_low"] = [b[0] for b in bounds]
            out["ci_high"] = [b[1] for b in bounds]
            out["pooled"] = [b[2] for b in bounds]
        return out.sort_values(["pipeline", "metric", "label"], kind="stable").reset_index(drop=True)

    def pooled_predictions(self, pipeline: str, label: str = "") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(y_true, y_pred, object_ids)`` of ``pipeline`` over every test fold (of ``label``'s own splits where
        each label was evaluated on its own), e.g. for a confusion matrix of the pooled test folds."""
        if not any(e["pipeline"] == pipeline and e["scope"] == label for e in self.folds):
            pipes = sorted({e["pipeline"] for e in self.folds})
            raise KeyError(f"no predictions of pipeline {pipeline!r} (label {label!r}); pipelines: {pipes}")
        return self._pooled(pipeline, label)

    def _pooled(self, pipeline: str, scope: str):
        entries = [e for e in self.folds if e["pipeline"] == pipeline and e["scope"] == scope]
        yt = np.concatenate([np.asarray(e["y_true"]) for e in entries])
        yp = np.concatenate([np.asarray(e["y_pred"]) for e in entries])
        groups = np.concatenate([np.asarray(e["object_ids"], dtype=object) for e in entries])
        return yt, yp, groups

    def _ci(self, pipeline: str, metric: str, label: str, n_boot: int, level: float, random_state):
        per_label = {m["scope"] for m in self.manifest} != {""}
        if per_label and label == "":
            return np.nan, np.nan, np.nan
        scope = label if per_label else ""
        kind = "binary" if per_label else self.record["kind"]
        first = next(e for e in self.folds if e["pipeline"] == pipeline and e["scope"] == scope)
        classes = np.asarray(first.get("outputs", self.record["classes"]), dtype=object)  # the pipeline's outputs
        yt, yp, groups = self._pooled(pipeline, scope)
        if yt.ndim == 2 and yp.ndim == 2:
            yp = yp.astype(yt.dtype)

        def metric_fn(t, p, g):
            return score(metric, kind, t, p, classes, g)[label if not per_label else ""]

        try:
            res = bootstrap_ci(metric_fn, yt, yp, groups, n_boot=n_boot, level=level,
                               random_state=random_state, with_groups=True)
        except ValueError:
            return np.nan, np.nan, np.nan
        return res["low"], res["high"], res["estimate"]

    def _pooled_labels(self, pipeline: str, labels: list[str]):
        """Per-label test predictions of ``pipeline`` as one trial x label 0/1 table (0 where not tested)."""
        trials: dict[Any, int] = {}
        objects: list[Any] = []
        cells = []
        for e in (e for e in self.folds if e["pipeline"] == pipeline):
            j = labels.index(e["scope"])
            for t, o, yt, yp in zip(e["test_trials"], e["object_ids"], e["y_true"], e["y_pred"], strict=True):
                if t not in trials:
                    trials[t] = len(trials)
                    objects.append(o)
                cells.append((trials[t], j, int(yt), int(yp)))
        y_true = np.zeros((len(trials), len(labels)), dtype=int)
        y_pred = np.zeros_like(y_true)
        tested = np.zeros(y_true.shape, dtype=bool)
        for i, j, yt, yp in cells:
            if tested[i, j]:
                raise ValueError(f"trial {list(trials)[i]!r} is tested more than once for label {labels[j]!r}")
            tested[i, j], y_true[i, j], y_pred[i, j] = True, yt, yp
        return y_true, y_pred, np.asarray(objects, dtype=object)

    def f1_by_object(self, *, n_boot: int = 1000, level: float = 0.95, random_state=0) -> pd.DataFrame:
        """Paper 004's F1 "calculated by object rather than by adjective", for per-label protocols, per pipeline.

        Where every label was evaluated on its own splits (Penn's per-adjective splits), ``summary`` averages by
        label. This pools the labels into one trial x label table instead: each test trial is scored on the labels
        whose test split held it (the others count as neither true nor predicted), its F1 averaged within and
        then over objects (scorer ``f1_by_object``), with a bootstrap CI over the test objects.
        """
        if {m["scope"] for m in self.manifest} == {""}:
            raise ValueError("f1_by_object is for per-label protocols; elsewhere score 'f1_by_object' directly")
        labels = [str(c) for c in self.record["classes"]]
        rows = []
        for pipeline in dict.fromkeys(self.frame["pipeline"]):
            yt, yp, groups = self._pooled_labels(pipeline, labels)

            def metric_fn(t, p, g):
                return score("f1_by_object", "multilabel", t, p, labels, g)[""]

            res = bootstrap_ci(metric_fn, yt, yp, groups, n_boot=n_boot, level=level, random_state=random_state,
                               with_groups=True)
            rows.append({
                "task": self.record["task"]["name"],
                "data": self.record["task"]["data"],
                "pipeline": pipeline,
                "metric": "f1_by_object",
                "value": res["estimate"],
                "ci_low": res["low"],
                "ci_high": res["high"],
                "n_objects": res["n_objects"],
                "n_trials": len(yt),
                "leaky": bool(self.frame.loc[self.frame["pipeline"] == pipeline, "leaky"].any()),
            })
        return pd.DataFrame(rows)

    # -- files -----------------------------------------------------------------------------------------------
    def save(self, folder: str | os.PathLike, *, overwrite: bool = False) -> Path:
        """Write ``results.csv`` (the table), ``results.json`` (record and summary) and ``folds.json``; atomic."""
        folder = Path(folder)
        if (folder / "results.json").exists() and not overwrite:
            raise FileExistsError(f"{folder / 'results.json'} exists; pass overwrite=True to replace it")
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / ".results.csv.tmp"
        self.frame.to_csv(tmp, index=False)
        os.replace(tmp, folder / "results.csv")
        write_json(folder / "folds.json", {"manifest": self.manifest, "folds": self.folds}, overwrite=True)
        summary = self.summary(ci=False).to_dict(orient="records")
        write_json(folder / "results.json", {**self.record, "warnings": self.warnings, "summary": summary},
                   overwrite=True)
        return folder

    @classmethod
    def load(cls, folder: str | os.PathLike) -> Results:
        """Read what :meth:`save` wrote."""
        folder = Path(folder)
        missing = [f for f in _FILES if not (folder / f).is_file()]
        if missing:
            raise FileNotFoundError(f"{folder} is not a saved Results folder: missing {missing}")
        frame = pd.read_csv(folder / "results.csv", dtype={"label": str, "pipeline": str, "metric": str},
                            keep_default_na=False, na_values={"value": ["", "nan", "NaN"]})
        frame["value"] = frame["value"].astype(float)
        record = json.loads((folder / "results.json").read_text())
        record.pop("summary", None)
        warnings = record.pop("warnings", [])
        folds = json.loads((folder / "folds.json").read_text())
        return cls(frame, folds["manifest"], folds["folds"], record, warnings=warnings)

    def to_json(self) -> dict[str, Any]:
        """Record, summary and manifest as one JSON-ready dict."""
        return to_jsonable({**self.record, "warnings": self.warnings,
                            "summary": self.summary(ci=False).to_dict(orient="records"), "manifest": self.manifest})


# -- warnings --------------------------------------------------------------------------------------------------
def unseen_class_warnings(y: np.ndarray, folds, classes, scope: str = "") -> list[str]:
    """One warning per fold whose test side holds a class (or a label's positives) absent from its training side.

    A pipeline cannot predict a class it never saw, so such a fold scores near zero whatever the features; the
    usual cause is a plain group k-fold putting every object of a rare class into one test fold.
    """
    y = np.asarray(y)
    where = f" [{scope}]" if scope else ""
    out = []
    for k, (train, test) in enumerate(folds):
        if y.ndim == 1:
            unseen = sorted(set(y[test].tolist()) - set(y[train].tolist()), key=str)
            if scope:  # one label of a multilabel task on its own splits: only unseen positives matter
                unseen = [c for c in unseen if c == 1]
            names = [scope if scope else str(c) for c in unseen]
            what = "positives of label" if scope else "class(es)"
            n_test = int(np.isin(y[test], unseen).sum())
        else:  # multilabel (0/1 columns) or multioutput (a class per column)
            names, n_test = [], 0
            binary = y.dtype.kind in "iub" and set(np.unique(y).tolist()) <= {0, 1}
            for j, c in enumerate(classes):
                missing = set(y[test, j].tolist()) - set(y[train, j].tolist())
                if binary:
                    missing &= {1}  # a label whose positives are all in test
                if missing:
                    names.append(str(c) if binary else f"{c}={sorted(missing, key=str)}")
            what = "positives of label(s)" if binary else "output value(s)"
        if names:
            count = f" ({n_test} test trials)" if n_test else ""
            fix = ("adjective_stratified" if y.ndim == 2 or scope else "stratified_group_kfold, category_covering")
            out.append(f"fold {k}{where}: test {what} {names} never seen in training{count}; no pipeline can "
                       "predict them, so this fold understates every score; choose a protocol that keeps every "
                       f"class in training ({fix})")
    return out


def straddling_warnings(manifest: list[dict]) -> list[str]:
    """One warning when objects straddle train and test in any fold (by design or not)."""
    folds = [m for m in manifest if m.get("straddling_objects")]
    if not folds:
        return []
    objects = sorted({o for m in folds for o in m["straddling_objects"]}, key=str)
    return [f"{len(objects)} object(s) straddle train and test in {len(folds)} of {len(manifest)} folds "
            f"(e.g. {objects[:3]}): these numbers describe new touches of known objects, not unfelt objects"]


def uncomputed_metric_warnings(frame: pd.DataFrame) -> list[str]:
    """One warning per pipeline and metric with folds whose value could not be computed (NaN)."""
    bad = frame[frame["value"].isna()]
    out = []
    for (pipeline, metric), rows in bad.groupby(["pipeline", "metric"], sort=False):
        folds = sorted(set(rows["fold"].tolist()))
        out.append(f"metric {metric!r} could not be computed for pipeline {pipeline!r} in fold(s) {folds}; its "
                   "mean is over the other folds")
    return out
