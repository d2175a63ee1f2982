"""Recordings of the corpora for replay: what a robot could have chosen from, per case and source.

* PHAC-2 (real, Penn features): one case per trial, the 4 EPs Penn kept (squeeze, hold, slow and fast slide; no
  tap) as sources, each one recording of 47 static features; target the 24 adjectives.
* VT60 (real): one case per object, sources ``touch`` (its 11 touches, Zernike moments of the dome disc) and
  ``look`` (its 10 photos, HSV colour histograms); target the class.
* PR2 HOLD (real, 6 objects x 10 Static Holds): one case per object, one source ``hold`` with its 10 recorded
  holds (47 modern PHAC static features each): hold again or stop; target the 24 adjectives.
* Simulated PHAC (:func:`~hapticlearn.exploration.simulated_recordings`): one case per trial, the five EPs.
"""

from __future__ import annotations

import numpy as np

from .._multimodal import MultimodalArrays
from ..evaluation import TaskData

__all__ = ["phac2_recordings", "pr2_hold_recordings", "simulated_phac_recordings", "vt60_recordings"]

#: VT60's dome disc (the source's crop of its 480 x 640 touch images), as in paper 002's reproduction
_VT60_CROP = ((9, 420), (9, 420))


def phac2_recordings(data_home=None) -> TaskData:
    """PHAC-2 trials as replay cases: ``X[ep]`` of shape ``(600, 1, 47)`` for the 4 recorded EPs."""
    from ..datasets import load_phac2_penn_features

    feats = load_phac2_penn_features(data_home=data_home)
    X = MultimodalArrays({ep: feats.static_features(ep).to_numpy(dtype=float)[:, None, :] for ep in feats.eps.index})
    classes = np.asarray(feats.adjective_names, dtype=object)
    return TaskData(X, feats.labels(), classes, feats.groups, feats.trial_ids, source=feats)


def pr2_hold_recordings(data_home=None) -> TaskData:
    """The 6 HOLD objects as replay cases: ``X["hold"]`` ``(6, 10, 46)``, each object's holds in run order.

    The 47 modern PHAC static features of each hold, less the vertical travel (the excerpts hold no tool height,
    so that column is NaN in every trial).
    """
    import warnings

    from ..datasets import load_pr2_biotac_hold
    from ..features import PHACStaticFeatures

    trials = load_pr2_biotac_hold(data_home=data_home)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "no tool-frame height", RuntimeWarning)
        features = PHACStaticFeatures(eps=["hold"]).fit_transform(trials)  # per trial, label-free
    features = features[:, ~np.isnan(features).all(axis=0)]
    groups = np.asarray(trials.groups)
    objects = list(dict.fromkeys(groups))
    n = max(int((groups == o).sum()) for o in objects)
    arr = np.full((len(objects), n, features.shape[1]), np.nan)
    for i, o in enumerate(objects):
        rows = features[groups == o]
        arr[i, : len(rows)] = rows
    table = trials.multilabels["adjectives"]
    ids = np.asarray(objects, dtype=object)
    y = table.loc[objects].to_numpy(dtype=int)
    return TaskData(MultimodalArrays({"hold": arr}), y, np.asarray(table.columns, dtype=object), ids, ids,
                    source=trials)


def vt60_recordings(data_home=None, *, touch: bool = True, look: bool = True) -> TaskData:
    """VT60 objects as replay cases: ``X["touch"]`` ``(60, 11, 72)`` Zernike moments, ``X["look"]`` ``(60, 10, 24)``.

    Touches are in touch-number order, photos in view order (as recorded). Takes about a minute (660 discs).
    """
    from ..datasets import load_vt60, load_vt60_baseline
    from ..features import ColourHistogram, ZernikeMoments
    from ..preprocessing import TouchDisc

    if not (touch or look):
        raise ValueError("vt60_recordings: choose at least one of touch and look")
    trials = load_vt60(data_home=data_home)
    objects = list(trials.objects.index)
    groups = np.asarray(trials.groups)
    arrays = {}
    if touch:
        discs = TouchDisc(baseline=load_vt60_baseline(data_home=data_home), crop=_VT60_CROP,
                          image="tactile").transform(trials)
        z = ZernikeMoments(degree=15).fit_transform(discs)
        n = max(int((groups == o).sum()) for o in objects)
        arr = np.full((len(objects), n, z.shape[1]), np.nan)
        for i, o in enumerate(objects):
            rows = z[groups == o]
            arr[i, : len(rows)] = rows
        arrays["touch"] = arr
    if look:
        views = {o: list(trials.object_images.get(o, {})) for o in objects}
        n = max(len(v) for v in views.values())
        hist = ColourHistogram(n_bins=8, colour_space="hsv")
        arr = None
        for i, o in enumerate(objects):
            if not views[o]:
                continue
            h = hist.fit_transform([trials.object_image(o, v) for v in views[o]])
            if arr is None:
                arr = np.full((len(objects), n, h.shape[1]), np.nan)
            arr[i, : len(h)] = h
        arrays["look"] = arr
    y = trials.objects.loc[objects, "category"].to_numpy(dtype=object)
    ids = np.asarray(objects, dtype=object)
    return TaskData(MultimodalArrays(arrays), y, np.unique(y), ids, ids, source=trials)


def simulated_phac_recordings(n_objects: int = 16, n_trials: int = 3, *, difficulty: str = "medium",
                              random_state: int = 0, eps=None) -> TaskData:
    """Simulated PHAC trials as replay cases (the five EPs, :func:`ep_features`), adjectives as target."""
    from ._live import PHAC_EPS, simulated_recordings

    X, y, groups, names = simulated_recordings(n_objects, n_trials, difficulty=difficulty,
                                               random_state=random_state, eps=PHAC_EPS if eps is None else eps)
    ids = np.asarray([f"{g}_{k}" for k, g in enumerate(groups)], dtype=object)
    return TaskData(X, y, np.asarray(names, dtype=object), groups, ids)
