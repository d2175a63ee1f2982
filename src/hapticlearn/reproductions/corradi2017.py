"""Corradi, Hall & Iravani (2017), "Object recognition combining vision and touch", on VT60.

``hapticlearn reproduce corradi2017 [--data PATH] [--fast] --out DIR``

Two experiments of the paper, for object-instance recognition (the paper's setting: 10 objects,
here one instance of each VT60 class) and for class recognition with the test instance held out
(which VT60's six instances per class allow and the paper could not do):

1. accuracy versus the number of touches at test for touch, vision and the three fusions
   (posterior product, weighted average, concatenation + L0.1 nearest neighbour), with unaltered
   and blotted photos, over repeated random simulations (paper Fig. 7);
2. learning efficiency: a fixed total training budget split between photos and touches in every
   proportion (paper Fig. 8), with the best split per budget.

Pipeline (paper 002): touch = optical tactile image minus the sensor's calibration frame, cropped
to the dome disc, Zernike moment magnitudes (degree 15) → PCA 20 → :class:`CorradiTouchClassifier`;
vision = greyscale photo, SIFT (SURF is not in the free OpenCV build) bag of 100 visual words whose
k-means dictionary is fit on photos of *other* objects → :class:`CorradiVisionClassifier`.

Protocol details that the paper leaves open, and what is done here
------------------------------------------------------------------
* Instance sets: simulation ``s`` uses the 10 objects of instance ``s mod 6`` (one per class); its
  visual dictionary is fit on the photos of the other 50 objects (a "separate set of images").
  Class recognition holds out instance ``k`` of every class and trains on the other five; the
  dictionary is the same (fit on training objects only), so no test photo shapes the words.
* Per object, 6 photos and 6 touches train (the paper's 60 + 60 for 10 objects); the remaining 4
  photos are tested, each paired with a random ordering of the 5 remaining touches of the same
  object (VT60's subset has 11 touches per object, so at most 5 at test; the paper used up to 15).
* Blotting (random black discs over 20 % of the pixels, seeded) is applied to test photos only
  ("blotched images at test time"); a fixed number of blotted variants per photo is precomputed
  and each test drawn at random among them.
* Confidence intervals are 95 % t-intervals over simulations. Simulations reuse the same images,
  so they are not independent draws of data: the intervals describe the split-to-split variation,
  not the uncertainty about new objects.
"""

from __future__ import annotations

import resource
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin

from ..utils import logger, progress, run_record, write_json
from ._registry import check_out_dir, register

__all__ = ["PUBLISHED", "run"]

#: Figures published in the paper (text of the results section, 10 objects, 60 + 60 training samples).
PUBLISHED = {
    "vision_unaltered": 0.86,
    "vision_blotted": 0.50,
    "touch_1": 0.43,
    "fusion_above_either_modality": True,
    "best_fusion": "product",
    "source": "Corradi et al. 2017, section 'Uni-modal and multi-modal recognition accuracy' (Fig. 7)",
}

#: Methods scored; ``*_loo`` use the touch model with its bandwidth chosen by leave-one-out on the training touches.
METHODS = ("touch", "vision", "product", "average", "concatenation", "touch_loo", "product_loo", "average_loo")
CONDITIONS = ("unaltered", "blotted")
TASKS = ("instance", "class")


@dataclass
class Config:
    """Settings of one run (``fast`` picks small values)."""

    n_simulations: int = 700
    n_simulations_efficiency: int = 50
    n_instances: int | None = None  # instances per class used (None: all)
    photos_per_object: int | None = None  # photos kept per object (None: all)
    touches_per_object: int | None = None
    n_train_photos: int = 6  # per object
    n_train_touches: int = 6  # per object
    n_blot_variants: int = 3
    blot_coverage: float = 0.2
    n_words: int = 100
    descriptor: str = "sift"
    max_keypoints: int = 500
    max_descriptors: int = 50_000
    zernike_degree: int = 15
    touch_size: int = 104  # the dome disc is resized to this many pixels across before the moments
    n_components: int = 20
    svm_C: float = 10.0
    svm_gamma: str | float = "scale"
    platt_cv: int | None = 3
    lp: float = 0.1
    efficiency_touches: tuple[int, ...] = (1, 3, 5)
    efficiency_fractions: int = 8  # splits n_v = round(B * j / fractions), j = 0..fractions
    efficiency_budgets: dict[str, tuple[int, ...]] = field(
        default_factory=lambda: {"instance": (10, 20, 40, 60, 80, 100, 120), "class": (20, 50, 100, 200, 300, 450, 600)}
    )
    sim_size: str = "default"  # size preset of hapticlearn.sim.simulate("vt")
    photo_size: int = 300  # photos are resized to this (the paper's 300 x 300) before the descriptors

    @classmethod
    def make(cls, fast: bool) -> Config:
        if not fast:
            return cls()
        return cls(
            n_simulations=6,
            n_simulations_efficiency=2,
            n_instances=3,
            photos_per_object=3,
            touches_per_object=5,
            n_train_photos=2,
            n_train_touches=2,
            n_blot_variants=1,
            max_keypoints=300,
            max_descriptors=5_000,
            efficiency_touches=(1, 3),
            efficiency_fractions=2,
            efficiency_budgets={"instance": (10, 20), "class": (20, 40)},
            sim_size="tiny",
        )


