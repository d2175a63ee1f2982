"""The experiment runner behind ``hapticlearn evaluate CONFIG.yaml --out DIR``.

A config names the dataset, the channels, the pipeline, the task, the split protocol and the metrics. The runner
writes, into ``DIR``:

- ``results.json``: run record (config, seed, versions), the protocol and whether it lets objects straddle, the
  split manifest (object ids per fold), per-fold and pooled metrics, a bootstrap CI over test objects;
- ``folds/fold_<k>.csv`` (predictions per trial) and ``folds/fold_<k>.json`` (that fold's metrics): a run that is
  interrupted resumes from the finished folds;
- ``per_label_f1.png``, ``confusion.png`` (single-label tasks), ``feature_pca.png`` and ``report.html``.

Example config::

    dataset: demo                 # "demo", a registered dataset name, or a hapticlearn .h5 file
    dataset_options: {n_objects: 12, n_trials: 4}
    task: material
    eps: [squeeze, slide]
    modalities: [biotac0]
    n_timepoints: 100
    pipeline: {features: statistics, classifier: random_forest, params: {n_estimators: 100}}
    split: {protocol: stratified_group_kfold, n_splits: 3}
    metrics: [accuracy, f1, per_label, confusion, bootstrap_ci]
    seed: 0
    plots: true                   # per-label F1 bars, confusion matrix, PCA map (needs matplotlib)
"""

from __future__ import annotations

import hashlib
import html
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from sklearn.base import clone
from sklearn.metrics import f1_score
from sklearn.pipeline import make_pipeline

from ..model_selection import _metrics as M
from ..model_selection import _splits as S
from ..utils import logger, progress, run_record, to_jsonable, write_json

__all__ = ["PROTOCOLS", "load_config", "run_evaluation", "validate_config"]

#: split protocol name -> (splitter class, needs y to split)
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
_SEEDED = {
    "group_kfold",
    "stratified_group_kfold",
    "category_covering",
    "adjective_stratified",
    "within_object",
    "train_val_test",
    "repeated_shuffle",
}
FEATURES = ("statistics", "raw")
METRICS = ("accuracy", "f1", "per_label", "confusion", "auc", "hamming", "bootstrap_ci")
_KEYS = {
    "dataset",
    "dataset_options",
    "task",
    "eps",
    "modalities",
    "n_timepoints",
    "pipeline",
    "split",
    "metrics",
    "seed",
    "name",
    "plots",
}


def load_config(path: str | Path) -> dict[str, Any]:
    """Read a YAML (or JSON) config and validate it."""
    import yaml

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"config file {path} not found")
    with open(path) as f:
        config = yaml.safe_load(f)
    return validate_config(config, base=path.parent)


