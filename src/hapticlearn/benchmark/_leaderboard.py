"""The leaderboard: one row per task and pipeline, beside its chance and majority baselines; CSV, Markdown, HTML.

The score is the task's headline metric, mean over folds, with a 95 % bootstrap CI over test objects (for
per-label protocols such as Penn's splits: the mean over labels, CI over labels, and paper 004's F1 by object with
its CI over objects beside it). Every row says real or simulated data, the protocol, ``object_overlap`` (objects on
both sides of some fold, by the protocol's design) and ``leaky`` (the method saw test labels by design).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from ..model_selection import bootstrap_ci

__all__ = ["LEADERBOARD_COLUMNS", "leaderboard", "to_markdown", "write_leaderboard"]

LEADERBOARD_COLUMNS = (
    "task", "data", "protocol", "metric", "pipeline", "family", "score", "ci_low", "ci_high", "chance", "majority",
    "f1_by_object", "f1_by_object_ci_low", "f1_by_object_ci_high", "object_overlap", "leaky", "n_folds",
    "n_objects", "cpu_s", "wall_s",
)


def _label_ci(values: np.ndarray, random_state=0) -> tuple[float, float]:
    """95 % CI of a mean over labels, the labels resampled (bootstrap_ci with one 'object' per label)."""
    res = bootstrap_ci(lambda t, p: float(np.mean(t)), values, values, np.arange(len(values)),
                       random_state=random_state)
    return res["low"], res["high"]


def leaderboard(bench) -> pd.DataFrame:
    """Leaderboard of a :class:`BenchmarkResults`, best honest score first within each task."""
    from ._spec import get_benchmark_task

    rows = []
    for task_name, by_pipe in bench.results.items():
        task = get_benchmark_task(task_name)
        metric = task.metric
        summaries = bench.summaries.get(task_name) or {n: r.summary() for n, r in by_pipe.items()}
        base = summaries["baselines"].query("metric == @metric and label == ''").set_index("pipeline")["mean"]
        per_label = {m["scope"] for m in by_pipe["baselines"].manifest} != {""}
        by_object = {}
        if per_label:
            for res in by_pipe.values():
                by_object.update(res.f1_by_object().set_index("pipeline").to_dict(orient="index"))
        for name, res in by_pipe.items():
            if name == "baselines":
                continue
            s = summaries[name]
            head = s.query("metric == @metric and label == '' and pipeline == @name").iloc[0]
            lo, hi = head["ci_low"], head["ci_high"]
            if per_label:
                values = s.query("metric == @metric and label != '' and pipeline == @name")["mean"].to_numpy()
                lo, hi = _label_ci(values)
            row = {
                "task": task_name, "data": res.record["task"]["data"], "protocol": task.protocol, "metric": metric,
                "pipeline": name, "family": task.pipelines[name].family, "score": head["mean"], "ci_low": lo,
                "ci_high": hi, "chance": base.get("chance", np.nan), "majority": base.get("majority", np.nan),
                "object_overlap": bool(res.frame["object_overlap"].any()), "leaky": bool(res.frame["leaky"].any()),
                "n_folds": len(res.manifest), "n_objects": int(res.record["n_objects"]),
                "cpu_s": bench.timings[task_name][name]["cpu_s"], "wall_s": bench.timings[task_name][name]["wall_s"],
            }
            if name in by_object:
                row.update(f1_by_object=by_object[name]["value"], f1_by_object_ci_low=by_object[name]["ci_low"],
                           f1_by_object_ci_high=by_object[name]["ci_high"])
            rows.append(row)
    frame = pd.DataFrame(rows).reindex(columns=list(LEADERBOARD_COLUMNS))
    if frame.empty:
        return frame
    order = frame.assign(_honest=~frame["leaky"]).sort_values(["_honest", "score"], ascending=[False, False])
    order["_task"] = pd.Categorical(order["task"], categories=list(dict.fromkeys(frame["task"])), ordered=True)
    return order.sort_values("_task", kind="stable").drop(columns=["_honest", "_task"]).reset_index(drop=True)


def _fmt(value, digits: int = 3) -> str:
    return "" if value is None or (isinstance(value, float) and np.isnan(value)) else f"{value:.{digits}f}"


def to_markdown(board: pd.DataFrame) -> str:
    """The leaderboard as Markdown, one table per task with its protocol, chance and majority in the heading."""
    parts = []
    for task, rows in board.groupby("task", sort=False):
        first = rows.iloc[0]
        parts.append(f"### {task} ({first['data']} data)\n\nProtocol: {first['protocol']}. Metric: {first['metric']}; "
                     f"chance {_fmt(first['chance'])}, majority {_fmt(first['majority'])}.\n")
        by_obj = rows["f1_by_object"].notna().any()
        head = "| pipeline | family | score | 95 % CI | " + ("F1 by object [CI] | " if by_obj else "")
        head += "flags | folds | CPU s | wall s |"
        parts.append(head)
        parts.append("|" + "---|" * (head.count(" | ") + 1))
        for r in rows.itertuples():
            flags = ", ".join(f for f, on in (("leaky", r.leaky), ("object_overlap", r.object_overlap)) if on)
            cells = [f"`{r.pipeline}`", r.family, _fmt(r.score), f"[{_fmt(r.ci_low)}, {_fmt(r.ci_high)}]"]
            if by_obj:
                cells.append(f"{_fmt(r.f1_by_object)} [{_fmt(r.f1_by_object_ci_low)}, {_fmt(r.f1_by_object_ci_high)}]")
            cells += [flags, str(r.n_folds), _fmt(r.cpu_s, 0), _fmt(r.wall_s, 0)]
            parts.append("| " + " | ".join(cells) + " |")
        parts.append("")
    return "\n".join(parts)


def _plot_task(rows: pd.DataFrame, path: Path) -> Path:
    """Score with CI per pipeline, chance and majority as lines (:func:`hapticlearn.plotting.plot_scores`)."""
    import matplotlib.pyplot as plt

    from ..plotting import plot_scores

    first = rows.iloc[0]
    table = rows.rename(columns={"score": "mean"}).assign(label="")
    # the score is a mean over folds, the CI a bootstrap of the pooled predictions: where the two estimates differ
    # (one object per fold) the drawn interval is widened to reach the score; the tables keep the CI as computed
    table["ci_low"] = np.fmin(table["ci_low"], table["mean"])
    table["ci_high"] = np.fmax(table["ci_high"], table["mean"])
    table["pipeline"] = [p + (" (leaky)" if leak else "") for p, leak in zip(table["pipeline"], table["leaky"])]
    base = pd.DataFrame({"pipeline": ["chance", "majority"], "metric": first["metric"], "label": "",
                         "mean": [first["chance"], first["majority"]], "ci_low": np.nan, "ci_high": np.nan})
    table = pd.concat([table[["pipeline", "metric", "label", "mean", "ci_low", "ci_high"]], base], ignore_index=True)
    fig = plot_scores(table, metric=first["metric"],
                      title=f"{first['task']} ({first['data']} data): {first['metric']}")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def write_leaderboard(bench, out: str | os.PathLike) -> pd.DataFrame:
    """Write ``leaderboard.csv``, ``leaderboard.md``, ``figures/<task>.png`` and ``index.html`` under ``out``."""
    from ._runner import _write_csv, slug

    out = Path(out)
    board = leaderboard(bench)
    _write_csv(board, out / "leaderboard.csv")
    md = to_markdown(board) if not board.empty else "No task ran.\n"
    skipped = bench.record.get("skipped", {})
    if skipped:
        md += "\nSkipped:\n\n" + "\n".join(f"- {t}: {why}" for t, why in skipped.items()) + "\n"
    tmp = out / ".leaderboard.md.tmp"
    tmp.write_text(md)
    os.replace(tmp, out / "leaderboard.md")
    figures = []
    if not board.empty:
        (out / "figures").mkdir(exist_ok=True)
        for task, rows in board.groupby("task", sort=False):
            figures.append(_plot_task(rows, out / "figures" / f"{slug(task)}.png"))
    _write_html(board, md, figures, bench.record, out)
    return board


def _write_html(board: pd.DataFrame, md: str, figures: list[Path], record: dict, out: Path) -> Path:
    """``index.html`` (:func:`hapticlearn.report.write_report`): the leaderboard, one table and one plot per task."""
    from ..report import write_report

    total = record.get("total", {})
    warnings = [f"skipped {t}: {why}" for t, why in record.get("skipped", {}).items()]
    if not board.empty and board["leaky"].any():
        warnings.append("rows marked leaky saw test labels by design; they are shown, never ranked with honest rows")
    kinds = sorted(set(board["data"])) if not board.empty else []
    headline = board.rename(columns={"score": "value"})[
        ["task", "pipeline", "metric", "value", "ci_low", "ci_high", "chance", "majority", "leaky", "object_overlap"]
    ] if not board.empty else pd.DataFrame(columns=["task", "pipeline"])
    tables = [(f"{task} — {rows['protocol'].iloc[0]}", rows.drop(columns=["task", "protocol"]))
              for task, rows in board.groupby("task", sort=False)]
    return write_report(
        out, title="hapticlearn benchmark", headline=headline, warnings=warnings, tables=tables,
        figures=[(f.stem, f.resolve()) for f in figures], data=kinds[0] if len(kinds) == 1 else None,
        protocol="each task's honest protocol (objects held out wherever the corpus allows; see each table)",
        meta={"seed": record.get("seed"), "wall_s": round(total.get("wall_s", float("nan")), 1),
              "cpu_s": round(total.get("cpu_s", float("nan")), 1), "fast": record.get("config", {}).get("fast")},
        headline_note="score: mean over folds; CI: 95 % bootstrap over test objects (per-label protocols: over labels)",
        notes=["cpu_s is time.process_time of the benchmark process, wall_s elapsed time."],
        filename="index.html", overwrite=True)