# --------------------------------------------------------------------------------------------------
# Data: images → features
# --------------------------------------------------------------------------------------------------


@dataclass
class Corpus:
    """Per-image features of one visuo-tactile corpus, with object, class and instance indices."""

    name: str
    object_ids: np.ndarray  # (n_objects,)
    object_class: np.ndarray  # (n_objects,) class index
    object_instance: np.ndarray  # (n_objects,) instance index within its class, 0..
    class_names: np.ndarray
    touch_features: np.ndarray  # (n_touches, n_zernike)
    touch_object: np.ndarray  # (n_touches,)
    photo_object: np.ndarray  # (n_photos,)
    photo_descriptors: list[np.ndarray]
    blotted_descriptors: list[list[np.ndarray]]  # [variant][photo]
    hist: dict[int, np.ndarray] = field(default_factory=dict)  # dictionary k → (n_photos, n_words)
    hist_blotted: dict[int, np.ndarray] = field(default_factory=dict)  # k → (n_variants, n_photos, n_words)
    timings: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def n_sets(self) -> int:
        return int(self.object_instance.max()) + 1


def _touch_disc(img: np.ndarray, baseline: np.ndarray | None, size: int, geometry) -> np.ndarray:
    import cv2

    img = np.asarray(img, dtype=np.float64)
    if img.ndim == 3:
        img = img.mean(axis=2)
    if baseline is not None and baseline.shape == img.shape:
        img = img - baseline
    if geometry is not None:
        (r0, r1), (c0, c1) = geometry
        img = img[r0:r1, c0:c1]
    else:
        side = min(img.shape)
        r0, c0 = (img.shape[0] - side) // 2, (img.shape[1] - side) // 2
        img = img[r0 : r0 + side, c0 : c0 + side]
    return cv2.resize(img, (size, size), interpolation=cv2.INTER_AREA)


def _object_table(ts) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    table = ts.objects
    objects = np.asarray([str(o) for o in table.index])
    category = table["category"].astype(str).to_numpy()
    class_names, object_class = np.unique(category, return_inverse=True)
    if "instance" in table.columns:
        key = table["instance"].to_numpy()
    else:
        key = objects
    instance = np.zeros(len(objects), dtype=int)
    for c in range(len(class_names)):
        rows = np.flatnonzero(object_class == c)
        order = rows[np.argsort(key[rows], kind="stable")]
        instance[order] = np.arange(len(order))
    return objects, object_class, instance, class_names


