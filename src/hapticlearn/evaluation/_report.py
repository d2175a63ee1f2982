"""The figures and the ``report.html`` of a :class:`Results`, from :mod:`hapticlearn.plotting` and
:func:`hapticlearn.report.write_report`: what ``evaluate``, the reproductions and the benchmark all write."""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from ..utils import logger
from ._evaluation import BASELINES
from ._results import Results

__all__ = ["results_figures", "write_results_report"]


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "pipeline"


def _label_f1_table(results: Results, pipelines: list[str]) -> pd.DataFrame:
    """Per label: pooled test F1 of each pipeline (``f1:<pipeline>``), positive test trials, chance F1."""
    from ..plotting import label_f1

    labels = [str(c) for c in results.record["classes"]]
    per_label = {m["scope"] for m in results.manifest} != {""}
    columns, support, chance = {}, None, None
    for name in pipelines:
        if per_label:  # every label on its own splits: pool each label's folds
            parts = []
            for label in labels:
                yt, yp, _ = results.pooled_predictions(name, label)
                parts.append(label_f1(yt.reshape(-1, 1), yp.reshape(-1, 1), [label]))
            table = pd.concat(parts)
        else:
            yt, yp, _ = results.pooled_predictions(name, "")
            table = label_f1(yt, yp, labels)
        columns[f"f1:{name}"] = table["f1"]
        support, chance = table["support"], table["chance"]
    return pd.DataFrame({**columns, "support": support, "chance": chance})


