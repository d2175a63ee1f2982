"""The confusion matrix: normalised by true class, counts in the cells, readable labels, a colour bar."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._base import new_axes

__all__ = ["MAX_ANNOTATED", "confusion_size", "plot_confusion", "plot_confusion_matrix"]

#: Above this many classes the cells are too small to read: the matrix is drawn in colour only.
MAX_ANNOTATED = 25


def confusion_size(labels: Sequence) -> tuple[float, float]:
    """Figure size (inches) that keeps ``labels`` readable: it grows with their number and length, up to 13 in."""
    longest = max((len(str(c)) for c in labels), default=1)
    side = min(13.0, max(3.5, 0.55 * len(labels) + 0.07 * longest + 1.5))
    return side + 1.0, side


def plot_confusion_matrix(counts, labels: Sequence, *, ax=None, title: str | None = None, cmap: str = "Blues"):
    """Draw a ``(n_classes, n_classes)`` matrix of counts (rows true, columns predicted), normalised per true class.

    Each cell shows the fraction of its true class and, below, the count (up to :data:`MAX_ANNOTATED` classes;
    beyond, colour only, said in the title); the colour bar reads the fraction. Rows with no true trials are drawn
    empty (``—``), not as zeros. Returns the Figure.
    """
    counts = np.asarray(counts)
    labels = [str(c) for c in labels]
    if counts.ndim != 2 or counts.shape[0] != counts.shape[1] or counts.shape[0] != len(labels):
        raise ValueError(f"counts must be a square matrix with one row per label ({len(labels)}), got {counts.shape}")
    if (counts < 0).any():
        raise ValueError("counts must not be negative")
    n = len(labels)
    totals = counts.sum(axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(totals > 0, counts / totals, np.nan)
    fig, ax = new_axes(ax, confusion_size(labels))
    im = ax.imshow(np.ma.masked_invalid(frac), cmap=cmap, vmin=0, vmax=1)
    fontsize = 9 if n <= 8 else 7 if n <= 15 else 5 if n <= MAX_ANNOTATED else 4
    if n <= MAX_ANNOTATED:
        for (i, j), c in np.ndenumerate(counts):
            if np.isnan(frac[i, j]):
                text, colour = "—", "0.5"
            else:
                text, colour = f"{frac[i, j]:.2f}\n{int(c)}", "white" if frac[i, j] > 0.5 else "black"
            ax.text(j, i, text, ha="center", va="center", color=colour, fontsize=fontsize)
    ax.set_xticks(range(n), labels, rotation=45, ha="right", rotation_mode="anchor", fontsize=fontsize + 1)
    ax.set_yticks(range(n), labels, fontsize=fontsize + 1)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    bar = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    bar.set_label("fraction of the true class (row)")
    total = int(counts.sum())
    if title is None:
        title = f"confusion matrix ({total} test trials)"
    if n > MAX_ANNOTATED:
        title += f"\n(more than {MAX_ANNOTATED} classes: colour only, counts in the JSON)"
    ax.set_title(title, fontsize=9)
    return fig


def plot_confusion(y_true, y_pred, *, labels: Sequence | None = None, ax=None, title: str | None = None,
                   cmap: str = "Blues"):
    """Confusion matrix of true and predicted labels (``labels``: their order; default the sorted union).

    A prediction outside ``labels`` is refused rather than dropped. Returns the Figure.
    """
    y_true = np.asarray(y_true).astype(str)
    y_pred = np.asarray(y_pred).astype(str)
    if y_true.shape != y_pred.shape or y_true.ndim != 1:
        raise ValueError(f"y_true and y_pred must be 1-D of the same length, got {y_true.shape} and {y_pred.shape}")
    names = [str(c) for c in labels] if labels is not None else sorted(set(y_true) | set(y_pred))
    index = {c: k for k, c in enumerate(names)}
    unknown = sorted(str(c) for c in (set(y_true) | set(y_pred)) - set(index))
    if unknown:
        raise ValueError(f"labels {unknown} occur in y_true or y_pred but not in labels={names}")
    counts = np.zeros((len(names), len(names)), dtype=int)
    np.add.at(counts, ([index[c] for c in y_true], [index[c] for c in y_pred]), 1)
    return plot_confusion_matrix(counts, names, ax=ax, title=title, cmap=cmap)