def extract_corpus(ts, cfg: Config, *, name: str, baseline=None, geometry=None, seed: int = 0) -> Corpus:
    """Compute Zernike moments of every touch and keypoint descriptors of every (blotted) photo."""
    import cv2

    from ..features._bovw import keypoint_descriptors
    from ..features._zernike import ZernikeMoments
    from ..preprocessing._images import Blot

    objects, object_class, instance, class_names = _object_table(ts)
    n_inst_common = min(np.bincount(object_class))
    n_inst = n_inst_common if cfg.n_instances is None else min(cfg.n_instances, n_inst_common)
    keep_obj = instance < n_inst
    index_of = {o: i for i, o in enumerate(objects[keep_obj])}
    objects, object_class, instance = objects[keep_obj], object_class[keep_obj], instance[keep_obj]

    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    groups = np.asarray([str(g) for g in ts.groups])
    touch_rows: list[int] = []
    for obj in objects:
        rows = np.flatnonzero(groups == obj)
        if cfg.touches_per_object is not None:
            rows = rows[: cfg.touches_per_object]
        touch_rows.extend(rows.tolist())
    trials = [ts[int(i)] for i in touch_rows]
    discs = np.stack([_touch_disc(t.image("tactile"), baseline, cfg.touch_size, geometry) for t in trials])
    touch_object = np.asarray([index_of[str(t.object_id)] for t in trials])
    timings["touch_read_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    touch_features = ZernikeMoments(degree=cfg.zernike_degree).fit_transform(discs)
    timings["zernike_s"] = time.perf_counter() - t0
    timings["zernike_per_image_ms"] = 1e3 * timings["zernike_s"] / max(1, len(discs))

    t0 = time.perf_counter()
    photos, photo_object = [], []
    for obj in objects:
        views = list(ts.object_images.get(obj, {}))
        if cfg.photos_per_object is not None:
            views = views[: cfg.photos_per_object]
        for view in views:
            photo = np.asarray(ts.object_image(obj, view))
            if photo.shape[:2] != (cfg.photo_size, cfg.photo_size):
                photo = cv2.resize(photo, (cfg.photo_size, cfg.photo_size), interpolation=cv2.INTER_LINEAR)
            photos.append(photo)
            photo_object.append(index_of[obj])
    photo_object = np.asarray(photo_object)
    descriptors = [keypoint_descriptors(p, cfg.descriptor, cfg.max_keypoints) for p in photos]
    timings["photo_descriptors_s"] = time.perf_counter() - t0
    timings["descriptors_per_image_ms"] = 1e3 * timings["photo_descriptors_s"] / max(1, len(photos))
    t0 = time.perf_counter()
    blotted = []
    for v in range(cfg.n_blot_variants):
        imgs = Blot(coverage=cfg.blot_coverage, random_state=seed * 1000 + v).transform(photos)
        blotted.append([keypoint_descriptors(p, cfg.descriptor, cfg.max_keypoints) for p in imgs])
    timings["blotted_descriptors_s"] = time.perf_counter() - t0
    corpus = Corpus(
        name=name,
        object_ids=objects,
        object_class=object_class,
        object_instance=instance,
        class_names=class_names,
        touch_features=touch_features,
        touch_object=touch_object,
        photo_object=photo_object,
        photo_descriptors=descriptors,
        blotted_descriptors=blotted,
        timings=timings,
    )
    _fit_dictionaries(corpus, cfg, seed)
    return corpus


def _fit_dictionaries(corpus: Corpus, cfg: Config, seed: int) -> None:
    """Dictionary ``k`` is fit on photos of objects of every instance but ``k``; histograms of all photos."""
    from sklearn.cluster import KMeans

    from ..features._bovw import word_histograms

    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    photo_instance = corpus.object_instance[corpus.photo_object]

    for k in range(corpus.n_sets):
        desc = [d for d, inst in zip(corpus.photo_descriptors, photo_instance) if inst != k and len(d)]
        desc = np.concatenate(desc)
        if len(desc) > cfg.max_descriptors:
            desc = desc[np.sort(rng.choice(len(desc), cfg.max_descriptors, replace=False))]
        kmeans = KMeans(n_clusters=cfg.n_words, n_init=1, random_state=int(rng.integers(2**31 - 1))).fit(desc)
        corpus.hist[k] = word_histograms(kmeans, corpus.photo_descriptors)
        corpus.hist_blotted[k] = np.stack([word_histograms(kmeans, var) for var in corpus.blotted_descriptors])
    corpus.timings["dictionaries_s"] = time.perf_counter() - t0


# --------------------------------------------------------------------------------------------------
# One simulation: fit the models on a training split, score every method on the test pairs
# --------------------------------------------------------------------------------------------------


class _Memo(ClassifierMixin, BaseEstimator):
    """A fitted classifier whose predictions are cached by input content: in one simulation the
    same test touches go through the touch model once, however many fusions use it."""

    def __init__(self, est):
        self.est = est
        self.classes_ = est.classes_
        self.n_train_samples_ = est.n_train_samples_
        self._cache: dict[tuple, Any] = {}

    def fit(self, X, y):  # pragma: no cover - never refitted; present so it passes as an estimator
        raise RuntimeError("_Memo wraps a fitted estimator")

    @staticmethod
    def _key(X, *extra) -> tuple:
        import hashlib

        A = np.ascontiguousarray(X, dtype=float)
        return (A.shape, hashlib.blake2b(A.view(np.uint8), digest_size=16).hexdigest(), *extra)

    def predict_proba(self, X):
        key = self._key(X, "p")
        if key not in self._cache:
            self._cache[key] = self.est.predict_proba(X)
        return self._cache[key]

    def predict(self, X):
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]

    def staged_predict_proba(self, X, max_touches=None):
        key = self._key(X, "s", max_touches)
        if key not in self._cache:
            self._cache[key] = list(self.est.staged_predict_proba(X, max_touches))
        return iter(self._cache[key])


