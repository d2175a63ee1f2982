"""Per-label F1 bars with their support and the F1 a chance guesser would get."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from ._base import BASELINE_STYLE, new_axes

__all__ = ["label_f1", "plot_label_f1"]


def label_f1(y_true, y_pred, labels: Sequence) -> pd.DataFrame:
    """Per label of 0/1 matrices ``(n_trials, n_labels)``: ``f1``, ``support`` (true positives + false negatives)
    and ``chance`` (the expected F1 of guessing each label uniformly at random: ``p / (p + 0.5)`` for a positive
    rate ``p``). One row per label, indexed by label.
    """
    t, p = np.asarray(y_true).astype(bool), np.asarray(y_pred).astype(bool)
    if t.shape != p.shape or t.ndim != 2 or t.shape[1] != len(labels):
        raise ValueError(f"y_true and y_pred must be (n_trials, {len(labels)}) 0/1 matrices, got {t.shape}, {p.shape}")
    tp, support, predicted = (t & p).sum(0), t.sum(0), p.sum(0)
    denom = support + predicted
    f1 = np.where(denom > 0, 2 * tp / np.maximum(denom, 1), 0.0)
    rate = support / max(len(t), 1)
    chance = np.where(rate > 0, rate / (rate + 0.5), 0.0)
    return pd.DataFrame({"f1": f1, "support": support, "chance": chance}, index=pd.Index([str(c) for c in labels],
                                                                                       name="label"))


def plot_label_f1(table: pd.DataFrame, *, ax=None, title: str | None = None, sort: bool = False):
    """Horizontal F1 bar per label, its support written beside it, the chance F1 of each label as a tick.

    ``table`` is indexed by label with columns ``f1`` and ``support`` and optionally ``chance`` (as
    :func:`label_f1` returns); several pipelines: a column ``f1`` per pipeline named ``f1:<pipeline>``. Returns
    the Figure.
    """
    if not isinstance(table, pd.DataFrame) or "support" not in table.columns:
        raise ValueError("table must be a DataFrame indexed by label with columns 'f1' (or 'f1:<pipeline>') and "
                         "'support'")
    f1_cols = [c for c in table.columns if c == "f1" or str(c).startswith("f1:")]
    if not f1_cols:
        raise ValueError(f"table has no 'f1' column; it has {list(table.columns)}")
    if sort:
        table = table.sort_values(f1_cols[0], ascending=False)
    labels = [str(i) for i in table.index]
    n, k = len(labels), len(f1_cols)
    longest = max((len(c) for c in labels), default=1)
    fig, ax = new_axes(ax, (5.5 + 0.07 * longest, 1.2 + 0.28 * n * max(1, k * 0.7)))
    y = np.arange(n)[::-1].astype(float)
    height = 0.8 / k
    for i, col in enumerate(f1_cols):
        offset = (i - (k - 1) / 2) * height
        name = "F1" if col == "f1" else str(col)[3:]
        ax.barh(y - offset, table[col].to_numpy(float), height=height * 0.95, label=name)
    if "chance" in table.columns:
        style = BASELINE_STYLE["chance"]
        for yi, c in zip(y, table["chance"].to_numpy(float), strict=True):
            ax.plot([c, c], [yi - 0.42, yi + 0.42], color=style["color"], linestyle=style["linestyle"],
                    linewidth=style["linewidth"])
        ax.plot([], [], **style, label="chance F1 (uniform guess)")
    for yi, s in zip(y, table["support"].to_numpy(), strict=True):
        ax.annotate(f"n={int(s)}", (1.0, yi), xytext=(4, 0), textcoords="offset points", va="center", fontsize=7,
                    annotation_clip=False)
    ax.set_yticks(y, labels, fontsize=8 if n <= 25 else 6)
    ax.set_xlim(0, 1)
    ax.set_ylim(-0.7, n - 0.3)
    ax.set_xlabel("F1 of the positive class (support: positive test trials)")
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
    ax.set_title(title if title is not None else "F1 per label", fontsize=9)
    return fig