def validate_config(config: Any, *, base: Path | None = None) -> dict[str, Any]:
    """Check a config and fill defaults; errors name the offending field."""
    from ..models import CLASSIFIERS

    if not isinstance(config, dict):
        raise ValueError(f"a config must be a mapping, got {type(config).__name__}")
    unknown = set(config) - _KEYS
    if unknown:
        raise ValueError(f"config: unknown field(s) {sorted(unknown)}; known: {sorted(_KEYS)}")
    for key in ("dataset", "task"):
        if not isinstance(config.get(key), str) or not config[key]:
            raise ValueError(f"config.{key} is required and must be a string")
    out = dict(config)
    if base is not None and out["dataset"].endswith((".h5", ".hdf5")) and not Path(out["dataset"]).is_absolute():
        out["dataset"] = str((base / out["dataset"]).resolve())
    out.setdefault("dataset_options", {})
    out.setdefault("seed", 0)
    out.setdefault("plots", True)
    if not isinstance(out["plots"], bool):
        raise ValueError(f"config.plots must be true or false, got {out['plots']!r}")
    if not isinstance(out["seed"], int):
        raise ValueError(f"config.seed must be an integer, got {out['seed']!r}")
    for key in ("eps", "modalities"):
        v = out.get(key)
        if v is not None and not (isinstance(v, list) and all(isinstance(s, str) for s in v)):
            raise ValueError(f"config.{key} must be a list of names, got {v!r}")
    n_tp = out.get("n_timepoints")
    if n_tp is not None and (not isinstance(n_tp, int) or n_tp < 2):
        raise ValueError(f"config.n_timepoints must be an integer >= 2, got {n_tp!r}")
    pipe = dict(out.get("pipeline") or {})
    pipe.setdefault("features", "statistics")
    pipe.setdefault("classifier", "random_forest")
    pipe.setdefault("params", {})
    pipe.setdefault("multilabel", "per_label")
    extra = set(pipe) - {"features", "classifier", "params", "multilabel"}
    if extra:
        raise ValueError(f"config.pipeline: unknown field(s) {sorted(extra)}")
    if pipe["features"] not in FEATURES:
        raise ValueError(f"config.pipeline.features must be one of {FEATURES}, got {pipe['features']!r}")
    if pipe["classifier"] not in CLASSIFIERS:
        raise ValueError(f"config.pipeline.classifier must be one of {CLASSIFIERS}, got {pipe['classifier']!r}")
    rocket = pipe["classifier"] in ("minirocket", "multirocket")
    if rocket != (pipe["features"] == "raw"):
        raise ValueError("config.pipeline: minirocket/multirocket need features: raw, and only they take raw signals")
    if pipe["multilabel"] not in ("per_label", "chain"):
        raise ValueError(f"config.pipeline.multilabel must be 'per_label' or 'chain', got {pipe['multilabel']!r}")
    if not isinstance(pipe["params"], dict):
        raise ValueError("config.pipeline.params must be a mapping")
    out["pipeline"] = pipe
    split = dict(out.get("split") or {"protocol": "group_kfold"})
    protocol = split.pop("protocol", None)
    if protocol not in PROTOCOLS:
        raise ValueError(f"config.split.protocol must be one of {sorted(PROTOCOLS)}, got {protocol!r}")
    if protocol == "predefined" and "test_folds" not in split:
        raise ValueError("config.split: protocol 'predefined' needs test_folds (a list with one fold per trial)")
    out["split"] = {"protocol": protocol, **split}
    metrics = out.get("metrics") or ["accuracy", "f1", "per_label", "confusion", "bootstrap_ci"]
    bad = [m for m in metrics if m not in METRICS]
    if bad:
        raise ValueError(f"config.metrics: unknown metric(s) {bad}; choose from {METRICS}")
    out["metrics"] = list(metrics)
    return out


def _load_dataset(config: dict[str, Any]):
    from .._trialset import TrialSet

    name, opts = config["dataset"], config["dataset_options"]
    if name == "demo":
        from ..sim import make_demo_trials

        ts = make_demo_trials(**{"random_state": config["seed"], **opts})
    elif name.endswith((".h5", ".hdf5")):
        from ..io import read_trialset

        ts = read_trialset(name, **opts)
    else:
        from ..datasets import load_dataset

        ts = load_dataset(name, **opts)
    if not isinstance(ts, TrialSet):
        raise ValueError(f"dataset {name!r} loads as a {type(ts).__name__}, not a TrialSet; the runner needs trials")
    return ts


def _make_splitter(config: dict[str, Any]):
    spec = dict(config["split"])
    protocol = spec.pop("protocol")
    cls = PROTOCOLS[protocol]
    if protocol in _SEEDED:
        spec.setdefault("random_state", config["seed"])
    if protocol == "within_object" and "ratio" in spec:
        spec["ratio"] = tuple(spec["ratio"])
    try:
        return cls(**spec)
    except TypeError as err:
        raise ValueError(f"config.split: bad parameters for protocol {protocol!r}: {err}") from None


def _make_model(config: dict[str, Any], multilabel: bool):
    from ..features import ChannelStatistics
    from ..models import AdjectiveChainClassifier, PerLabelClassifier, make_classifier

    pipe = config["pipeline"]
    clf = make_classifier(pipe["classifier"], random_state=config["seed"], **pipe["params"])
    if multilabel:
        clf = (
            PerLabelClassifier(clf)
            if pipe["multilabel"] == "per_label"
            else AdjectiveChainClassifier(clf, order="random", random_state=config["seed"])
        )
    if pipe["features"] == "statistics":
        return make_pipeline(ChannelStatistics(), clf)
    return clf


def _scores(model, X) -> np.ndarray | None:
    """Positive-class (multilabel) or per-class (single-label) scores, if the model gives any."""
    try:
        return np.asarray(model.predict_proba(X))
    except AttributeError:
        try:
            return np.asarray(model.decision_function(X))
        except AttributeError:
            return None