def _fit_models(corpus: Corpus, cfg: Config, k: int, labels_of_object, tr_p, tr_t, seed: int) -> dict[str, Any]:
    """Vision, both touch models (paper bandwidth and leave-one-out bandwidth) and the fusions."""
    from sklearn.decomposition import PCA

    from ..fusion import ConcatenationNNFusion, PosteriorProductFusion, WeightedAverageFusion
    from ..models import CorradiTouchClassifier, CorradiVisionClassifier

    Hv = corpus.hist[k][tr_p] if len(tr_p) else None
    yv = labels_of_object[corpus.photo_object[tr_p]]
    Zt = corpus.touch_features[tr_t] if len(tr_t) else None
    yt = labels_of_object[corpus.touch_object[tr_t]]
    models: dict[str, Any] = {"vision": None, "touch": None, "touch_loo": None}
    if Hv is not None:
        models["vision"] = _Memo(
            CorradiVisionClassifier(C=cfg.svm_C, gamma=cfg.svm_gamma, platt_cv=cfg.platt_cv, random_state=seed).fit(
                Hv, yv
            )
        )
    if Zt is not None:
        models["touch"] = _Memo(CorradiTouchClassifier(n_components=cfg.n_components).fit(Zt, yt))
        models["touch_loo"] = _Memo(CorradiTouchClassifier(n_components=cfg.n_components, bandwidth="loo").fit(Zt, yt))
    for suffix, touch in (("", models["touch"]), ("_loo", models["touch_loo"])):
        fitted = [(n, e) for n, e in (("vision", models["vision"]), ("touch", touch)) if e is not None]
        models["product" + suffix] = PosteriorProductFusion(fitted, prefit=True).fit()
        models["average" + suffix] = WeightedAverageFusion(fitted, prefit=True).fit()
    n_pca = max(1, min(cfg.n_components, len(tr_t) - 1, corpus.touch_features.shape[1]))
    models["concatenation"] = ConcatenationNNFusion(
        [("vision", "passthrough"), ("touch", PCA(n_components=n_pca))], p=cfg.lp
    ).fit({"vision": Hv, "touch": Zt}, {"vision": yv, "touch": yt})
    return models


def _score(corpus, models, k, labels_of_object, te_p, te_seq, ms, rng) -> dict[str, dict[str, np.ndarray]]:
    """Accuracy per condition and method for each number of touches in ``ms`` (NaN where a method is undefined)."""
    y = labels_of_object[corpus.photo_object[te_p]]
    T = corpus.touch_features[te_seq]  # (n_test, M, d)
    m_max = max(ms)
    pick = np.asarray(ms) - 1

    def staged_acc(stages, classes) -> np.ndarray:
        acc = np.array([np.mean(classes[np.argmax(P, axis=1)] == y) for P in stages])
        acc = np.concatenate([acc, np.full(max(0, m_max - len(acc)), acc[-1])])  # no further touches: unchanged
        return acc[pick]

    touch_acc = {}
    for name in ("touch", "touch_loo"):
        est = models[name]
        touch_acc[name] = (
            np.full(len(ms), np.nan) if est is None else staged_acc(est.staged_predict_proba(T, m_max), est.classes_)
        )
    out: dict[str, dict[str, np.ndarray]] = {}
    for cond in CONDITIONS:
        if cond == "unaltered":
            V = corpus.hist[k][te_p]
        else:
            variant = rng.integers(corpus.hist_blotted[k].shape[0], size=len(te_p))
            V = corpus.hist_blotted[k][variant, te_p]
        res = dict(touch_acc)
        vision = models["vision"]
        res["vision"] = np.full(len(ms), np.nan if vision is None else np.mean(vision.predict(V) == y))
        X = {"vision": V, "touch": T[:, :m_max]}
        for name in ("product", "average", "product_loo", "average_loo"):
            est = models[name]
            res[name] = staged_acc(est.staged_predict_proba(X, m_max), est.classes_)
        concat = models["concatenation"]
        res["concatenation"] = staged_acc(concat.staged_decision_function(X, m_max), concat.classes_)
        out[cond] = res
    return out


def _split_object(rows: np.ndarray, n_train: int, rng) -> tuple[np.ndarray, np.ndarray]:
    rows = rng.permutation(rows)
    return rows[:n_train], rows[n_train:]


