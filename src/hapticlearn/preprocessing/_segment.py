"""`ContactSegmenter`: cut continuous recordings into contact episodes or EPs, each with a pre-contact baseline.

Two ways to find the cuts, both on one channel of one modality (every modality is then cut at the same
times, at its own rate):

- ``method="threshold"``: contact starts when the channel rises more than ``threshold`` above a
  reference level (the no-contact level: the median of the recording's first ``reference_duration``
  seconds, or a fixed number) and ends when it falls back below ``release`` (hysteresis, so noise
  around one level does not chatter). PDC, static pressure, is the usual channel for a BioTac.
- ``method="labels"``: the channel is an EP-label stream (integer codes per sample, as PHAC-2's
  ``controller_detail_state``); every run of a code listed in ``labels`` becomes one EP.

:meth:`ContactSegmenter.segments` returns the table of what was found, including the episodes that
were left out and why, so nothing is dropped silently.
"""

from __future__ import annotations

from collections.abc import Mapping
from numbers import Real
from typing import Any

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from .._trial import Signal, Trial
from .._trialset import TrialSet
from ..utils._logging import logger
from ._tags import haptic_tags

__all__ = ["ContactSegmenter", "hysteresis_runs", "label_runs"]

SEGMENT_COLUMNS = (
    "trial_id",
    "episode",
    "ep",
    "onset_sample",
    "offset_sample",
    "onset_time",
    "offset_time",
    "baseline_samples",
    "kept",
    "reason",
)


def hysteresis_runs(x: np.ndarray, on: float, off: float) -> list[tuple[int, int]]:
    """``[(start, stop), …]`` of the runs where ``x`` is "on": it turns on at the first sample ``> on``
    and off at the first later sample ``< off`` (``stop`` exclusive; a run still on at the end stops at
    ``len(x)``). ``off <= on`` is required.

    >>> hysteresis_runs(np.array([0, 5, 11, 9, 6, 4, 12, 0]), on=10, off=5)
    [(2, 5), (6, 7)]
    """
    if off > on:
        raise ValueError(f"the release level {off} must not exceed the contact threshold {on}")
    x = np.asarray(x, dtype=float)
    runs, start, i, n = [], None, 0, len(x)
    above, below = np.flatnonzero(x > on), np.flatnonzero(x < off)
    while i < n:
        k = np.searchsorted(above, i)
        if k == len(above):
            break
        start = int(above[k])
        k = np.searchsorted(below, start)
        stop = int(below[k]) if k < len(below) else n
        runs.append((start, stop))
        i = stop
    return runs


def label_runs(codes: np.ndarray) -> list[tuple[int, int, int]]:
    """``[(code, start, stop), …]``: the runs of equal values in an integer label stream.

    >>> label_runs(np.array([0, 0, 2, 2, 2, 3, 0]))
    [(0, 0, 2), (2, 2, 5), (3, 5, 6), (0, 6, 7)]
    """
    codes = np.asarray(codes)
    if codes.size == 0:
        return []
    edges = np.flatnonzero(np.diff(codes) != 0) + 1
    starts = np.r_[0, edges]
    stops = np.r_[edges, codes.size]
    return [(int(codes[a]), int(a), int(b)) for a, b in zip(starts, stops)]


def _cut(mods: Mapping[str, Signal], start: int, stop: int, sfreq: float) -> dict[str, Signal]:
    """Every modality between samples ``start`` and ``stop`` of a stream at ``sfreq``, at its own rate."""
    pieces = {}
    for mod, sig in mods.items():
        a, b = (int(round(v / sfreq * sig.sfreq)) for v in (start, stop))
        pieces[mod] = Signal(sig.data[:, a:b], sig.sfreq, sig.ch_names, sig.units, sig.sensor)
    return pieces