def _hash(config: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(to_jsonable(config), sort_keys=True).encode()).hexdigest()[:16]


def _fold_metrics(y_true, y_pred, y_score, classes, multilabel: bool, metrics: list[str]) -> dict[str, Any]:
    if multilabel:
        full = M.score_multilabel(y_true, y_pred, y_score if "auc" in metrics else None, labels=classes)
        # requested metric -> key of the full score (one the score lacks is skipped)
        wanted = {
            "accuracy": "exact_match",
            "f1": "f1",
            "per_label": "per_label",
            "hamming": "hamming_loss",
            "auc": "auc",
        }
    else:
        full = M.score_single(y_true, y_pred, labels=classes)
        wanted = {"accuracy": "accuracy", "f1": "f1", "per_label": "per_label", "confusion": "confusion"}
    out = {key: full[key] for metric, key in wanted.items() if metric in metrics and key in full}
    scores_every_class = y_score is not None and y_score.ndim == 2 and y_score.shape[1] == len(classes)
    if not multilabel and "auc" in metrics and scores_every_class:
        onehot = (np.asarray(y_true)[:, None] == np.asarray(classes)[None, :]).astype(int)
        out["auc"] = M.per_label_auc(onehot, y_score, labels=classes)
    return out


def run_evaluation(config: dict[str, Any], out_dir: str | Path, *, overwrite: bool = False) -> dict[str, Any]:
    """Run ``config`` into ``out_dir``; resumes from finished folds of an interrupted run with the same config."""
    config = validate_config(config)
    out_dir = Path(out_dir)
    results_path = out_dir / "results.json"
    if results_path.exists() and not overwrite:
        raise FileExistsError(f"{results_path} exists; pass overwrite=True (--overwrite) to run again")
    fold_dir = out_dir / "folds"
    fold_dir.mkdir(parents=True, exist_ok=True)
    stamp = out_dir / "config.json"
    digest = _hash(config)
    if stamp.exists():
        previous = json.loads(stamp.read_text()).get("hash")
        if previous != digest:
            if not overwrite:
                raise ValueError(f"{out_dir} holds folds of a different config; use another --out or --overwrite")
            for f in fold_dir.iterdir():
                f.unlink()
    write_json(stamp, {"hash": digest, "config": config}, overwrite=True)

    trials = _load_dataset(config)
    y, classes = trials.labels(config["task"])
    multilabel = y.ndim == 2
    X = trials.to_array(config.get("eps"), config.get("modalities"), n_timepoints=config.get("n_timepoints"))
    groups = trials.groups
    splitter = _make_splitter(config)
    y_split = y if not multilabel else (y[:, 0] if config["split"]["protocol"] == "adjective_stratified" else None)
    needs_y = config["split"]["protocol"] in ("stratified_group_kfold", "category_covering", "adjective_stratified")
    if needs_y and y_split is None:
        raise ValueError(f"split protocol {config['split']['protocol']!r} needs a single-label task")
    folds = list(splitter.split(X, y_split, groups))
    manifest = S.split_manifest(splitter, X, y_split, groups, folds=folds)
    model = _make_model(config, multilabel)
    metrics = config["metrics"]

    fold_results, pooled = [], []
    for k, (train, test) in enumerate(progress(folds, desc=f"evaluate {config.get('name', config['task'])}")):
        json_path, csv_path = fold_dir / f"fold_{k}.json", fold_dir / f"fold_{k}.csv"
        if json_path.exists() and csv_path.exists():
            done = json.loads(json_path.read_text())
            if done.get("test_objects") == manifest[k]["test_objects"]:
                logger.info("fold %d: finished earlier, reusing %s", k, json_path)
                fold_results.append(done)
                pooled.append(pd.read_csv(csv_path, dtype={"object_id": str, "trial_id": str}))
                continue
        fitted = clone(model).fit(X[train], y[train])
        pred = np.asarray(fitted.predict(X[test]))
        score = _scores(fitted, X[test])
        table = pd.DataFrame({"trial_id": trials.trial_ids[test], "object_id": groups[test]})
        if multilabel:
            for j, c in enumerate(classes):
                table[f"true/{c}"] = y[test][:, j]
                table[f"pred/{c}"] = pred[:, j]
                if score is not None:
                    table[f"score/{c}"] = score[:, j]
        else:
            table["true"], table["pred"] = y[test], pred
        entry = {
            "fold": k,
            "test_objects": manifest[k]["test_objects"],
            "metrics": _fold_metrics(y[test], pred, score, classes, multilabel, metrics),
        }
        _atomic_csv(table, csv_path)
        write_json(json_path, entry, overwrite=True)
        fold_results.append(entry)
        pooled.append(table)

    all_preds = pd.concat(pooled, ignore_index=True)
    if multilabel:
        yt = all_preds[[f"true/{c}" for c in classes]].to_numpy().astype(int)
        yp = all_preds[[f"pred/{c}" for c in classes]].to_numpy().astype(int)
        sc_cols = [f"score/{c}" for c in classes]
        ys = all_preds[sc_cols].to_numpy() if all(c in all_preds for c in sc_cols) else None
        metric_fn = lambda a, b: f1_score(a, b, average="macro", zero_division=0)  # noqa: E731
    else:
        # compare as strings: predictions reread from a resumed fold's CSV lose their dtype
        yt, yp, ys = all_preds["true"].astype(str).to_numpy(), all_preds["pred"].astype(str).to_numpy(), None
        classes = np.asarray([str(c) for c in classes])
        metric_fn = M.accuracy
    overall = _fold_metrics(yt, yp, ys, classes, multilabel, metrics)
    if "bootstrap_ci" in metrics:
        overall["bootstrap_ci"] = {
            "metric": "macro F1" if multilabel else "accuracy",
            **M.bootstrap_ci(
                metric_fn, yt, yp, all_preds["object_id"].to_numpy(), n_boot=500, random_state=config["seed"]
            ),
        }
    per_fold_main = [f["metrics"].get("exact_match" if multilabel else "accuracy") for f in fold_results]
    per_fold_main = [v for v in per_fold_main if v is not None]
    results = run_record(config, config["seed"])
    results.update(
        {
            "dataset": {
                "n_trials": len(trials),
                "n_objects": trials.n_objects,
                "n_channels": int(X.shape[1]),
                "n_timepoints": int(X.shape[2]),
                "task": config["task"],
                "kind": "multilabel" if multilabel else "single",
                "classes": list(map(str, classes)),
            },
            "protocol": {
                "name": config["split"]["protocol"],
                "description": splitter.protocol,
                "object_overlap": bool(splitter.allows_object_overlap),
                "n_folds": len(folds),
            },
            "split_manifest": manifest,
            "folds": fold_results,
            "metrics": overall,
            "summary": {
                ("exact_match" if multilabel else "accuracy") + "_per_fold": per_fold_main,
                "mean": float(np.mean(per_fold_main)) if per_fold_main else None,
                "std": float(np.std(per_fold_main)) if per_fold_main else None,
            },
        }
    )
    if splitter.allows_object_overlap:
        results["protocol"]["warning"] = (
            "objects straddle train and test in this protocol: results describe new "
            "touches of known objects, not unfelt objects"
        )
    if config["plots"]:
        _plots(out_dir, results, X, y, classes, multilabel, config)
    _report(out_dir, results)
    write_json(results_path, results, overwrite=overwrite)
    return results