def _task_split(corpus: Corpus, cfg: Config, task: str, k: int, rng):
    """Training pools, test photos and their touch sequences for instance set / held-out instance ``k``."""
    if task == "instance":
        train_objects = test_objects = np.flatnonzero(corpus.object_instance == k)
        labels_of_object = np.arange(len(corpus.object_ids))
    else:
        train_objects = np.flatnonzero(corpus.object_instance != k)
        test_objects = np.flatnonzero(corpus.object_instance == k)
        labels_of_object = corpus.object_class
    pool_p, pool_t, te_p, te_t = {}, {}, [], {}
    for obj in train_objects:
        photos = np.flatnonzero(corpus.photo_object == obj)
        touches = np.flatnonzero(corpus.touch_object == obj)
        if task == "instance":
            pool_p[obj], test_photos = _split_object(photos, cfg.n_train_photos, rng)
            pool_t[obj], te_t[obj] = _split_object(touches, cfg.n_train_touches, rng)
            te_p.extend(test_photos.tolist())
        else:
            pool_p[obj], _ = _split_object(photos, cfg.n_train_photos, rng)
            pool_t[obj], _ = _split_object(touches, cfg.n_train_touches, rng)
    if task == "class":
        for obj in test_objects:
            te_p.extend(np.flatnonzero(corpus.photo_object == obj).tolist())
            te_t[obj] = np.flatnonzero(corpus.touch_object == obj)
    te_p = np.asarray(te_p)
    M = min(len(v) for v in te_t.values())
    te_seq = np.stack([rng.permutation(te_t[corpus.photo_object[p]])[:M] for p in te_p])
    return labels_of_object, pool_p, pool_t, te_p, te_seq


def _balanced_draw(pools: dict[int, np.ndarray], n_total: int, rng) -> np.ndarray:
    """``n_total`` samples spread as evenly as possible over the objects (random objects get the remainder)."""
    objs = list(pools)
    base, extra = divmod(n_total, len(objs))
    lucky = set(rng.choice(len(objs), size=extra, replace=False).tolist()) if extra else set()
    out = []
    for i, obj in enumerate(objs):
        n = base + (i in lucky)
        if n > len(pools[obj]):
            raise ValueError(f"budget {n_total} needs {n} samples of an object whose pool has {len(pools[obj])}")
        out.extend(rng.permutation(pools[obj])[:n].tolist())
    return np.asarray(out, dtype=int)


def _ci(values: np.ndarray) -> dict[str, Any]:
    from scipy import stats

    v = np.asarray(values, dtype=float)
    v = v[~np.isnan(v)]
    if not len(v):
        return {"mean": None, "ci95": [None, None], "n": 0}
    mean = float(v.mean())
    if len(v) < 2:
        return {"mean": mean, "ci95": [mean, mean], "n": 1}
    half = float(stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / np.sqrt(len(v)))
    return {"mean": mean, "ci95": [mean - half, mean + half], "n": int(len(v))}


def accuracy_vs_touches(corpus: Corpus, cfg: Config, task: str, seed: int) -> dict[str, Any]:
    """Experiment 1: every method's accuracy for 1..M touches at test, over ``cfg.n_simulations`` splits."""
    rng = np.random.default_rng([seed, 1, TASKS.index(task)])
    acc: dict[str, dict[str, list[np.ndarray]]] = {c: {m: [] for m in METHODS} for c in CONDITIONS}
    ms = None
    t0 = time.perf_counter()
    for s in progress(range(cfg.n_simulations), desc=f"{corpus.name} {task}: accuracy vs touches"):
        k = s % corpus.n_sets
        labels, pool_p, pool_t, te_p, te_seq = _task_split(corpus, cfg, task, k, rng)
        tr_p = np.concatenate(list(pool_p.values()))
        tr_t = np.concatenate(list(pool_t.values()))
        ms = list(range(1, te_seq.shape[1] + 1)) if ms is None else ms[: te_seq.shape[1]]
        models = _fit_models(corpus, cfg, k, labels, tr_p, tr_t, seed=int(rng.integers(2**31 - 1)))
        scores = _score(corpus, models, k, labels, te_p, te_seq, ms, rng)
        for cond in CONDITIONS:
            for m in METHODS:
                acc[cond][m].append(scores[cond][m][: len(ms)])
    elapsed = time.perf_counter() - t0
    out: dict[str, Any] = {
        "n_touches": ms,
        "n_simulations": cfg.n_simulations,
        "n_train_per_object": {"photos": cfg.n_train_photos, "touches": cfg.n_train_touches},
        "wall_time_s": elapsed,
        "seconds_per_simulation": elapsed / max(1, cfg.n_simulations),
    }
    for cond in CONDITIONS:
        out[cond] = {}
        for m in METHODS:
            A = np.stack([a[: len(ms)] for a in acc[cond][m]])
            out[cond][m] = [_ci(A[:, j]) for j in range(len(ms))]
    return out


