"""Shared helpers of the plotting functions: a headless pyplot, new axes, atomic saving."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

__all__ = ["pyplot", "new_axes", "save_figure", "BASELINE_STYLE"]

#: How the baselines are drawn everywhere: chance dashed, majority dotted, both grey-black.
BASELINE_STYLE: dict[str, dict[str, Any]] = {
    "chance": {"color": "0.25", "linestyle": "--", "linewidth": 1.2},
    "majority": {"color": "tab:red", "linestyle": ":", "linewidth": 1.5},
}


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend unless a backend was already chosen."""
    try:
        import matplotlib
    except ImportError:  # pragma: no cover - matplotlib is the 'plot' extra
        raise ImportError("plotting needs matplotlib: pip install 'hapticlearn[plot]'") from None
    if "matplotlib.pyplot" not in __import__("sys").modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def new_axes(ax, figsize: tuple[float, float]):
    """``(fig, ax)``: the given axes and their figure, or a new figure of ``figsize`` inches."""
    if ax is not None:
        return ax.figure, ax
    plt = pyplot()
    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    return fig, ax


def save_figure(fig, path: str | os.PathLike, *, dpi: int = 100, overwrite: bool = True) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix) atomically, close it and return the path.

    Labels are never clipped: figures drawn here use constrained layout; any other is saved with a tight box.
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{path.suffix}")
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    constrained = isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine)
    fig.savefig(tmp, dpi=dpi, bbox_inches=None if constrained else "tight")
    os.replace(tmp, path)
    pyplot().close(fig)
    return path