def _atomic_csv(table: pd.DataFrame, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    table.to_csv(tmp, index=False)
    os.replace(tmp, path)


def _plots(out_dir: Path, results: dict, X, y, classes, multilabel: bool, config: dict) -> None:
    """Per-label F1 bars, confusion matrix (single-label) and a 2-D PCA map of the feature space."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover - matplotlib is the 'plot' extra
        logger.warning("matplotlib not installed: no plots")
        return
    from sklearn.decomposition import PCA
    from sklearn.preprocessing import StandardScaler

    from ..features import ChannelStatistics

    files = []
    per_label = results["metrics"].get("per_label")
    if per_label:
        fig, ax = plt.subplots(figsize=(max(4, 0.4 * len(per_label) + 2), 3))
        ax.bar(list(per_label), [v["f1"] for v in per_label.values()], color="tab:blue")
        ax.set_ylabel("F1 (pooled test folds)")
        ax.set_ylim(0, 1)
        ax.tick_params(axis="x", rotation=60)
        fig.subplots_adjust(bottom=0.35, left=0.15)
        fig.savefig(out_dir / "per_label_f1.png", dpi=100)
        plt.close(fig)
        files.append("per_label_f1.png")
    conf = results["metrics"].get("confusion")
    if conf:
        m = np.asarray(conf["matrix"])
        fig, ax = plt.subplots(figsize=(2 + 0.4 * len(m), 2 + 0.4 * len(m)))
        ax.imshow(m, cmap="Blues")
        ax.set_xticks(range(len(m)), conf["labels"], rotation=60)
        ax.set_yticks(range(len(m)), conf["labels"])
        for i in range(len(m)):
            for j in range(len(m)):
                ax.text(j, i, str(m[i, j]), ha="center", va="center", fontsize=7)
        ax.set_xlabel("predicted")
        ax.set_ylabel("true")
        fig.subplots_adjust(bottom=0.25, left=0.25)
        fig.savefig(out_dir / "confusion.png", dpi=100)
        plt.close(fig)
        files.append("confusion.png")
    F = ChannelStatistics().fit_transform(X)  # visual summary only (unsupervised, on all trials)
    Z = PCA(2, random_state=config["seed"]).fit_transform(StandardScaler().fit_transform(F))
    colour = y[:, 0] if multilabel else y
    label = f"{classes[0]} (first label)" if multilabel else config["task"]
    fig, ax = plt.subplots(figsize=(5, 4))
    for value in np.unique(colour):
        sel = colour == value
        ax.scatter(Z[sel, 0], Z[sel, 1], s=12, label=str(value))
    ax.set_xlabel("PC 1")
    ax.set_ylabel("PC 2")
    ax.set_title(f"feature space (channel statistics), coloured by {label}", fontsize=8)
    ax.legend(fontsize=6, markerscale=0.8)
    fig.savefig(out_dir / "feature_pca.png", dpi=100)
    plt.close(fig)
    files.append("feature_pca.png")
    results["plots"] = files


def _report(out_dir: Path, results: dict) -> None:
    """A self-contained HTML page (images referenced beside it)."""
    e = html.escape
    prot = results["protocol"]
    rows = "".join(
        f"<tr><td>{f['fold']}</td><td>{e(', '.join(map(str, f['test_objects'])))}</td>"
        f"<td>{e(json.dumps({k: v for k, v in f['metrics'].items() if isinstance(v, (int, float))}))}</td></tr>"
        for f in results["folds"]
    )
    headline = {
        k: v
        for k, v in results["metrics"].items()
        if k in ("accuracy", "exact_match", "f1", "hamming_loss", "bootstrap_ci")
    }
    imgs = "".join(f'<p><img src="{e(p)}" alt="{e(p)}"></p>' for p in results.get("plots", []))
    warning = f"<p style='color:#b00'><b>{e(prot['warning'])}</b></p>" if "warning" in prot else ""
    page = f"""<!doctype html><html><head><meta charset="utf-8"><title>hapticlearn evaluation</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:auto}}td,th{{border:1px solid #ccc;padding:2px 6px}}
table{{border-collapse:collapse}}pre{{background:#f6f6f6;padding:6px}}</style></head><body>
<h1>hapticlearn evaluation: {e(str(results["config"].get("name", results["config"]["task"])))}</h1>
<p>dataset <code>{e(results["config"]["dataset"])}</code>, task <code>{e(results["dataset"]["task"])}</code>
({e(results["dataset"]["kind"])}), {results["dataset"]["n_trials"]} trials of {results["dataset"]["n_objects"]}
objects; pipeline <code>{e(json.dumps(results["config"]["pipeline"]))}</code>; seed {results["seed"]};
created {e(results["created"])}.</p>
<h2>Protocol</h2><p>{e(prot["description"])} ({prot["n_folds"]} folds); objects straddle train and test:
<b>{"yes" if prot["object_overlap"] else "no"}</b></p>{warning}
<h2>Pooled test metrics</h2><pre>{e(json.dumps(to_jsonable(headline), indent=1))}</pre>
<h2>Folds</h2><table><tr><th>fold</th><th>test objects</th><th>metrics</th></tr>{rows}</table>
<h2>Plots</h2>{imgs}
<p>Full numbers: <code>results.json</code>; predictions: <code>folds/fold_*.csv</code>.</p></body></html>"""
    tmp = out_dir / ".report.html.tmp"
    tmp.write_text(page)
    os.replace(tmp, out_dir / "report.html")