def learning_efficiency(corpus: Corpus, cfg: Config, task: str, seed: int) -> dict[str, Any]:
    """Experiment 2: a total budget of training samples split between photos and touches (paper Fig. 8)."""
    rng = np.random.default_rng([seed, 2, TASKS.index(task)])
    budgets = cfg.efficiency_budgets[task]
    n_train_objects = len(np.flatnonzero(corpus.object_instance == 0))
    if task == "class":
        n_train_objects = int((corpus.object_instance != 0).sum())
    cap_v, cap_t = n_train_objects * cfg.n_train_photos, n_train_objects * cfg.n_train_touches
    splits = []
    for B in budgets:
        for n_v in sorted({int(round(B * j / cfg.efficiency_fractions)) for j in range(cfg.efficiency_fractions + 1)}):
            if n_v <= cap_v and B - n_v <= cap_t:
                splits.append((B, n_v))
    raw: dict[tuple[int, int], dict[str, dict[str, list[np.ndarray]]]] = {
        sp: {c: {m: [] for m in METHODS} for c in CONDITIONS} for sp in splits
    }
    ms = list(cfg.efficiency_touches)
    t0 = time.perf_counter()
    for s in progress(range(cfg.n_simulations_efficiency), desc=f"{corpus.name} {task}: learning efficiency"):
        k = s % corpus.n_sets
        labels, pool_p, pool_t, te_p, te_seq = _task_split(corpus, cfg, task, k, rng)
        ms_here = [m for m in ms if m <= te_seq.shape[1]]
        for B, n_v in splits:
            tr_p = _balanced_draw(pool_p, n_v, rng) if n_v else np.empty(0, dtype=int)
            tr_t = _balanced_draw(pool_t, B - n_v, rng) if B - n_v else np.empty(0, dtype=int)
            if len(tr_t) == 1:  # one touch gives no covariance; the touch model needs two
                continue
            models = _fit_models(corpus, cfg, k, labels, tr_p, tr_t, seed=int(rng.integers(2**31 - 1)))
            scores = _score(corpus, models, k, labels, te_p, te_seq, ms_here, rng)
            for cond in CONDITIONS:
                for m in METHODS:
                    raw[(B, n_v)][cond][m].append(scores[cond][m])
    ms = ms_here
    table = []
    for (B, n_v), res in raw.items():
        for cond in CONDITIONS:
            for method in METHODS:
                if not res[cond][method]:
                    continue
                A = np.stack(res[cond][method])
                for j, m in enumerate(ms):
                    stats = _ci(A[:, j])
                    if stats["mean"] is None:
                        continue
                    table.append(
                        {"budget": B, "n_photos": n_v, "n_touches_train": B - n_v, "condition": cond}
                        | {"method": method, "n_touches_test": m}
                        | stats
                    )
    best = []
    for B in budgets:
        for cond in CONDITIONS:
            for m in ms:
                for method in METHODS:
                    rows = [
                        r
                        for r in table
                        if r["budget"] == B
                        and r["condition"] == cond
                        and r["n_touches_test"] == m
                        and r["method"] == method
                    ]
                    if method == "vision":
                        rows = [r for r in rows if r["n_touches_train"] == 0]
                    elif method.startswith("touch"):
                        rows = [r for r in rows if r["n_photos"] == 0]
                    else:
                        rows = [r for r in rows if r["n_photos"] > 0 and r["n_touches_train"] > 0]
                    if rows:
                        r = max(rows, key=lambda r: r["mean"])
                        best.append(
                            {"budget": B, "condition": cond, "n_touches_test": m, "method": method}
                            | {"best_n_photos": r["n_photos"], "mean": r["mean"], "ci95": r["ci95"]}
                        )
    return {
        "budgets": list(budgets),
        "n_touches_test": ms,
        "n_simulations": cfg.n_simulations_efficiency,
        "caps": {"photos": cap_v, "touches": cap_t},
        "wall_time_s": time.perf_counter() - t0,
        "splits": table,
        "best_split": best,
        "note": "best_split picks the split with the highest mean test accuracy (as reading the paper's figure); "
        "it is an oracle choice, optimistic for the fusions.",
    }


# --------------------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------------------

_COLOURS = {"touch": "tab:blue", "vision": "tab:orange", "product": "tab:green", "average": "tab:red"}
_COLOURS["concatenation"] = "tab:purple"
_COLOURS.update({"touch_loo": "tab:blue", "product_loo": "tab:green", "average_loo": "tab:red"})


def _style(method: str) -> str:
    return "--" if method.endswith("_loo") else "-"


