"""Haptic images: BioTac signals of the four EPs stacked into a (channels × time) image (papers 001, 000)."""

from __future__ import annotations

from numbers import Integral

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from .._trialset import TrialSet
from ._tactile_resample import resample_signal, subsample_to
from ._tags import haptic_tags

__all__ = ["HapticImage", "HAPTIC_IMAGE_LAYOUTS", "haptic_image_pipeline"]

PHAC_EPS = ("squeeze", "hold", "slow_slide", "fast_slide")
_ALL = ("PAC", "PDC", "TAC", "TDC", "PC1", "PC2", "PC3", "PC4")

#: layout -> (rows per EP, n_timepoints). Rows are EP-major: every row of the first EP, then the next.
HAPTIC_IMAGE_LAYOUTS: dict[str, tuple[tuple[str, ...], int]] = {
    # paper 001, Figure 8(a): (PAC + PDC + TAC + TDC + 4 electrode PCs) x 4 EPs = 32 rows
    "32x32": (_ALL, 32),
    "32x16": (_ALL, 16),
    "32x8": (_ALL, 8),
    # paper 001, Figure 8(b)/(c): 16 and 8 rows of length 32. The figure is not in the text; we take
    # the four scalar signals (16 rows) and PAC + PDC (8 rows) of each EP - see docs/features-tactile.md
    "16x32": (("PAC", "PDC", "TAC", "TDC"), 32),
    "8x32": (("PAC", "PDC"), 32),
    # paper 001, Tables II-IV: single-modality images
    "pac_4x32": (("PAC",), 32),
    "pdc_4x32": (("PDC",), 32),
    "tac_4x32": (("TAC",), 32),
    "tdc_4x32": (("TDC",), 32),
    "electrodes_16x32": (("PC1", "PC2", "PC3", "PC4"), 32),
    # paper 000 (Gao et al. processing): the 32 channels of the four EPs, length 150
    "32x150": (_ALL, 150),
}


