"""The headline table of a report, built from a :meth:`Results.summary` table."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

__all__ = ["HEADLINE_COLUMNS", "headline_table"]

#: Columns of a headline table, in order; ``published`` is empty where the paper gives no figure.
HEADLINE_COLUMNS = ("pipeline", "metric", "value", "ci_low", "ci_high", "chance", "majority", "published", "leaky",
                    "object_overlap")


def headline_table(summary: pd.DataFrame, *, metrics=None, published: Mapping[str, float] | None = None,
                   label: str = "") -> pd.DataFrame:
    """One row per pipeline and metric with its mean, CI, the chance and majority means and the published figure.

    ``summary`` is :meth:`Results.summary`'s table (``pipeline``, ``metric``, ``label``, ``mean``, optionally
    ``ci_low`` / ``ci_high``, ``leaky``, ``object_overlap``). The baselines' own rows are kept at the end, so their
    CIs are visible too. ``published`` maps ``pipeline/metric`` to the paper's figure, or ``pipeline`` for the
    headline metric (the table's first) only, so a published accuracy never sits beside our F1.
    """
    need = {"pipeline", "metric", "mean"}
    if not need <= set(summary.columns):
        raise ValueError(f"summary needs columns {sorted(need)}; it has {list(summary.columns)}")
    rows = summary
    if "label" in rows.columns:
        rows = rows[rows["label"].fillna("").astype(str) == label]
    if metrics is not None:
        rows = rows[rows["metric"].isin(list(metrics))]
    base = {(r.pipeline, r.metric): r.mean for r in rows.itertuples() if r.pipeline in ("chance", "majority")}
    published = dict(published or {})
    headline_metric = rows["metric"].iloc[0] if len(rows) else None
    out = []
    for r in rows.itertuples():
        get = r._asdict().get
        out.append({
            "pipeline": r.pipeline,
            "metric": r.metric,
            "value": float(r.mean),
            "ci_low": float(get("ci_low", np.nan)),
            "ci_high": float(get("ci_high", np.nan)),
            "chance": base.get(("chance", r.metric), np.nan),
            "majority": base.get(("majority", r.metric), np.nan),
            "published": published.get(f"{r.pipeline}/{r.metric}",
                                       published.get(r.pipeline, np.nan) if r.metric == headline_metric else np.nan)
            if r.pipeline not in ("chance", "majority") else np.nan,
            "leaky": bool(get("leaky", False)),
            "object_overlap": bool(get("object_overlap", False)),
        })
    table = pd.DataFrame(out, columns=list(HEADLINE_COLUMNS))
    order = table["pipeline"].isin(("chance", "majority")).astype(int)
    return table.assign(_o=order).sort_values("_o", kind="stable").drop(columns="_o").reset_index(drop=True)