def _plot_touches(result: dict, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(6, 7), sharex=True)
    ms = result["n_touches"]
    for ax, cond in zip(axes, ("blotted", "unaltered")):
        for method in METHODS:
            rows = result[cond][method]
            mean = np.array([r["mean"] if r["mean"] is not None else np.nan for r in rows])
            lo = np.array([r["ci95"][0] if r["ci95"][0] is not None else np.nan for r in rows])
            hi = np.array([r["ci95"][1] if r["ci95"][1] is not None else np.nan for r in rows])
            ax.plot(ms, mean, _style(method) + "o", ms=3, color=_COLOURS[method], label=method)
            ax.fill_between(ms, lo, hi, color=_COLOURS[method], alpha=0.15)
        paper_vision = PUBLISHED["vision_blotted" if cond == "blotted" else "vision_unaltered"]
        ax.axhline(paper_vision, color=_COLOURS["vision"], ls=":", lw=1, label="paper: vision")
        ax.plot([1], [PUBLISHED["touch_1"]], "x", color=_COLOURS["touch"], label="paper: 1 touch")
        ax.set_title(f"{title}: {cond} photos")
        ax.set_ylabel("accuracy")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("number of touches at test")
    axes[0].legend(fontsize=7, ncol=2, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _plot_efficiency(result: dict, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ms = result["n_touches_test"]
    fig, axes = plt.subplots(2, len(ms), figsize=(4 * len(ms), 7), sharey=True, squeeze=False)
    for i, cond in enumerate(("blotted", "unaltered")):
        for j, m in enumerate(ms):
            ax = axes[i, j]
            for method in METHODS:
                rows = [
                    r
                    for r in result["best_split"]
                    if r["condition"] == cond and r["n_touches_test"] == m and r["method"] == method
                ]
                if not rows:
                    continue
                label = method if method in ("touch", "touch_loo", "vision") else f"{method} (best split)"
                xs, ys = [r["budget"] for r in rows], [r["mean"] for r in rows]
                ax.plot(xs, ys, _style(method) + "o", ms=3, color=_COLOURS[method], label=label)
            ax.set_title(f"{cond}, {m} touch(es) at test", fontsize=9)
            ax.set_xlabel("total training samples (photos + touches)")
            ax.grid(alpha=0.3)
        axes[i, 0].set_ylabel("accuracy")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# --------------------------------------------------------------------------------------------------
# Data sources and the run
# --------------------------------------------------------------------------------------------------


def _real_vt60(data: Path | None):
    from ..datasets import load_vt60, load_vt60_baseline
    from ..datasets._base import dataset_path

    name = "vt60-visuotactile"
    candidates = []
    if data is not None:
        data = Path(data)
        candidates.append(data.parent if (data / "touch").is_dir() else data)
    else:
        candidates.append(None)  # the data home
        candidates.append(Path(__file__).resolve().parents[4] / "shared" / "datasets")
    errors = []
    for home in candidates:
        try:
            dataset_path(name, data_home=home)
        except Exception as err:  # DatasetNotFoundError is a FileNotFoundError; keep the message
            errors.append(str(err).splitlines()[0])
            continue
        return load_vt60(data_home=home), load_vt60_baseline(data_home=home).astype(float)
    raise FileNotFoundError(f"VT60 not found ({'; '.join(errors)}); pass --data PATH/TO/{name}")


def _simulated_vt(cfg: Config, seed: int):
    try:
        from ..sim import simulate
    except ImportError:
        return None, "hapticlearn.sim.simulate is not available in this build"
    try:
        ts = simulate("vt", size=cfg.sim_size, random_state=seed, verbose=False)
    except Exception as err:  # the preset may be missing or take other arguments
        return None, f"simulate('vt') failed: {type(err).__name__}: {err}"
    return ts, None


def _summary(name: str, exp1: dict) -> dict[str, Any]:
    """Key numbers: every method with one touch at test, touch and the products with the most touches."""
    out = {}
    for task, res in exp1.items():
        m_max = res["n_touches"][-1]
        row = {}
        for cond in CONDITIONS:
            for method in METHODS:
                row[f"{cond}/{method}/1"] = res[cond][method][0]["mean"]
            for method in ("touch", "product", "product_loo"):
                row[f"{cond}/{method}/{m_max}"] = res[cond][method][-1]["mean"]
        out[f"{name}/{task}"] = {k: (round(v, 3) if isinstance(v, float) else v) for k, v in row.items()}
    return out


@register(
    "corradi2017",
    paper="002 (Corradi, Hall & Iravani 2017)",
    description="Visuo-tactile recognition from one photo and a few touches: touch, vision, posterior product, "
    "weighted average and L0.1 concatenation; accuracy vs touches and learning efficiency on VT60.",
    default_data="vt60-visuotactile",
)
def run(
    out_dir,
    *,
    data=None,
    fast: bool = False,
    seed: int = 0,
    overwrite: bool = False,
    n_simulations: int | None = None,
    n_simulations_efficiency: int | None = None,
    simulated: bool = True,
) -> dict[str, Any]:
    """Run both experiments on real VT60 (and on the simulated ``vt`` preset where available).

    Parameters
    ----------
    out_dir : path
        Results folder: ``results.json`` and the figures.
    data : path, optional
        The ``vt60-visuotactile`` folder (or the folder that holds it); ``"sim"`` runs only the
        simulated preset. Default: the data home, then ``../shared/datasets`` beside the repository.
    fast : bool
        Three instances per class, three photos and five touches per object, a few simulations.
    seed : int
    overwrite : bool
        Replace an existing ``results.json``.
    n_simulations, n_simulations_efficiency : int, optional
        Override the number of random splits of experiment 1 (default 700, the paper's) and of
        experiment 2 (default 50 per budget split; the paper used 700).
    simulated : bool, default=True
        Also run on the simulated ``vt`` preset (``hapticlearn.sim.simulate("vt")``; ``"tiny"``
        in fast mode), where it exists.
    """
    out_dir = check_out_dir(out_dir, overwrite=overwrite)
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = Config.make(fast)
    if n_simulations is not None:
        cfg.n_simulations = int(n_simulations)
    if n_simulations_efficiency is not None:
        cfg.n_simulations_efficiency = int(n_simulations_efficiency)
    t_start = time.perf_counter()
    corpora: list[Corpus] = []
    notes: list[str] = [
        "SURF (the paper's descriptor) is patented and not in the free OpenCV build; SIFT is used.",
        "VT60's subset has 11 touches per object: at most 5 test touches per photo in the instance task "
        "(6 train), 11 in the class task; the paper used up to 15 (Fig. 7) and 30 (Fig. 8).",
        "Instance recognition uses 10 objects at a time (one instance per class), as the paper's 10 objects; "
        "VT60's objects may not be the paper's (see the dataset PROVENANCE).",
    ]
    if data is None or str(data) != "sim":
        ts, baseline = _real_vt60(None if data is None else Path(data))
        geometry = ((9, 420), (9, 420))  # the dome disc: centre (214, 214), radius 205 (the source's crop)
        corpora.append(extract_corpus(ts, cfg, name="vt60", baseline=baseline, geometry=geometry, seed=seed))
    sim_ts, why = _simulated_vt(cfg, seed) if simulated or str(data) == "sim" else (None, "simulated=False")
    if sim_ts is not None:
        try:
            corpora.append(extract_corpus(sim_ts, cfg, name="sim-vt", seed=seed))
        except Exception as err:  # a preset without tactile images or photos
            notes.append(f"simulated 'vt' preset not usable: {type(err).__name__}: {err}")
    else:
        notes.append(f"simulated 'vt' preset skipped: {why}")
    if not corpora:
        raise ValueError("no data to run on: " + "; ".join(notes))

    results: dict[str, Any] = {"datasets": {}}
    figures = []
    for corpus in corpora:
        exp1, exp2 = {}, {}
        for task in TASKS:
            logger.info("corradi2017: %s, %s recognition", corpus.name, task)
            exp1[task] = accuracy_vs_touches(corpus, cfg, task, seed)
            exp2[task] = learning_efficiency(corpus, cfg, task, seed)
        results["datasets"][corpus.name] = {
            "n_objects": len(corpus.object_ids),
            "n_classes": len(corpus.class_names),
            "n_instances_per_class": corpus.n_sets,
            "n_touches": len(corpus.touch_features),
            "n_photos": len(corpus.photo_object),
            "feature_timings": corpus.timings,
            "accuracy_vs_touches": exp1,
            "learning_efficiency": exp2,
        }
        try:
            for task in TASKS:
                p1 = out_dir / f"{corpus.name}_{task}_accuracy_vs_touches.png"
                _plot_touches(exp1[task], p1, f"{corpus.name}, {task} recognition")
                p2 = out_dir / f"{corpus.name}_{task}_learning_efficiency.png"
                _plot_efficiency(exp2[task], p2, f"{corpus.name}, {task} recognition: learning efficiency")
                figures += [p1.name, p2.name]
        except ImportError:
            notes.append("matplotlib not installed: no figures (pip install 'hapticlearn[plot]')")

    summary: dict[str, Any] = {}
    for name, res in results["datasets"].items():
        summary.update(_summary(name, res["accuracy_vs_touches"]))
    summary["published"] = {k: v for k, v in PUBLISHED.items() if k != "source"}
    record = run_record(
        {k: v for k, v in cfg.__dict__.items()} | {"fast": fast, "data": None if data is None else str(data)}, seed
    )
    record.update(
        {
            "reproduction": "corradi2017",
            "published": PUBLISHED,
            "summary": summary,
            "notes": notes,
            "figures": figures,
            "wall_time_s": time.perf_counter() - t_start,
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        }
        | results
    )
    write_json(out_dir / "results.json", record, overwrite=overwrite)
    return record
