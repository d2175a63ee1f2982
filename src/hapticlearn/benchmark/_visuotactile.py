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

from typing import Any

import numpy as np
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


def _features(key: str, seed: int, trials=None, baseline=None) -> dict[str, Any]:
    """Every label-free input: Zernike + SIFT (paper 002), touch pixels, photo embeddings and colour histograms."""
    from threadpoolctl import threadpool_limits

    from ..features import ColourHistogram
    from ..models.torch import EfficientNetEmbedding
    from ..preprocessing import TouchDisc
    from ..reproductions.corradi2017 import CROP, _features

    with threadpool_limits(1):
        corradi = _features(trials, baseline, seed)
    photos = [trials.object_image(o, v) for o, v in corradi["keys"]]
    discs = TouchDisc(baseline=baseline, crop=CROP, size=TOUCH_PIXELS, image="tactile").transform(trials)
    return {
        "corradi": corradi,
        "pixels": np.asarray(discs, dtype=float).reshape(len(trials), -1),
        "effnet": EfficientNetEmbedding(batch_size=16).fit_transform(photos),
        "colour": ColourHistogram(n_bins=8, colour_space="hsv").fit_transform(photos),
    }


def _setup(task: str):
    def setup(data_home, fast: bool, seed: int, memory) -> BenchmarkSetup:
        from .. import MultimodalArrays
        from ..reproductions.corradi2017 import make_data

        trials, baseline = _load(data_home, fast)
        compute = memory.cache(_features, ignore=["trials", "baseline"]) if memory is not None else _features
        feats = compute(f"vt60 fast={fast} n={len(trials)}", seed, trials=trials, baseline=baseline)
        cfg = _settings(fast)
        kw = {"n_train": cfg["n_train"], "n_repeats": cfg["n_repeats"], "seed": seed}
        corradi = feats["corradi"]
        data, blotted, protocol = make_data(trials, corradi, task, **kw)
        inputs: dict[str, Any] = {"corradi": data.X, "corradi_blotted": blotted}
        for name in ("effnet", "colour"):
            modern = {"touch": feats["pixels"], "keys": corradi["keys"], "sift": list(feats[name]),
                      "blotted": list(feats[name])}
            other, _, _ = make_data(trials, modern, task, **kw)
            if not np.array_equal(other.trial_ids, data.trial_ids):  # same seed, same cases: checked, not assumed
                raise RuntimeError(f"VT60 {task}: the {name} cases differ from the corradi cases")
            inputs[name] = other.X if name == "effnet" else MultimodalArrays(
                {"vision": other.X["vision"], "touch": inputs["effnet"]["touch"]})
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


def _touch(seed: int, fast: bool):
    """Pixel PCA + SVM on one touch disc (probabilities accumulated over the touches of a case by the fusion)."""
    return make_pipeline(StandardScaler(), PCA(20 if fast else 50, random_state=seed),
                         SVC(C=10.0, probability=True, random_state=seed))


def _touch_cnn(seed: int, fast: bool):
    """A small CNN on the 24 x 24 touch discs (the engine's early stopping on held-out training objects)."""
    from ..models.torch import VisualClassifier

    net = VisualClassifier(backbone="small", pretrained=False, max_epochs=2 if fast else 60, lr=1e-3,
                           batch_size=32, patience=10, validation_fraction=0.2, random_state=seed, device="cpu")
    return make_pipeline(FunctionTransformer(_as_images), net)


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
            corradi("touch", m), "corradi", family="paper",
            description=f"paper 002: Zernike moments → PCA → Gaussian kernel density, {m} touch(es)")
        pipes[f"touch_pixel_pca_svm/{m}"] = BenchmarkPipeline(
            fused(PosteriorProductFusion, "", _touch, m), "effnet",
            description=f"touch disc 24x24 pixels → PCA → SVM, posteriors multiplied over {m} touch(es)")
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
