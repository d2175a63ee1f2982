"""The VT60 benchmark tasks: class of a held-out instance, and instance recognition, from photos and optical touches.

Every case is one photo paired with a sequence of touches of the same object, exactly as the ``corradi2017``
reproduction builds them (:func:`~hapticlearn.reproductions.corradi2017.make_data`: training photos and touches
are rows of their own, test cases pair a photo with the object's touches); the number of touches at test (1, 5,
11) is a pipeline step (:class:`~hapticlearn.fusion.SequencePrefix`), and touch only, vision only and fused are
pipelines of one :class:`~hapticlearn.evaluation.Evaluation` per pipeline.

Inputs (label-free, computed once and cached): paper 002's Zernike moments of the touch discs and SIFT
descriptors of the photos (``corradi``); the touch discs downsampled to 24 x 24 pixels with EfficientNet-Lite0
(ImageNet) embeddings of the photos (``modern``); the same touches with HSV colour histograms of the photos
(``colour``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.decomposition import PCA
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer, StandardScaler
from sklearn.svm import SVC

from ._spec import BenchmarkPipeline, BenchmarkSetup, BenchmarkTask, register_benchmark_task

__all__: list[str] = []

#: Side of the downsampled touch disc of the pixel pipelines.
TOUCH_PIXELS = 24
N_TOUCHES = (1, 5, 11)


def _settings(fast: bool) -> dict[str, Any]:
    from ..reproductions.corradi2017 import SETTINGS

    return SETTINGS["fast" if fast else "full"]


def _load(data_home, fast: bool):
    """VT60 restricted as corradi2017 does (fast: instances 1-3, 3 photos and 5 touches per object)."""
    from ..datasets import load_vt60, load_vt60_baseline

    cfg = _settings(fast)
    trials, baseline = load_vt60(data_home=data_home), load_vt60_baseline(data_home=data_home)
    sets = trials.objects.groupby("category")["instance"].rank(method="first")
    views = {o: list(v)[: cfg["photos"]] for o, v in trials.object_images.items()}
    keep = np.isin(trials.groups, sets.index[sets <= cfg["instances"]])
    keep &= trials.metadata.groupby("object_id").cumcount().to_numpy() < cfg["touches"]
    trials = trials[keep]
    trials.object_images = {o: {v: trials.object_images[o][v] for v in views[o]} for o in trials.object_images}
    return trials, baseline


def _zernike(key: str, trials=None, baseline=None) -> np.ndarray:
    """Paper 002's Zernike moments (degree 15) of every touch disc, as corradi2017 computes them."""
    from ..features import ZernikeMoments
    from ..preprocessing import TouchDisc
    from ..reproductions.corradi2017 import CROP

    return ZernikeMoments(degree=15).fit_transform(TouchDisc(baseline=baseline, crop=CROP, image="tactile")
                                                   .transform(trials))


def _sift(key: str, seed: int, trials=None) -> dict[str, list]:
    """SIFT descriptors of every photo and of its blotted copy (paper 002's vision input, as corradi2017)."""
    from ..features import keypoint_descriptors
    from ..preprocessing import Blot

    photos = [trials.object_image(o, v) for o, v in _photo_keys(trials)]
    return {"sift": [keypoint_descriptors(p) for p in photos],
            "blotted": [keypoint_descriptors(p) for p in Blot(coverage=0.2, random_state=seed).transform(photos)]}


def _modern(key: str, trials=None, baseline=None) -> dict[str, np.ndarray]:
    """Touch discs at 24 x 24 pixels, EfficientNet-Lite0 embeddings and HSV colour histograms of the photos."""
    from ..features import ColourHistogram
    from ..models.torch import EfficientNetEmbedding
    from ..preprocessing import TouchDisc
    from ..reproductions.corradi2017 import CROP

    photos = [trials.object_image(o, v) for o, v in _photo_keys(trials)]
    discs = TouchDisc(baseline=baseline, crop=CROP, size=TOUCH_PIXELS, image="tactile").transform(trials)
    return {"pixels": np.asarray(discs, dtype=float).reshape(len(trials), -1),
            "effnet": EfficientNetEmbedding(batch_size=16).fit_transform(photos),
            "colour": ColourHistogram(n_bins=8, colour_space="hsv").fit_transform(photos)}


