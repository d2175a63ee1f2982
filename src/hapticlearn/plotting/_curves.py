"""Score against a count: accuracy vs touches at test, learning curves vs training budget."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ._base import BASELINE_STYLE, new_axes

__all__ = ["plot_accuracy_vs_touches", "plot_curve", "plot_learning_curve"]


def plot_curve(
    x: Sequence[float],
    scores: Mapping[str, Sequence[float]],
    *,
    low: Mapping[str, Sequence[float]] | None = None,
    high: Mapping[str, Sequence[float]] | None = None,
    chance: float | Sequence[float] | None = None,
    majority: float | Sequence[float] | None = None,
    xlabel: str = "",
    ylabel: str = "score",
    ax=None,
    title: str | None = None,
):
    """One line per pipeline of ``scores[pipeline][i]`` at ``x[i]``, its interval shaded where ``low``/``high``
    give one, and the chance and majority baselines (a number, or one per ``x``) as dashed and dotted lines.
    Returns the Figure.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size == 0:
        raise ValueError("x must be a non-empty 1-D sequence")
    fig, ax = new_axes(ax, (6, 4))
    for name, ys in scores.items():
        ys = np.asarray(ys, dtype=float)
        if ys.shape != x.shape:
            raise ValueError(f"scores[{name!r}] has {ys.size} values for {x.size} x values")
        (line,) = ax.plot(x, ys, marker="o", label=str(name))
        if low is not None and high is not None and name in low and name in high:
            ax.fill_between(x, np.asarray(low[name], float), np.asarray(high[name], float), color=line.get_color(),
                            alpha=0.15, linewidth=0)
    for name, value in (("chance", chance), ("majority", majority)):
        if value is None:
            continue
        ys = np.broadcast_to(np.asarray(value, dtype=float), x.shape)
        ax.plot(x, ys, **BASELINE_STYLE[name], label=name)
    ax.set_xticks(x)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    values = np.concatenate([np.asarray(v, float) for v in scores.values()]) if scores else np.array([])
    if values.size and np.nanmin(values) >= 0 and np.nanmax(values) <= 1:
        ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, framealpha=0.9)
    if title:
        ax.set_title(title, fontsize=9)
    return fig


def plot_accuracy_vs_touches(touches: Sequence[int], scores: Mapping[str, Sequence[float]], **kwargs):
    """Accuracy against the number of touches fused at test time (:func:`plot_curve` with those labels)."""
    kwargs.setdefault("xlabel", "touches per object at test")
    kwargs.setdefault("ylabel", "accuracy")
    return plot_curve(touches, scores, **kwargs)


def plot_learning_curve(sizes: Sequence[int], scores: Mapping[str, Sequence[float]], **kwargs):
    """Score against the training budget (:func:`plot_curve` with those labels)."""
    kwargs.setdefault("xlabel", "training samples per object")
    kwargs.setdefault("ylabel", "accuracy")
    return plot_curve(sizes, scores, **kwargs)