class HapticImage(TransformerMixin, BaseEstimator):
    """Stack one finger's signals of the four EPs into an image ``(n_trials, rows, n_timepoints)``.

    Row ``r`` holds signal ``rows[r % len(rows)]`` of EP ``eps[r // len(rows)]``. ``PAC`` comes from
    ``<finger>_pac`` (already downsampled and cropped, see :class:`PACDownsampler`,
    :class:`PACStableCrop`); ``PDC``/``TAC``/``TDC`` and ``PC1``–``PC4`` (from :class:`ElectrodePCA`) from
    ``<finger>``. Each row is brought to ``n_timepoints`` by sub-sampling (``"subsample"``, the
    papers' compression, after :class:`TrimCompress` has cut every EP to one length) or
    interpolation. Normalise first (:class:`SignalStandardScaler`); nothing is learned here.

    Parameters
    ----------
    layout : str, default="32x32"
        A key of :data:`HAPTIC_IMAGE_LAYOUTS`, or ``"custom"`` with ``rows`` and ``n_timepoints``.
    finger : str, default="biotac0"
    eps : tuple of str, default=("squeeze", "hold", "slow_slide", "fast_slide")
    rows : tuple of str, optional
        Channels per EP for ``layout="custom"``.
    n_timepoints : int, optional
        Overrides the layout's length.
    resample : {"subsample", "linear", "nearest", "cubic", "spline"}, default="subsample"
    """

    _parameter_constraints: dict = {
        "layout": [StrOptions(set(HAPTIC_IMAGE_LAYOUTS) | {"custom"})],
        "finger": [str],
        "eps": [tuple, list],
        "rows": [tuple, list, None],
        "n_timepoints": [Interval(Integral, 1, None, closed="left"), None],
        "resample": [StrOptions({"subsample", "linear", "nearest", "cubic", "spline"})],
    }

    def __init__(
        self, *, layout="32x32", finger="biotac0", eps=PHAC_EPS, rows=None, n_timepoints=None, resample="subsample"
    ):
        self.layout = layout
        self.finger = finger
        self.eps = eps
        self.rows = rows
        self.n_timepoints = n_timepoints
        self.resample = resample

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "trialset")

    def fit(self, X, y=None):
        self._validate_params()
        if not isinstance(X, TrialSet):
            raise TypeError(f"HapticImage needs a TrialSet, got {type(X).__name__}")
        if self.layout == "custom":
            if not self.rows or self.n_timepoints is None:
                raise ValueError("layout='custom' needs rows and n_timepoints")
            rows, n = tuple(self.rows), self.n_timepoints
        else:
            rows, n = HAPTIC_IMAGE_LAYOUTS[self.layout]
            n = self.n_timepoints or n
        self.rows_, self.n_timepoints_ = rows, n
        self.row_names_ = np.asarray(
            [f"{ep}__{self.finger + ('_pac' if r == 'PAC' else '')}__{r}" for ep in self.eps for r in rows],
            dtype=object,
        )
        self.n_features_in_ = len(self.row_names_)
        return self

    def _row(self, trial, ep: str, row: str) -> np.ndarray:
        mod = f"{self.finger}_pac" if row == "PAC" else self.finger
        sig = trial.signal(ep, mod)
        channel = sig.ch_names[0] if row == "PAC" else row
        if channel not in sig.ch_names:
            hint = " (apply ElectrodePCA first)" if row.startswith("PC") else ""
            raise KeyError(f"trial {trial.trial_id!r}, EP {ep!r}, {mod!r} has no channel {row!r}{hint}")
        x = sig.data[sig.ch_names.index(channel)]
        n = self.n_timepoints_
        if self.resample == "subsample":
            if x.size < n:
                raise ValueError(
                    f"trial {trial.trial_id!r}, EP {ep!r}, {row}: {x.size} samples < {n}; interpolate instead"
                )
            return subsample_to(x, n)
        return resample_signal(x, n, self.resample)

    def transform(self, X) -> np.ndarray:
        check_is_fitted(self, "row_names_")
        if not isinstance(X, TrialSet):
            raise TypeError(f"HapticImage needs a TrialSet, got {type(X).__name__}")
        out = np.empty((len(X), len(self.row_names_), self.n_timepoints_))
        for i, trial in enumerate(X):
            out[i] = np.stack([self._row(trial, ep, r) for ep in self.eps for r in self.rows_])
        return out

    def get_feature_names_out(self, input_features=None):
        """Names of the image rows, ``ep__modality__channel``."""
        check_is_fitted(self, "row_names_")
        return self.row_names_.copy()


def haptic_image_pipeline(layout: str = "32x32", *, finger: str = "biotac0", n_components: int = 4):
    """Paper 001's processing of BioTac trials into haptic images, in its order (§3.2, §3.3, §3.5, §3.6).

    :class:`SignalStandardScaler` (eq. 1: z-score per signal type and EP), :class:`ElectrodePCA`
    (``E1``–``E19`` → ``n_components``, one basis shared by the EPs), :class:`TrimCompress` (every EP cut to
    its shortest *training* length; PAC's stable middle third sub-sampled to it) and :class:`HapticImage`
    (``layout``, ``finger``). Paper 000 cites the earlier processing of Gao et al. 2016, which this
    approximates (it down-samples the whole PAC to 100 Hz instead of keeping its middle third). Fit on training
    trials only; ``pipeline[:-1]`` is the learned part, to share between fingers and layouts. The augmentation of
    §3.4 (:class:`SubsampleAugmenter`) multiplies trials, so it runs before the pipeline.
    """
    from sklearn.pipeline import Pipeline

    from ._tactile_pca import ElectrodePCA
    from ._tactile_resample import TrimCompress
    from ._tactile_scaling import SignalStandardScaler

    return Pipeline(
        [
            ("normalise", SignalStandardScaler(per="signal_type")),
            ("electrode_pca", ElectrodePCA(n_components=n_components, per_ep=False)),
            ("trim", TrimCompress(n_timepoints=None, pac_crop=(1 / 3, 1 / 3), eps=list(PHAC_EPS))),
            ("image", HapticImage(layout=layout, finger=finger)),
        ]
    )