def _touch_embeddings(key: str, trials=None, baseline=None) -> np.ndarray:
    """EfficientNet-Lite0 (ImageNet) embeddings of the touch discs (grey, replicated to three channels)."""
    from ..models.torch import EfficientNetEmbedding
    from ..preprocessing import TouchDisc
    from ..reproductions.corradi2017 import CROP

    discs = np.asarray(TouchDisc(baseline=baseline, crop=CROP, size=224, image="tactile").transform(trials))
    lo, hi = (np.percentile(discs, q, axis=(1, 2), keepdims=True) for q in (1, 99))  # per image: no shared stats
    grey = np.clip((discs - lo) / np.maximum(hi - lo, 1e-9) * 255, 0, 255).astype(np.uint8)
    return EfficientNetEmbedding(batch_size=16).fit_transform(list(np.repeat(grey[..., None], 3, axis=-1)))


def _photo_keys(trials) -> list[tuple[str, str]]:
    """``(object, view)`` of every photo, in corradi2017's order."""
    return [(o, v) for o, views in trials.object_images.items() for v in views]


class _LazyInputs(Mapping):
    """Inputs computed on first use: a run with the modern pipelines only never computes SIFT."""

    def __init__(self, makers: dict[str, Callable[[], Any]]):
        self._makers, self._done = makers, {}

    def __getitem__(self, key: str):
        if key not in self._done:
            self._done[key] = self._makers[key]()
        return self._done[key]

    def __iter__(self):
        return iter(self._makers)

    def __len__(self) -> int:
        return len(self._makers)


def _setup(task: str):
    def setup(data_home, fast: bool, seed: int, memory) -> BenchmarkSetup:
        from threadpoolctl import threadpool_limits

        from .. import MultimodalArrays
        from ..reproductions.corradi2017 import make_data

        trials, baseline = _load(data_home, fast)
        key = f"vt60 fast={fast} n={len(trials)}"

        def cached(fn, *ignore):
            return memory.cache(fn, ignore=list(ignore)) if memory is not None else fn

        cfg = _settings(fast)
        kw = {"n_train": cfg["n_train"], "n_repeats": cfg["n_repeats"], "seed": seed}
        keys = _photo_keys(trials)
        empty = [np.zeros(1)] * len(keys)  # placeholders: the protocol reads which rows hold a photo
        data, _, protocol = make_data(trials, {"touch": np.zeros((len(trials), 1)), "keys": keys, "sift": empty,
                                               "blotted": empty}, task, **kw)

        def cases(touch, vision, blotted=None):
            feats = {"touch": touch, "keys": keys, "sift": list(vision), "blotted": list(vision if blotted is None
                                                                                    else blotted)}
            other, other_blotted, _ = make_data(trials, feats, task, **kw)
            if not np.array_equal(other.trial_ids, data.trial_ids):  # same seed, same cases: checked, not assumed
                raise RuntimeError(f"VT60 {task}: the cases of an input differ from the task's")
            return other.X, other_blotted

        @functools.cache
        def zernike():
            with threadpool_limits(1):
                return cached(_zernike, "trials", "baseline")(key, trials=trials, baseline=baseline)

        @functools.cache
        def modern():
            return cached(_modern, "trials", "baseline")(key, trials=trials, baseline=baseline)

        @functools.cache
        def touch_effnet():
            return cached(_touch_embeddings, "trials", "baseline")(key, trials=trials, baseline=baseline)

        @functools.cache
        def sift():
            with threadpool_limits(1):
                return cached(_sift, "trials")(key, seed, trials=trials)

        inputs = _LazyInputs({
            "corradi": lambda: cases(zernike(), sift()["sift"])[0],
            "zernike": lambda: cases(zernike(), empty)[0],
            "effnet": lambda: cases(modern()["pixels"], modern()["effnet"])[0],
            "touch_effnet": lambda: cases(touch_effnet(), modern()["effnet"])[0],
            "colour": lambda: MultimodalArrays({"vision": cases(modern()["pixels"], modern()["colour"])[0]["vision"],
                                                "touch": inputs["effnet"]["touch"]}),
        })
        return BenchmarkSetup(data, protocol, inputs, note=f"{len(data.groups)} rows: touches, photos, test cases")

    return setup


