"""Score with a confidence interval per pipeline, beside the chance and majority baselines."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from ._base import BASELINE_STYLE, new_axes

__all__ = ["plot_scores", "score_table"]

BASELINES = ("chance", "majority")


def score_table(
    frame: pd.DataFrame, *, metric: str | None = None, label: str = "", level: float = 0.95
) -> pd.DataFrame:
    """One row per pipeline: ``mean``, ``ci_low``, ``ci_high``, ``n_folds`` and ``ci`` (what the interval is over).

    ``frame`` is either a :attr:`Results.frame`-like tidy table (columns ``pipeline``, ``metric``, ``label``,
    ``value``, one row per fold): the interval is then a Student-t interval over folds; or a
    :meth:`Results.summary`-like table (``mean``, ``ci_low``, ``ci_high``): its bootstrap interval over test objects
    is kept. ``metric`` defaults to the first metric of the table (the headline); ``label`` ``""`` is the value
    over all labels.
    """
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"expected a DataFrame like Results.frame, got {type(frame).__name__}")
    missing = {"pipeline", "metric"} - set(frame.columns)
    if missing or not ({"value"} <= set(frame.columns) or {"mean"} <= set(frame.columns)):
        raise ValueError(f"the table needs columns pipeline, metric and value (or mean); it has {list(frame.columns)}")
    if frame.empty:
        raise ValueError("the table is empty: nothing to plot")
    metrics = list(dict.fromkeys(frame["metric"]))
    metric = metrics[0] if metric is None else metric
    if metric not in metrics:
        raise ValueError(f"metric {metric!r} is not in the table; it has {metrics}")
    rows = frame[frame["metric"] == metric]
    if "label" in rows.columns:
        rows = rows[rows["label"].fillna("").astype(str) == label]
        if rows.empty:
            raise ValueError(f"metric {metric!r} has no rows for label {label!r}")
    if "task" in rows.columns and rows["task"].nunique() > 1:
        raise ValueError(f"the table holds several tasks {sorted(rows['task'].unique())}: plot one task at a time")
    out = []
    for pipeline, group in rows.groupby("pipeline", sort=False):
        if "mean" in group.columns and "value" not in group.columns:
            r = group.iloc[0]
            low, high = r.get("ci_low", np.nan), r.get("ci_high", np.nan)
            out.append({"pipeline": pipeline, "mean": float(r["mean"]), "ci_low": float(low), "ci_high": float(high),
                        "n_folds": r.get("n_folds", np.nan), "ci": f"{level:.0%} bootstrap CI over test objects"})
            continue
        values = group["value"].astype(float).to_numpy()
        finite = values[np.isfinite(values)]
        mean = float(finite.mean()) if finite.size else np.nan
        low = high = np.nan
        if finite.size > 1:
            from scipy import stats

            half = stats.t.ppf(0.5 + level / 2, finite.size - 1) * finite.std(ddof=1) / np.sqrt(finite.size)
            low, high = mean - half, mean + half
        out.append({"pipeline": pipeline, "mean": mean, "ci_low": low, "ci_high": high, "n_folds": finite.size,
                    "ci": f"{level:.0%} t-interval over folds"})
    table = pd.DataFrame(out)
    table.attrs["metric"] = metric
    return table


def plot_scores(
    frame: pd.DataFrame,
    *,
    metric: str | None = None,
    label: str = "",
    ax=None,
    title: str | None = None,
    published: Mapping[str, float] | None = None,
    level: float = 0.95,
):
    """Score and CI of every pipeline as a point with an error bar; chance and majority as vertical lines.

    Parameters
    ----------
    frame : DataFrame
        A :attr:`Results.frame`-like tidy table (CI: t-interval over folds) or a :meth:`Results.summary`-like table
        with ``mean``, ``ci_low``, ``ci_high`` (its CI over test objects is kept); see :func:`score_table`. Rows of
        pipelines ``chance`` and ``majority`` become the baseline lines.
    metric : str, optional
        The metric to show (default: the table's first, the headline).
    label : str, default=""
        The label to show (``""``: the value over all labels).
    ax : matplotlib Axes, optional
        Where to draw; default a new figure sized to the number of pipelines.
    title : str, optional
        Default: the task, whether its data are real or simulated, and the metric.
    published : mapping of pipeline to float, optional
        A published figure per pipeline, drawn as a diamond beside ours.
    level : float, default=0.95
        Confidence level of intervals computed over folds.

    Returns
    -------
    Figure
    """
    table = score_table(frame, metric=metric, label=label, level=level)
    metric = table.attrs["metric"]
    baselines = table[table["pipeline"].isin(BASELINES)].set_index("pipeline")["mean"]
    pipes = table[~table["pipeline"].isin(BASELINES)].reset_index(drop=True)
    if pipes.empty:  # only baselines: show them as points too
        pipes = table.reset_index(drop=True)
    longest = max(len(str(p)) for p in pipes["pipeline"])
    fig, ax = new_axes(ax, (6.5 + 0.06 * longest, 1.6 + 0.45 * len(pipes)))
    y = np.arange(len(pipes))[::-1]
    err = np.vstack([pipes["mean"] - pipes["ci_low"], pipes["ci_high"] - pipes["mean"]])
    err = np.where(np.isfinite(err), err, 0.0)
    ax.errorbar(pipes["mean"], y, xerr=err, fmt="o", color="tab:blue", ecolor="tab:blue", capsize=4,
                label=f"mean, {pipes['ci'].iloc[0]}")
    for yi, m in zip(y, pipes["mean"], strict=True):
        if np.isfinite(m):
            ax.annotate(f"{m:.3f}", (m, yi), xytext=(0, 7), textcoords="offset points", ha="center", fontsize=8)
    for name, value in baselines.items():
        if np.isfinite(value):
            ax.axvline(value, **BASELINE_STYLE[name], label=f"{name} {value:.3f}")
    if published:
        known = {p: yi for p, yi in zip(pipes["pipeline"], y, strict=True)}
        unknown = sorted(set(published) - set(known))
        if unknown:
            raise ValueError(f"published figures for pipelines not in the table: {unknown}")
        ax.scatter([published[p] for p in published], [known[p] for p in published], marker="D", color="tab:orange",
                   zorder=3, label="published")
    ax.set_yticks(y, [str(p) for p in pipes["pipeline"]])
    ax.set_ylim(-0.7, len(pipes) - 0.3)
    values = np.concatenate([pipes[["mean", "ci_low", "ci_high"]].to_numpy().ravel(), baselines.to_numpy()])
    values = values[np.isfinite(values)]
    if values.size and values.min() >= 0 and values.max() <= 1:
        ax.set_xlim(0, 1.02)
    ax.set_xlabel(metric)
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.9)
    if title is None:
        title = metric
        if "task" in frame.columns and frame["task"].nunique() == 1:
            data = f" ({frame['data'].iloc[0]} data)" if "data" in frame.columns else ""
            title = f"{frame['task'].iloc[0]}{data}: {metric}"
    ax.set_title(title, fontsize=9)
    return fig
