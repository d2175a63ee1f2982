"""`make_viewer`: one self-contained, offline HTML page to browse a corpus trial by trial and zoom its signals.

The page embeds plotly.js and every selected trial's signals, downsampled for the browser (a min-max envelope
keeps the peaks of a 2200 Hz vibration); choose a trial and an EP, then drag to zoom (all panels of an EP share
the time axis). Electrode arrays are heat maps over time; images are shown below the signals.
"""

from __future__ import annotations

import base64
import io
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..utils import logger, progress
from ._trial import _baseline_mean, envelope, is_electrode

__all__ = ["make_viewer", "trial_payload"]


def _round(x: np.ndarray, digits: int = 4) -> list[float]:
    """Values rounded to ``digits`` significant digits of the array's range (keeps the page small)."""
    x = np.asarray(x, dtype=float)
    span = float(np.nanmax(np.abs(x))) if x.size else 0.0
    decimals = max(0, digits - 1 - int(np.floor(np.log10(span)))) if span > 0 else 0
    rounded = np.round(x, decimals)
    return rounded.astype(np.int64).tolist() if decimals == 0 and np.isfinite(x).all() else rounded.tolist()


def _image_uri(img: np.ndarray, max_side: int = 320) -> str:
    """A PNG data URI of ``img`` (downsampled to at most ``max_side`` pixels a side)."""
    from matplotlib.image import imsave

    img = np.asarray(img)
    step = max(1, int(np.ceil(max(img.shape[:2]) / max_side)))
    img = img[::step, ::step]
    if img.dtype.kind == "f":
        low, high = float(np.nanmin(img)), float(np.nanmax(img))
        img = (img - low) / (high - low) if high > low else np.zeros_like(img)
    buf = io.BytesIO()
    imsave(buf, img, format="png", cmap="gray" if img.ndim == 2 else None)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def trial_payload(trial, *, max_points: int = 600, heat_points: int = 200,
                  baseline: tuple[float, float] | None = (0.0, 0.1)) -> dict[str, Any]:
    """What the viewer draws of one trial: per EP, per modality, line traces and electrode heat maps.

    With a ``baseline`` window (seconds from the EP's start), every channel is shown minus its mean there, as in
    :func:`plot_trial`.
    """
    eps = []
    for ep, mods in trial.signals.items():
        panels = []
        for mod, signal in mods.items():
            data = signal.data
            base = _baseline_mean(data, signal.sfreq, baseline)
            data = data - base if base is not None else data
            suffix = " − baseline" if base is not None else ""
            heat = is_electrode(signal.ch_names)
            lines = []
            for name, row in zip(np.asarray(signal.ch_names)[~heat], data[~heat], strict=True):
                t, low, high = envelope(row, signal.sfreq, max_points)
                unit = signal.units[list(signal.ch_names).index(name)]
                dx = float(t[1] - t[0]) if t.size > 1 else 1 / signal.sfreq
                trace = {"name": f"{mod} {name}", "unit": unit + suffix, "x0": round(float(t[0]), 6),
                         "dx": round(dx, 9)}
                if low is high:
                    trace["y"] = _round(low)
                else:  # a min-max band: drawn as two lines with the space between them filled
                    trace["low"], trace["high"] = _round(low), _round(high)
                lines.append(trace)
            if lines:
                panels.append({"kind": "lines", "title": f"{mod} · {signal.sfreq:g} Hz", "traces": lines})
            if heat.any():
                block = data[heat]
                step = max(1, block.shape[1] // heat_points)
                panels.append({
                    "kind": "heat",
                    "title": f"{mod} electrodes · {signal.sfreq:g} Hz",
                    "names": [str(c) for c in np.asarray(signal.ch_names)[heat]],
                    "x0": 0.0,
                    "dx": step / signal.sfreq,
                    "z": [_round(r) for r in block[:, ::step]],
                    "unit": (signal.units[int(np.flatnonzero(heat)[0])] or "value") + suffix,
                })
        duration = max((s.duration for s in mods.values()), default=0.0)
        eps.append({"name": ep, "duration": round(duration, 4), "panels": panels})
    images = [{"name": name, "src": _image_uri(trial.image(name))} for name in trial.images]
    meta = {"object_id": trial.object_id, **{k: v for k, v in trial.meta.items()}}
    return {"id": trial.trial_id, "object": trial.object_id, "meta": meta, "eps": eps, "images": images}


def make_viewer(
    trials,
    path: str | os.PathLike,
    *,
    select: Sequence[int | str] | None = None,
    max_trials: int = 50,
    max_points: int = 600,
    baseline: tuple[float, float] | None = (0.0, 0.1),
    title: str | None = None,
    overwrite: bool = False,
) -> Path:
    """Write an interactive HTML viewer of ``trials`` (a TrialSet) to ``path`` and return the path.

    Parameters
    ----------
    trials : TrialSet
        The corpus (a lazily opened file is read trial by trial).
    path : path
        The page to write (``.html``); written atomically.
    select : sequence of int or str, optional
        Trials to include, by position or trial id; default the first ``max_trials``.
    max_trials : int, default=200
        At most this many trials are embedded (the page holds their samples); the page says how many of how many
        it shows. A ``select`` longer than this is an error.
    max_points : int, default=1000
        Points per channel and EP (longer signals become a min-max envelope).
    title : str, optional
        The page's title.
    overwrite : bool, default=False
        Replace an existing page.
    """
    import jinja2
    from plotly.offline import get_plotlyjs

    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    n = len(trials)
    if n == 0:
        raise ValueError("the TrialSet has no trials to show")
    ids = [str(t) for t in trials.trial_ids]
    if select is None:
        positions = list(range(min(n, max_trials)))
    else:
        positions = []
        for key in select:
            if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
                if not -n <= key < n:
                    raise IndexError(f"trial position {key} out of range for {n} trials")
                positions.append(int(key) % n)
            elif str(key) in ids:
                positions.append(ids.index(str(key)))
            else:
                raise KeyError(f"no trial {key!r}; the first trial ids are {ids[:5]}")
        if len(positions) > max_trials:
            raise ValueError(f"{len(positions)} trials selected but max_trials={max_trials}; raise max_trials")
    if len(positions) < n:
        logger.info("viewer: embedding %d of %d trials", len(positions), n)
    payload = [trial_payload(trials[i], max_points=max_points, baseline=baseline)
               for i in progress(positions, desc="viewer: trials")]
    env = jinja2.Environment(loader=jinja2.PackageLoader("hapticlearn.plotting", "templates"), autoescape=True)
    page = env.get_template("viewer.html.j2").render(
        title=title or f"hapticlearn viewer: {len(positions)} trials",
        n_shown=len(positions),
        n_total=n,
        plotly_js=get_plotlyjs(),
        data=json.dumps(payload, separators=(",", ":")).replace("</", "<\\/"),
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(page, encoding="utf-8")
    os.replace(tmp, path)
    return path