def _stack(items) -> np.ndarray:
    return np.vstack([np.asarray(v, dtype=float) for v in items])


def _vision(kind: str, seed: int):
    if kind == "effnet":
        clf = LogisticRegression(C=0.5, max_iter=3000, random_state=seed)
    else:
        clf = SVC(C=10.0, probability=True, random_state=seed)
    return make_pipeline(FunctionTransformer(_stack), StandardScaler(), clf)


class TouchSequenceProduct(ClassifierMixin, BaseEstimator):
    """Train a per-touch classifier on single touches; for a case's sequence ``(m, d)`` multiply its posteriors.

    The fusion rules hand a touch model the flattened training touches at fit and each case's touch sequence
    (``(n_cases, m, d)``, all-NaN rows padding) at predict; this makes any probabilistic classifier such a model
    (independent touches given the class: paper 002's accumulation, eq. 5).
    """

    def __init__(self, estimator, *, min_proba: float = 1e-6):
        self.estimator = estimator
        self.min_proba = min_proba

    def fit(self, X, y):
        self.estimator_ = clone(self.estimator).fit(X, y)
        self.classes_ = self.estimator_.classes_
        return self

    def predict_proba(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        if X.ndim == 2:
            return self.estimator_.predict_proba(X)
        n, m, d = X.shape
        flat = X.reshape(n * m, d)
        keep = ~np.all(np.isnan(flat), axis=1)
        logp = np.zeros((n * m, len(self.classes_)))
        logp[keep] = np.log(np.clip(self.estimator_.predict_proba(flat[keep]), self.min_proba, None))
        total = logp.reshape(n, m, -1).sum(axis=1)
        total = np.exp(total - total.max(axis=1, keepdims=True))
        return total / total.sum(axis=1, keepdims=True)

    def predict(self, X) -> np.ndarray:
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]


class DeepLateFusionCases(ClassifierMixin, BaseEstimator):
    """Deep late fusion (:class:`~hapticlearn.fusion.DeepFusionClassifier`, ``kind="late"``) on VT60's cases.

    The benchmark's training rows hold a photo *or* a touch sequence; a deep fusion network wants paired rows.
    ``fit`` gives it every photo and every touch alone (the other modality missing, NaN) plus ``n_pairs`` times as
    many pairs of a training photo and a training touch *of the same class* (drawn with ``random_state``; training
    data only), so the late-fusion head learns to weigh the two. ``predict_proba`` pairs a case's photo with each
    of its touches and averages the log posteriors over the touches (a photo is counted once, not once per touch).
    """

    def __init__(self, estimator, *, n_pairs: int = 2, random_state: int | None = None):
        self.estimator = estimator
        self.n_pairs = n_pairs
        self.random_state = random_state

    @staticmethod
    def _parts(X):
        from ..fusion._posterior import _available

        vision, touch = X.get("vision"), X.get("touch")
        touch = np.asarray(touch, dtype=np.float32)
        has_v = _available(vision, len(touch))
        V = np.full((len(touch), len(next(np.asarray(v, dtype=float) for v, h in zip(vision, has_v) if h))),
                    np.nan, dtype=np.float32)
        for i in np.flatnonzero(has_v):
            V[i] = np.asarray(vision[i], dtype=np.float32).ravel()
        return V, touch

    def fit(self, X, y):
        from .. import MultimodalArrays

        y = np.asarray(y)
        V, T = self._parts(X)
        has_v = ~np.isnan(V).all(axis=1)
        flat = T.reshape(-1, T.shape[2])
        keep = ~np.isnan(flat).all(axis=1)
        t_rows, t_y = flat[keep], np.repeat(y, T.shape[1])[keep]
        v_rows, v_y = V[has_v], y[has_v]
        rng = np.random.default_rng(self.random_state)
        pv, pt, py = [], [], []
        for c in np.unique(np.concatenate([v_y, t_y])):
            vi, ti = np.flatnonzero(v_y == c), np.flatnonzero(t_y == c)
            if len(vi) and len(ti):
                n = self.n_pairs * max(len(vi), len(ti))
                pv.append(v_rows[rng.choice(vi, n)])
                pt.append(t_rows[rng.choice(ti, n)])
                py.append(np.full(n, c, dtype=y.dtype))
        nan_v = np.full((len(t_rows), V.shape[1]), np.nan, dtype=np.float32)
        nan_t = np.full((len(v_rows), T.shape[2]), np.nan, dtype=np.float32)
        Xv = np.vstack([v_rows, nan_v, *pv])
        Xt = np.vstack([nan_t, t_rows, *pt])
        yy = np.concatenate([v_y, t_y, *py])
        self.estimator_ = clone(self.estimator).fit(MultimodalArrays({"vision": Xv, "touch": Xt}), yy)
        self.classes_ = self.estimator_.classes_
        return self

    def predict_proba(self, X) -> np.ndarray:
        from .. import MultimodalArrays

        V, T = self._parts(X)
        n, m, _ = T.shape
        logp = np.zeros((n, len(self.classes_)))
        count = np.zeros(n)
        for j in range(m):
            has_t = ~np.isnan(T[:, j]).all(axis=1)
            rows = np.flatnonzero(has_t | ((j == 0) & ~np.isnan(V).all(axis=1)))
            if not len(rows):
                continue
            p = self.estimator_.predict_proba(MultimodalArrays({"vision": V[rows], "touch": T[rows, j]}))
            logp[rows] += np.log(np.clip(p, 1e-9, None))
            count[rows] += 1
        logp /= np.maximum(count, 1)[:, None]
        p = np.exp(logp - logp.max(axis=1, keepdims=True))
        return p / p.sum(axis=1, keepdims=True)

    def predict(self, X) -> np.ndarray:
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]