def results_figures(results: Results, out_dir: str | os.PathLike, *, summary: pd.DataFrame | None = None,
                    published: Mapping[str, float] | None = None, prefix: str = "") -> list[str]:
    """Write the standard figures of ``results`` into ``out_dir``; returns their file names.

    ``scores.png`` (the headline metric per pipeline with its CI, chance and majority lines; the CI over test
    objects where ``summary`` has one; ``scores_<metric>.png`` for the other metrics), ``confusion.png`` for a
    single-label or graded task (a panel per pipeline, two per row, at most the 4 best: pooled test folds,
    normalised per true class, counts in the cells), ``per_label_f1.png`` for multilabel tasks, and
    ``touches.png`` (the headline metric against touches at test) where pipelines are named ``<name>/<touches>``
    for two or more touch counts. Without matplotlib: a warning and no figures.
    """
    try:
        from ..plotting import plot_confusion, plot_label_f1, plot_scores, save_figure
        from ..plotting._base import pyplot

        pyplot()
    except ImportError:  # pragma: no cover - matplotlib is the 'plot' extra
        logger.warning("matplotlib is not installed (pip install 'hapticlearn[plot]'): the report has no figures")
        return []
    out = Path(out_dir)
    record, frame = results.record, results.frame
    table = summary if summary is not None and "ci_low" in summary.columns else frame
    files = []
    for metric in dict.fromkeys(frame["metric"]):
        if not (table[(table["metric"] == metric)]["label"].fillna("") == "").any():
            continue
        first = metric == frame["metric"].iloc[0]  # published figures are for the headline metric
        name = f"{prefix}scores.png" if first else f"{prefix}scores_{_safe(metric)}.png"
        fig = plot_scores(table, metric=metric, published=published if first else None)
        files.append(save_figure(fig, out / name).name)
    pipelines = [p for p in dict.fromkeys(frame["pipeline"]) if p not in BASELINES]
    if record["kind"] in ("single", "graded") and pipelines:
        from ..plotting._confusion import confusion_size

        shown = _best(table, frame["metric"].iloc[0], pipelines, MAX_CONFUSIONS)
        width, height = confusion_size(record["classes"])
        cols = min(2, len(shown))
        rows = -(-len(shown) // cols)
        fig, axes = pyplot().subplots(rows, cols, figsize=(width * cols, height * rows), layout="constrained",
                                      squeeze=False)
        for ax in axes.ravel()[len(shown):]:
            ax.set_axis_off()
        if len(shown) < len(pipelines):
            fig.suptitle(f"the {len(shown)} best of {len(pipelines)} pipelines by {frame['metric'].iloc[0]}")
        for ax, name in zip(axes.ravel(), shown, strict=False):
            y_true, y_pred, _ = results.pooled_predictions(name, "")
            plot_confusion(y_true, y_pred, labels=record["classes"], ax=ax,
                           title=f"{name}: pooled test folds ({len(y_true)} trials, {record['task']['data']} data)")
        files.append(save_figure(fig, out / f"{prefix}confusion.png").name)
    touches = _touch_curves(table, frame["metric"].iloc[0], pipelines)
    if touches is not None:
        files.append(save_figure(touches, out / f"{prefix}touches.png").name)
    if record["kind"] == "multilabel" and pipelines:
        fig = plot_label_f1(_label_f1_table(results, pipelines),
                            title=f"{record['task']['name']}: F1 per label, pooled test folds")
        files.append(save_figure(fig, out / f"{prefix}per_label_f1.png").name)
    return files


#: At most this many confusion matrices side by side in ``confusion.png`` (the best pipelines by the headline).
MAX_CONFUSIONS = 4


def _best(table: pd.DataFrame, metric: str, pipelines: list[str], k: int) -> list[str]:
    """The ``k`` pipelines with the highest headline ``metric`` (all of them when there are at most ``k``)."""
    if len(pipelines) <= k:
        return pipelines
    from ..plotting import score_table

    means = score_table(table, metric=metric).set_index("pipeline")["mean"]
    def rank(p: str) -> float:
        m = float(means.get(p, float("nan")))
        return -m if m == m else float("inf")  # NaN last

    return sorted(pipelines, key=rank)[:k]


_TOUCHES = re.compile(r"^(.*)/(\d+)$")


def _touch_curves(table: pd.DataFrame, metric: str, pipelines: list[str]):
    """Accuracy against touches at test for pipelines named ``<name>/<touches>`` (two or more counts), or None."""
    from ..plotting import plot_accuracy_vs_touches, score_table

    groups: dict[str, dict[int, str]] = {}
    for name in pipelines:
        match = _TOUCHES.match(name)
        if match:
            groups.setdefault(match[1], {})[int(match[2])] = name
    groups = {k: v for k, v in groups.items() if len(v) >= 2}
    if not groups:
        return None
    scores = score_table(table, metric=metric).set_index("pipeline")
    counts = sorted({n for g in groups.values() for n in g})
    means, low, high = {}, {}, {}
    for prefix, by_count in groups.items():
        if sorted(by_count) != counts:
            continue  # a curve needs every touch count
        names = [by_count[n] for n in counts]
        means[prefix] = scores.loc[names, "mean"].tolist()
        low[prefix], high[prefix] = scores.loc[names, "ci_low"].tolist(), scores.loc[names, "ci_high"].tolist()
    if not means:
        return None
    base = {b: float(scores.loc[b, "mean"]) if b in scores.index else None for b in BASELINES}
    return plot_accuracy_vs_touches(counts, means, low=low, high=high, chance=base["chance"],
                                    majority=base["majority"], ylabel=metric,
                                    title=f"{metric} against touches at test ({scores['ci'].iloc[0]} shaded)")


def _fold_table(results: Results) -> pd.DataFrame:
    """Headline value per pipeline and fold, one column per metric (a table, not JSON strings)."""
    rows = results.frame[results.frame["label"].fillna("") == ""]
    wide = rows.pivot_table(index=["pipeline", "fold"], columns="metric", values="value", sort=False)
    sizes = rows.groupby(["pipeline", "fold"], sort=False)[["n_test_objects", "n_test_trials"]].first()
    return wide.join(sizes).reset_index()


def _manifest_table(results: Results) -> pd.DataFrame:
    rows = []
    for m in results.manifest:
        rows.append({"scope": m.get("scope", "") or "all", "fold": m["fold"], "train objects": len(m["train_objects"]),
                     "test objects": len(m["test_objects"]), "train trials": m["n_train"], "test trials": m["n_test"],
                     "straddling objects": len(m.get("straddling_objects", [])),
                     "test object ids": ", ".join(map(str, m["test_objects"][:12]))
                     + (" …" if len(m["test_objects"]) > 12 else "")})
    return pd.DataFrame(rows)


def write_results_report(
    results: Results,
    out_dir: str | os.PathLike,
    *,
    title: str | None = None,
    summary: pd.DataFrame | None = None,
    published: Mapping[str, float] | None = None,
    figures: Sequence | None = None,
    notes: Sequence[str] = (),
    n_boot: int = 1000,
    random_state: int = 0,
    extra_warnings: Sequence[str] = (),
    overwrite: bool = True,
):
    """``report.html`` of ``results`` in ``out_dir``: headline with CIs over objects and baselines, warnings, fold
    tables, figures (default: :func:`results_figures`). Returns the page's path.

    ``summary`` (``results.summary(...)``) is computed with ``n_boot`` resamples when not given (``n_boot=0``: no
    CI); ``published`` maps a pipeline (or ``pipeline/metric``) to the paper's figure.
    """
    from ..report import headline_table, write_report

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if summary is None:
        summary = results.summary(ci=n_boot > 0, n_boot=max(n_boot, 1), random_state=random_state)
    record, prot = results.record, results.record["protocol"]
    if figures is None:
        figures = results_figures(results, out, summary=summary, published=published)
    tables = {"Scores per fold": _fold_table(results), "Folds (split manifest)": _manifest_table(results)}
    per_label = summary[summary["label"].fillna("") != ""]
    if not per_label.empty:
        keep = [c for c in ("pipeline", "metric", "label", "mean", "std", "n_folds", "ci_low", "ci_high")
                if c in per_label.columns]
        tables = {"Per label": per_label[keep], **tables}
    has_ci = "ci_low" in summary.columns
    note = ("value: mean over folds; CI: 95 % bootstrap over test objects "
            f"({n_boot} resamples). " if has_ci else "value: mean over folds (no CI computed). ")
    note += ("chance guesses uniformly at random; majority predicts the most frequent training label; a pipeline "
             "below majority has learned nothing usable.")
    task = record["task"]
    meta = {"task": f"{task['name']} ({record['kind']})", "description": task.get("description", ""),
            "trials / objects": f"{record['n_trials']} / {record['n_objects']}",
            "folds": prot["n_folds"], "objects straddle train and test": prot["object_overlap"],
            "seed": record.get("seed", ""), "created": record.get("created", "")}
    return write_report(
        out, title=title or f"hapticlearn evaluation: {task['name']}",
        headline=headline_table(summary, published=published), headline_note=note,
        warnings=[*results.warnings, *extra_warnings], tables=tables, figures=figures,
        notes=[*notes, "Exact numbers: results.csv, summary.csv, results.json; folds and predictions: folds.json."],
        data=task.get("data"), protocol=prot["description"], meta=meta, overwrite=overwrite,
    )

