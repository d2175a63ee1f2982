"""A recording as people look at it (MNE's ``raw.plot()`` habit): one panel row per EP, each modality on its own
time axis and rate, electrode arrays as a heat map over time, the EP's start and end and the baseline marked."""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

from ._base import pyplot

__all__ = ["plot_trial", "is_electrode", "envelope"]

_ELECTRODE = re.compile(r"^E\d+$")
_BASELINE_COLOUR = "tab:orange"


def is_electrode(ch_names: Sequence[str]) -> np.ndarray:
    """Mask of the channels drawn as a heat map: impedance electrodes ``E1``, ``E2``… (two or more of them)."""
    mask = np.array([bool(_ELECTRODE.match(c)) for c in ch_names], dtype=bool)
    return mask if mask.sum() >= 2 else np.zeros(len(ch_names), dtype=bool)


def envelope(x: np.ndarray, sfreq: float, max_points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(times, low, high)`` of a 1-D signal: the samples themselves when short, else min and max per bin.

    A min/max envelope keeps every peak of a 2200 Hz vibration visible where plain decimation would hide them.
    """
    n = x.size
    if n <= max_points:
        t = np.arange(n) / sfreq
        return t, x, x
    bins = max_points // 2
    edges = np.linspace(0, n, bins + 1).astype(int)
    low = np.minimum.reduceat(x, edges[:-1])
    high = np.maximum.reduceat(x, edges[:-1])
    t = (edges[:-1] + np.diff(edges) / 2) / sfreq
    return t, low, high


def _baseline_mean(data: np.ndarray, sfreq: float, baseline: tuple[float, float] | None) -> np.ndarray | None:
    """Mean of each channel over the baseline window (seconds from the EP's start), or None if it holds no sample."""
    if baseline is None:
        return None
    start, stop = (max(0, int(round(b * sfreq))) for b in baseline)
    stop = min(stop, data.shape[1])
    if stop <= start:
        return None
    return data[:, start:stop].mean(axis=1, keepdims=True)


def _mark(ax, duration: float, baseline: tuple[float, float] | None) -> None:
    """The EP's start and end (solid lines) and the baseline window (shaded) on a time axis."""
    for t in (0.0, duration):
        ax.axvline(t, color="black", linewidth=0.8)
    if baseline is not None:
        ax.axvspan(baseline[0], min(baseline[1], duration), color=_BASELINE_COLOUR, alpha=0.18, linewidth=0)
    pad = 0.02 * duration
    ax.set_xlim(-pad, duration + pad)


def _lines(ax, signal, data: np.ndarray, keep: np.ndarray, base, baseline, max_points: int) -> None:
    names = [c for c, k in zip(signal.ch_names, keep, strict=True) if k]
    for row, name in zip(data[keep], names, strict=True):
        t, low, high = envelope(row, signal.sfreq, max_points)
        if low is high:
            ax.plot(t, low, linewidth=0.8, label=name)
        else:
            ax.fill_between(t, low, high, linewidth=0.4, alpha=0.8, label=f"{name} (min-max)")
    _mark(ax, signal.duration, baseline)
    units = sorted({u for u, k in zip(signal.units, keep, strict=True) if k and u})
    unit = ", ".join(units) if units else "value"
    ax.set_ylabel(f"{unit}\n− baseline" if base is not None else unit, fontsize=7)
    if len(names) <= 4:
        ax.legend(fontsize=6, loc="upper right", framealpha=0.7)
    else:
        ax.text(0.99, 0.95, f"{len(names)} channels", transform=ax.transAxes, ha="right", va="top", fontsize=6)
    ax.tick_params(labelsize=6)


def _heat(fig, ax, signal, data: np.ndarray, keep: np.ndarray, baseline, max_points: int) -> None:
    block = data[keep]
    step = max(1, block.shape[1] // max_points)
    block = block[:, ::step]
    limit = float(np.nanmax(np.abs(block))) or 1.0
    names = [c for c, k in zip(signal.ch_names, keep, strict=True) if k]
    im = ax.imshow(block, aspect="auto", cmap="RdBu_r", vmin=-limit, vmax=limit, interpolation="nearest",
                   extent=(0, signal.duration, len(names) - 0.5, -0.5))
    ax.set_yticks([0, len(names) - 1], [names[0], names[-1]])
    _mark(ax, signal.duration, baseline)
    ax.tick_params(labelsize=6)
    cax = ax.inset_axes((1.01, 0.0, 0.025, 1.0))
    bar = fig.colorbar(im, cax=cax)
    bar.ax.tick_params(labelsize=5)
    bar.set_label("− baseline", fontsize=6)


def plot_trial(
    trial,
    *,
    eps: Sequence[str] | None = None,
    modalities: Sequence[str] | None = None,
    baseline: tuple[float, float] | None = (0.0, 0.1),
    images: bool = True,
    max_points: int = 3000,
    title: str | None = None,
):
    """Draw one trial: a panel row per EP, a column per modality, the images in a last row.

    Parameters
    ----------
    trial : Trial
        The recording.
    eps, modalities : sequence of str, optional
        Which EPs (rows) and modalities (columns) to draw; default all, in recording order. Unknown names are an
        error naming what the trial has.
    baseline : (start, stop) in seconds from each EP's start, or None
        Shaded on every time axis; each channel is drawn minus its mean over this window (the pre-contact level),
        so channels of very different offsets share an axis. ``None``: raw values, nothing shaded.
    images : bool, default=True
        Show the trial's images (tactile images, camera frames) in a last row.
    max_points : int, default=3000
        Longer signals are drawn as a min-max envelope of this many points (a 2200 Hz PAC keeps its peaks).
    title : str, optional
        Default: the trial and object ids.

    Returns
    -------
    Figure
        Every time axis starts at the EP's start; solid lines mark the EP's start and end.
    """
    plt = pyplot()
    rows = list(trial.eps if eps is None else eps)
    unknown = [e for e in rows if e not in trial.eps]
    if unknown:
        raise ValueError(f"trial {trial.trial_id!r} has no EP(s) {unknown}; it has {trial.eps}")
    cols = list(trial.modalities() if modalities is None else modalities)
    unknown = [m for m in cols if m not in trial.modalities()]
    if unknown:
        raise ValueError(f"trial {trial.trial_id!r} has no modality {unknown}; it has {trial.modalities()}")
    if baseline is not None and (len(baseline) != 2 or not baseline[0] < baseline[1]):
        raise ValueError(f"baseline must be (start, stop) seconds with start < stop, or None; got {baseline!r}")
    pictures = list(trial.images) if images else []
    if not rows and not pictures:
        raise ValueError(f"trial {trial.trial_id!r} has nothing to plot: no EPs selected and no images")
    n_cols = max(len(cols), 1)
    height = 2.7 * len(rows) + 2.4 * bool(pictures) + 0.9
    fig = plt.figure(figsize=(max(6.0, 3.4 * n_cols), height))
    # plain GridSpec (constrained layout costs seconds per axis on 20+ axes): two sub-rows per EP, a gap row
    # between EPs for the EP's heading, one row for the images
    ratios = [r for _ in rows for r in (1.0, 1.0, 0.55)] + ([2.0] if pictures else [])
    grid = fig.add_gridspec(len(ratios), n_cols, height_ratios=ratios, hspace=0.45, wspace=0.42,
                            left=0.06, right=0.97, top=1 - 0.9 / height, bottom=0.35 / height)
    for i, ep in enumerate(rows):
        mods = trial.signals[ep]
        duration = max((s.duration for s in mods.values()), default=0.0)
        r = 3 * i
        for j, mod in enumerate(cols):
            if mod not in mods:
                ax = fig.add_subplot(grid[r:r + 2, j])
                ax.text(0.5, 0.5, f"no {mod} in {ep}", ha="center", va="center", fontsize=7, color="0.5")
                ax.set_axis_off()
                continue
            signal = mods[mod]
            data = signal.data
            base = _baseline_mean(data, signal.sfreq, baseline)
            shown = data - base if base is not None else data
            heat = is_electrode(signal.ch_names)
            head = f"{mod} · {signal.sfreq:g} Hz · {signal.n_channels} ch"
            if heat.any() and (~heat).any():
                top, ax = fig.add_subplot(grid[r, j]), fig.add_subplot(grid[r + 1, j])
                _lines(top, signal, shown, ~heat, base, baseline, max_points)
                _heat(fig, ax, signal, shown, heat, baseline, max_points)
                top.sharex(ax)
                top.tick_params(labelbottom=False)
                top.set_title(head, fontsize=8)
            else:
                ax = fig.add_subplot(grid[r:r + 2, j])
                if heat.any():
                    _heat(fig, ax, signal, shown, heat, baseline, max_points)
                else:
                    _lines(ax, signal, shown, np.ones(signal.n_channels, dtype=bool), base, baseline, max_points)
                ax.set_title(head, fontsize=8)
            ax.set_xlabel("time in EP (s)", fontsize=7, labelpad=1)
        y_top = grid[r, 0].get_position(fig).y1
        fig.text(0.005, y_top + 0.32 / height, f"EP {ep}  ({duration:.2f} s)", fontsize=9, fontweight="bold",
                 va="bottom")
    if pictures:
        for j, name in enumerate(pictures[:n_cols]):
            ax = fig.add_subplot(grid[-1, j])
            img = np.asarray(trial.image(name))
            ax.imshow(img, cmap="gray" if img.ndim == 2 else None)
            ax.set_title(f"image {name} ({img.shape[1]}×{img.shape[0]})", fontsize=8)
            ax.set_axis_off()
        if len(pictures) > n_cols:
            fig.text(0.99, 0.005, f"{len(pictures) - n_cols} more images not shown: pass images=False or select "
                     "them with trial.image()", ha="right", fontsize=7, color="tab:red")
    if title is None:
        title = f"trial {trial.trial_id} · object {trial.object_id}"
    shaded = baseline is not None and bool(rows)
    fig.suptitle(title + (f"   (shaded: baseline {baseline[0]:g}–{baseline[1]:g} s)" if shaded else ""),
                 fontsize=10, y=1 - 0.1 / height, va="top")
    return fig