def _deep_late(seed: int, fast: bool):
    """Deep late fusion of EfficientNet vision and pixel touch, trained by the engine (modality dropout; early
    stopping on a stratified 15 % of the training rows, which are already training objects only)."""
    from ..fusion import DeepFusionClassifier

    return DeepLateFusionCases(DeepFusionClassifier(kind="late", max_epochs=5 if fast else 40, patience=5,
                                                    validation_fraction=0.15, random_state=seed, device="cpu"),
                               random_state=seed)


def _touch(seed: int, fast: bool):
    """Pixel PCA + SVM on one touch disc, posteriors multiplied over the touches of a case."""
    return TouchSequenceProduct(make_pipeline(StandardScaler(), PCA(20 if fast else 50, random_state=seed),
                                              SVC(C=10.0, probability=True, random_state=seed)))


def _touch_logreg(seed: int, fast: bool):
    """Standardised touch embeddings → logistic regression, posteriors multiplied over the touches of a case."""
    return TouchSequenceProduct(make_pipeline(StandardScaler(), LogisticRegression(C=0.05, max_iter=3000,
                                                                                   random_state=seed)))


def _touch_cnn(seed: int, fast: bool):
    """A small CNN on the 24 x 24 touch discs (the engine's early stopping on held-out training objects)."""
    from ..models.torch import VisualClassifier

    net = VisualClassifier(backbone="small", pretrained=False, max_epochs=2 if fast else 60, lr=1e-3,
                           batch_size=32, patience=10, validation_fraction=0.2, random_state=seed, device="cpu")
    return TouchSequenceProduct(make_pipeline(FunctionTransformer(_as_images), net))


def _as_images(X) -> np.ndarray:
    X = np.asarray(X, dtype=np.float32)
    X = (X - X.mean(axis=1, keepdims=True)) / (X.std(axis=1, keepdims=True) + 1e-6)
    return X.reshape(len(X), 1, TOUCH_PIXELS, TOUCH_PIXELS)