class ContactSegmenter(TransformerMixin, BaseEstimator):
    """Cut continuous recordings into contact episodes (or labelled EPs) with a pre-contact baseline.

    Parameters
    ----------
    modality, channel : str, default="biotac0", "PDC"
        The stream that decides the cuts.
    ep : str, optional
        The EP holding the continuous recording (default: each trial's only EP).
    method : {"threshold", "labels"}, default="threshold"
    threshold : float, optional
        Contact starts ``threshold`` above the reference level (in the channel's unit). ``None``:
        learned in :meth:`fit` as ``n_sigmas`` robust standard deviations (1.4826 × MAD) of the
        reference windows of the training recordings, pooled (median).
    release : float, optional
        Contact ends below ``reference + release`` (default ``threshold / 2``): the hysteresis.
    reference : "start" or float, default="start"
        The no-contact level: ``"start"`` = median of each recording's first ``reference_duration``
        seconds (a recording must start out of contact), or a fixed level (a sensor's known rest value).
    reference_duration : float, default=0.2
        Seconds at the start of a recording used by ``reference="start"`` and by the learned threshold.
    direction : {"rise", "fall"}, default="rise"
        Whether contact moves the channel up (PDC, force) or down (BioTac electrode impedances):
        ``"fall"`` measures ``threshold`` and ``release`` below the reference.
    n_sigmas : float, default=5.0
    labels : mapping of int to str, optional
        ``method="labels"``: code -> EP name; runs of other codes (idle, transitions) are not EPs.
    baseline : float, default=0.5
        Seconds before each onset kept as EP ``baseline_ep``. Fewer are kept where the recording
        (or, for thresholds, the previous episode) does not leave room; ``baseline_samples`` in the
        metadata says how many, and an episode with none has no baseline EP.
    min_duration : float, default=0.05
        Shorter contact episodes are left out (listed by :meth:`segments` with the reason).
    contact_ep, baseline_ep : str, default="contact", "baseline"
        EP names of the output.

    Output: ``method="threshold"`` gives one trial per contact episode (``<trial_id>_c<k>``, same
    object); ``method="labels"`` one trial per recording with one EP per labelled run (a repeated
    name gets ``_2``, ``_3`` …) and the baseline before the first. Every modality of the recording is
    cut at the same times (sample ``round(t * sfreq)`` at its own rate); metadata gains
    ``source_trial``, ``episode``, ``onset_sample``, ``offset_sample``, ``onset_time``,
    ``baseline_samples`` (in samples of the deciding stream).

    Examples
    --------
    >>> import numpy as np
    >>> from hapticlearn import Signal, Trial, TrialSet
    >>> pdc = np.r_[np.zeros(50), np.full(100, 80.0), np.zeros(50)]
    >>> log = TrialSet([Trial({"log": {"biotac0": Signal(pdc, 100.0, ["PDC"])}}, trial_id="r0", object_id="cork")])
    >>> seg = ContactSegmenter(threshold=40.0, baseline=0.2).fit(log)
    >>> seg.segments(log)[["trial_id", "onset_sample", "offset_sample", "baseline_samples"]].values.tolist()
    [['r0', 50, 150, 20]]
    >>> out = seg.transform(log)
    >>> out[0].eps, out[0].signal("contact", "biotac0").n_samples
    (['baseline', 'contact'], 100)
    """

    _parameter_constraints: dict = {
        "modality": [str],
        "channel": [str],
        "ep": [str, None],
        "method": [StrOptions({"threshold", "labels"})],
        "threshold": [Interval(Real, 0, None, closed="neither"), None],
        "release": [Interval(Real, None, None, closed="neither"), None],
        "reference": [StrOptions({"start"}), Real],
        "reference_duration": [Interval(Real, 0, None, closed="neither")],
        "direction": [StrOptions({"rise", "fall"})],
        "n_sigmas": [Interval(Real, 0, None, closed="neither")],
        "labels": [Mapping, None],
        "baseline": [Interval(Real, 0, None, closed="left")],
        "min_duration": [Interval(Real, 0, None, closed="left")],
        "contact_ep": [str],
        "baseline_ep": [str],
    }

    def __init__(
        self,
        *,
        modality="biotac0",
        channel="PDC",
        ep=None,
        method="threshold",
        threshold=None,
        release=None,
        reference="start",
        reference_duration=0.2,
        direction="rise",
        n_sigmas=5.0,
        labels=None,
        baseline=0.5,
        min_duration=0.05,
        contact_ep="contact",
        baseline_ep="baseline",
    ):
        self.modality = modality
        self.channel = channel
        self.ep = ep
        self.method = method
        self.threshold = threshold
        self.release = release
        self.reference = reference
        self.reference_duration = reference_duration
        self.direction = direction
        self.n_sigmas = n_sigmas
        self.labels = labels
        self.baseline = baseline
        self.min_duration = min_duration
        self.contact_ep = contact_ep
        self.baseline_ep = baseline_ep

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "trialset")

    # -- helpers -----------------------------------------------------------------------------------
    def _check_input(self, X: Any) -> TrialSet:
        if not isinstance(X, TrialSet):
            raise TypeError(f"ContactSegmenter needs a TrialSet of continuous recordings, got {type(X).__name__}")
        return X

    def _recording_ep(self, trial: Trial) -> str:
        if self.ep is not None:
            if self.ep not in trial.signals:
                raise KeyError(f"trial {trial.trial_id!r} has no EP {self.ep!r}; it has {trial.eps}")
            return self.ep
        if len(trial.eps) != 1:
            raise ValueError(f"trial {trial.trial_id!r} has EPs {trial.eps}; pass ep=... to say which is the recording")
        return trial.eps[0]

    def _stream(self, trial: Trial) -> tuple[str, np.ndarray, float]:
        ep = self._recording_ep(trial)
        sig = trial.signal(ep, self.modality)
        if self.channel not in sig.ch_names:
            raise KeyError(
                f"trial {trial.trial_id!r}, EP {ep!r}, modality {self.modality!r} has no channel {self.channel!r}; "
                f"it has {list(sig.ch_names)}"
            )
        return ep, sig.data[sig.ch_names.index(self.channel)], sig.sfreq

    def _reference_window(self, x: np.ndarray, sfreq: float) -> np.ndarray:
        return x[: max(1, int(round(self.reference_duration * sfreq)))]

    # -- estimator API -----------------------------------------------------------------------------
    def fit(self, X: TrialSet, y: Any = None) -> ContactSegmenter:
        """Check the parameters; learn ``threshold_`` from the training recordings when ``threshold=None``."""
        self._validate_params()
        X = self._check_input(X)
        if self.method == "labels":
            if not self.labels:
                raise ValueError("method='labels' needs labels={code: EP name}")
            self.threshold_ = self.release_ = None
        else:
            if self.threshold is None:
                spreads = []
                for t in X:
                    _, x, sfreq = self._stream(t)
                    window = self._reference_window(x, sfreq)
                    spreads.append(1.4826 * np.median(np.abs(window - np.median(window))))
                self.threshold_ = float(self.n_sigmas * np.median(spreads))
                if not self.threshold_ > 0:
                    raise ValueError(
                        "cannot learn a threshold: the reference windows of the training recordings are flat "
                        "(MAD 0); pass threshold=..."
                    )
            else:
                self.threshold_ = float(self.threshold)
            self.release_ = float(self.release) if self.release is not None else self.threshold_ / 2
            if self.release_ > self.threshold_:
                raise ValueError(f"release={self.release_} must not exceed threshold={self.threshold_}")
        self.n_features_in_ = 1
        return self

    def _find(self, trial: Trial) -> list[dict[str, Any]]:
        """The episodes of one recording (kept or not), in samples of the deciding stream."""
        ep, x, sfreq = self._stream(trial)
        rows = []
        if self.method == "threshold":
            level = float(np.median(self._reference_window(x, sfreq))) if self.reference == "start" else float(
                self.reference
            )
            rise = x - level if self.direction == "rise" else level - x
            runs = [(self.contact_ep, a, b) for a, b in hysteresis_runs(rise, self.threshold_, self.release_)]
        else:
            codes = np.rint(x).astype(np.int64)
            if not np.array_equal(codes, x):
                raise ValueError(
                    f"trial {trial.trial_id!r}, EP {ep!r}, {self.modality}/{self.channel}: an EP-label stream "
                    "must hold integer codes"
                )
            names = {int(k): str(v) for k, v in self.labels.items()}
            runs, seen = [], {}
            for code, a, b in label_runs(codes):
                if code in names:
                    seen[names[code]] = seen.get(names[code], 0) + 1
                    name = names[code] if seen[names[code]] == 1 else f"{names[code]}_{seen[names[code]]}"
                    runs.append((name, a, b))
        n_base = int(round(self.baseline * sfreq))
        previous_stop = 0
        for k, (name, a, b) in enumerate(runs):
            short = (b - a) < self.min_duration * sfreq and self.method == "threshold"
            floor = previous_stop if self.method == "threshold" else 0
            base = min(n_base, a - floor) if self.method == "threshold" or k == 0 else 0
            rows.append({
                "trial_id": trial.trial_id, "episode": k, "ep": name, "onset_sample": a, "offset_sample": b,
                "onset_time": a / sfreq, "offset_time": b / sfreq, "baseline_samples": max(0, base),
                "kept": not short, "reason": f"shorter than min_duration={self.min_duration} s" if short else "",
            })
            if not short:
                previous_stop = b
        return rows

    def segments(self, X: TrialSet) -> pd.DataFrame:
        """One row per episode found (columns ``SEGMENT_COLUMNS``), including those left out and why."""
        check_is_fitted(self, "n_features_in_")
        X = self._check_input(X)
        rows = [row for t in X for row in self._find(t)]
        return pd.DataFrame(rows, columns=list(SEGMENT_COLUMNS))

    def transform(self, X: TrialSet) -> TrialSet:
        """The episodes as a new TrialSet (object tables, multi-labels and provenance carried over)."""
        check_is_fitted(self, "n_features_in_")
        X = self._check_input(X)
        out: list[Trial] = []
        n_dropped = n_no_baseline = 0
        for trial in X:
            ep, _, sfreq = self._stream(trial)
            rows = self._find(trial)
            kept = [r for r in rows if r["kept"]]
            n_dropped += len(rows) - len(kept)
            if not kept:
                logger.warning("ContactSegmenter: trial %r has no episode", trial.trial_id)
                continue
            mods = trial.signals[ep]

            def cut(start: int, stop: int, mods: Mapping[str, Signal] = mods, sfreq: float = sfreq) -> dict:
                return _cut(mods, start, stop, sfreq)

            if self.method == "threshold":
                for r in kept:
                    signals = {}
                    if r["baseline_samples"]:
                        signals[self.baseline_ep] = cut(r["onset_sample"] - r["baseline_samples"], r["onset_sample"])
                    else:
                        n_no_baseline += 1
                    signals[self.contact_ep] = cut(r["onset_sample"], r["offset_sample"])
                    meta = {**trial.meta, "source_trial": trial.trial_id, "episode": r["episode"],
                            "onset_sample": r["onset_sample"], "offset_sample": r["offset_sample"],
                            "onset_time": r["onset_time"], "baseline_samples": r["baseline_samples"]}
                    out.append(Trial(signals, trial_id=f"{trial.trial_id}_c{r['episode']:02d}",
                                     object_id=trial.object_id, images=trial.images, meta=meta))
            else:
                first = kept[0]
                signals = {}
                if first["baseline_samples"]:
                    signals[self.baseline_ep] = cut(first["onset_sample"] - first["baseline_samples"],
                                                    first["onset_sample"])
                else:
                    n_no_baseline += 1
                for r in kept:
                    signals[r["ep"]] = cut(r["onset_sample"], r["offset_sample"])
                meta = {**trial.meta, "source_trial": trial.trial_id, "episode": 0,
                        "onset_sample": first["onset_sample"], "offset_sample": kept[-1]["offset_sample"],
                        "onset_time": first["onset_time"], "baseline_samples": first["baseline_samples"]}
                out.append(Trial(signals, trial_id=trial.trial_id, object_id=trial.object_id, images=trial.images,
                                 meta=meta))
        if n_dropped:
            logger.info("ContactSegmenter: %d episodes shorter than min_duration left out (see segments())", n_dropped)
        if n_no_baseline:
            logger.warning(
                "ContactSegmenter: %d episodes start with no room for a baseline (baseline_samples == 0)", n_no_baseline
            )
        present = list(dict.fromkeys(t.object_id for t in out))
        return TrialSet(
            out,
            objects=X.objects.loc[present],
            multilabels={k: v.loc[[o for o in present if o in v.index]] for k, v in X.multilabels.items()},
            object_images={o: v for o, v in X.object_images.items() if o in present},
            provenance={**X.provenance, "segmented_by": repr(self)},
        )