def _pipelines() -> dict[str, BenchmarkPipeline]:
    from ..fusion import PosteriorProductFusion, SequencePrefix, WeightedAverageFusion

    def corradi(name: str, m: int | None):
        def make(seed, fast):
            from ..reproductions.corradi2017 import make_pipelines

            return make_pipelines([m or 1], seed=seed)[name if m is None else f"{name}/{m}"]

        return make

    def fused(rule, vision: str, touch, m: int):
        def make(seed, fast):
            v = _vision(vision, seed) if vision else "drop"
            t = touch(seed, fast) if touch else "drop"
            return make_pipeline(SequencePrefix(m), rule([("vision", v), ("touch", t)]))

        return make

    pipes: dict[str, BenchmarkPipeline] = {
        "corradi_vision_bovw": BenchmarkPipeline(corradi("vision", None), "corradi", family="paper",
                                                 description="paper 002: SIFT bag of visual words → SVM"),
        "vision_effnet_logreg": BenchmarkPipeline(fused(PosteriorProductFusion, "effnet", None, 1), "effnet",
                                                  description="EfficientNet-Lite0 embeddings → logistic regression"),
        "vision_colour_svm": BenchmarkPipeline(fused(PosteriorProductFusion, "colour", None, 1), "colour",
                                               description="HSV colour histograms → SVM"),
    }
    for m in N_TOUCHES:
        pipes[f"corradi_touch/{m}"] = BenchmarkPipeline(
            corradi("touch", m), "zernike", family="paper",
            description=f"paper 002: Zernike moments → PCA → Gaussian kernel density, {m} touch(es)")
        pipes[f"touch_pixel_pca_svm/{m}"] = BenchmarkPipeline(
            fused(PosteriorProductFusion, "", _touch, m), "effnet",
            description=f"touch disc 24x24 pixels → PCA → SVM, posteriors multiplied over {m} touch(es)")
    for m in (1, 11):
        pipes[f"touch_effnet_logreg/{m}"] = BenchmarkPipeline(
            fused(PosteriorProductFusion, "", _touch_logreg, m), "touch_effnet",
            description=f"EfficientNet-Lite0 embeddings of the touch disc → logistic regression, {m} touch(es)")
        pipes[f"product_effnet_both/{m}"] = BenchmarkPipeline(
            fused(PosteriorProductFusion, "effnet", _touch_logreg, m), "touch_effnet", family="fusion",
            description=f"posterior product of EfficientNet vision and EfficientNet touch, {m} touch(es)")
    for m in (1, 11):
        pipes[f"deep_late_effnet_pixels/{m}"] = BenchmarkPipeline(
            lambda seed, fast, m=m: make_pipeline(SequencePrefix(m), _deep_late(seed, fast)), "effnet",
            family="fusion", slow=True,
            description=f"deep late fusion (engine-trained) of EfficientNet vision and pixel touch, {m} touch(es)")
    pipes["touch_small_cnn/1"] = BenchmarkPipeline(fused(PosteriorProductFusion, "", _touch_cnn, 1), "effnet",
                                                   family="neural", description="small CNN on one touch disc")
    pipes["touch_small_cnn/11"] = BenchmarkPipeline(fused(PosteriorProductFusion, "", _touch_cnn, 11), "effnet",
                                                    family="neural", slow=True,
                                                    description="small CNN, posteriors multiplied over 11 touches")
    for m in (1, 11):
        pipes[f"corradi_product/{m}"] = BenchmarkPipeline(
            corradi("product", m), "corradi", family="paper",
            description=f"paper 002: posterior product of BoVW vision and Zernike touch, {m} touch(es)")
        pipes[f"product_effnet_pixels/{m}"] = BenchmarkPipeline(
            fused(PosteriorProductFusion, "effnet", _touch, m), "effnet", family="fusion",
            description=f"posterior product of EfficientNet vision and pixel touch, {m} touch(es)")
        pipes[f"average_effnet_pixels/{m}"] = BenchmarkPipeline(
            fused(WeightedAverageFusion, "effnet", _touch, m), "effnet", family="fusion",
            description=f"weighted average of the same posteriors, {m} touch(es)")
    return pipes


_TASKS = [
    BenchmarkTask(
        "vt60/category", "vt60/category", _setup("class"), _pipelines(), metric="accuracy",
        protocol="leave one instance of every class out (6 folds; every photo of a held-out object tested with "
        "all its touches)", description="the class of an unseen instance from one photo and 1, 5 or 11 touches"),
    BenchmarkTask(
        "vt60/instance", "vt60/instance", _setup("instance"), _pipelines(), metric="accuracy",
        protocol="within object, 10 objects at a time (paper 002's setting; object_overlap by design)",
        description="which instance: new photos and touches of known objects"),
]

for _task in _TASKS:
    register_benchmark_task(_task)
