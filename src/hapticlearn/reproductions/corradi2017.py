"""Corradi, Hall & Iravani (2017), "Object recognition combining vision and touch", on the real VT60 subset.

``hapticlearn reproduce corradi2017 [--data PATH] [--fast] --out DIR``: paper 002's first experiment (section
"Uni-modal and multi-modal recognition accuracy", Fig. 7): touch, vision and the three fusions (posterior product,
weighted average, concatenation + L0.1 nearest neighbour) with 1, 5 and 11 touches at test, on unaltered and on
blotted photos, for instance recognition (the paper's setting: 10 objects at a time, one instance per class) and
for class recognition with the test instance held out (which VT60's six instances per class allow).

Optionally (``-O curve=[1, 3, 6, 9]``) also its second experiment, "Learning efficiency: accuracy versus number of
training samples" (Fig. 8): the instance task again, once per training budget ``b`` (one
:class:`~hapticlearn.evaluation.Evaluation` each, the splitter's ``n_train`` set to ``b`` photos and ``b`` touches
per object), with 1 touch at test, unaltered and blotted photos, into ``curve/<b>/``; a table of accuracy, CI,
chance and majority per budget and pipeline in ``results.json`` (``curve``) and ``learning_curve.png``.

Composition: touches are :class:`~hapticlearn.preprocessing.TouchDisc` → :class:`~hapticlearn.features.ZernikeMoments`
(degree 15) → :class:`~hapticlearn.models.CorradiTouchClassifier` (PCA 20 inside; paper bandwidth 1, and the bandwidth
chosen by leave-one-out, ``*_loo``); photos are SIFT descriptors (SURF is not in the free OpenCV build) →
:class:`~hapticlearn.features.BagOfVisualWords` (100 words, fitted on the training photos of every fold) →
:class:`~hapticlearn.models.CorradiVisionClassifier`; the fusions of :mod:`hapticlearn.fusion`. Every row of the
input is a training photo, a training touch, or a test case pairing one photo with a sequence of touches of the same
object (:meth:`TrialSet.sample_pairs`), so one :class:`~hapticlearn.evaluation.Evaluation` per task runs everything;
the number of touches at test is a pipeline step (:class:`~hapticlearn.fusion.SequencePrefix`).

Protocol choices the paper leaves open
--------------------------------------
* Instance task (:class:`~hapticlearn.model_selection.WithinSetCases`): fold ``k`` uses the 10 objects of instance
  ``k``; per object 6 photos and 6 touches train (the paper's 60 + 60), each of the 4 other photos is tested with a
  random ordering of the object's 5 remaining touches (VT60 has 11 per object, so at most 5 at test; the paper used
  up to 15). Which 5 touches are tested is drawn once per object (seeded); the photos are drawn per fold.
* Class task (:class:`~hapticlearn.model_selection.LeaveOneSetOutCases`): fold ``k`` holds out instance ``k`` of
  every class; 6 photos and 6 touches of each of the 50 other objects train; every photo of a held-out object is
  tested with a random ordering of all its 11 touches.
* Blotting (black discs over 20 % of the pixels, seeded) is applied to test photos only ("blotched images at test").
* Learning curve (Fig. 8): the paper fixes the *total* number of training samples (a fusion splits it between
  photos and touches); here every modality gets ``b`` samples per object, so uni-modal pipelines train on ``b`` and
  fusions on ``2 b`` per object (``train_per_object`` in the table: compare a fusion at ``b`` with a modality at
  ``2 b``). ``b`` must leave a photo and a touch per object to test (full: ``b`` <= 9; fast: ``b`` <= 2); the touch
  PCA keeps ``min(20, 10 b - 1)`` dimensions (10 training objects: 20 needs 21 touches).
* Numbers are means over folds with a bootstrap CI over test objects (``Results.summary``), beside the chance and
  majority baselines; the paper averages 700 simulations.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from ._registry import check_out_dir, register

__all__ = ["PUBLISHED", "make_data", "make_pipelines", "run"]

#: Paper 002, section "Uni-modal and multi-modal recognition accuracy" (Fig. 7), real data of its own 10 objects,
#: 60 + 60 training samples, instance recognition; it also states every fusion beats either modality, the product best.
PUBLISHED = {"vision": {"": 0.86}, "blotted/vision": {"": 0.50}, "touch/1": {"": 0.43}}
#: The task those figures are of (the reports set them beside this task's numbers only).
PUBLISHED_TASKS = ("vt60/instance",)
#: VT60's dome disc: centre (214, 214), radius 205 (the source's crop of its 480 x 640 touch images)
CROP = ((9, 420), (9, 420))
SETTINGS = {
    "full": {"instances": 6, "photos": 10, "touches": 11, "n_train": 6, "n_touches": (1, 5, 11), "n_repeats": 2},
    "fast": {"instances": 3, "photos": 3, "touches": 5, "n_train": 2, "n_touches": (1, 3), "n_repeats": 1},
}
TASKS = {"instance": "vt60/instance", "class": "vt60/category"}
#: The learning curve's pipelines (paper 002, Fig. 8): each modality and fusion with this many touches at test
CURVE_TOUCHES = 1


def _features(trials, baseline, seed: int) -> dict[str, Any]:
    """Zernike vectors of every touch disc and SIFT descriptors of every photo and of its blotted copy (stateless)."""
    from ..features import ZernikeMoments, keypoint_descriptors
    from ..preprocessing import Blot, TouchDisc
    from ..utils._logging import progress

    discs = TouchDisc(baseline=baseline, crop=CROP, image="tactile").transform(trials)
    keys = [(o, v) for o, views in trials.object_images.items() for v in views]
    photos = [trials.object_image(o, v) for o, v in keys]
    return {
        "touch": ZernikeMoments(degree=15).fit_transform(discs),
        "keys": keys,
        "sift": [keypoint_descriptors(p) for p in progress(photos, desc="SIFT descriptors")],
        "blotted": [keypoint_descriptors(p) for p in progress(Blot(coverage=0.2, random_state=seed).transform(photos),
                                                              desc="SIFT descriptors (blotted)")],
    }


def make_data(trials, feats: dict, task: str, *, n_train: int, n_repeats: int = 1, seed: int = 0):
    """TaskData (touch rows, photo rows, test cases), the input with blotted test photos, and the protocol."""
    from .. import MultimodalArrays
    from ..evaluation import TaskData
    from ..model_selection import LeaveOneSetOutCases, WithinSetCases

    rng = np.random.default_rng(seed)
    groups = np.asarray(trials.groups, dtype=object)
    if task == "instance":  # the touches tested: a seeded draw per object of all but n_train
        pool = np.zeros(len(trials), dtype=bool)
        for obj in np.unique(groups):
            rows = np.flatnonzero(groups == obj)
            pool[rng.permutation(rows)[n_train:]] = True
    else:
        pool = np.ones(len(trials), dtype=bool)
    m = int(np.bincount(np.unique(groups[pool], return_inverse=True)[1]).min())
    pairs = trials[pool].sample_pairs(m, random_state=seed)
    pairs["trials"] = [tuple(np.flatnonzero(pool)[list(t)]) for t in pairs["trials"]]
    n_t, n_p, n_rows = len(trials), len(feats["keys"]), len(trials) + 2 * len(feats["keys"])
    photo_at = {k: i for i, k in enumerate(feats["keys"])}
    photo_ids = [f"{o}/{v}" for o, v in feats["keys"]]
    tid = np.asarray(trials.trial_ids, dtype=object)
    touch = np.full((n_rows, m, feats["touch"].shape[1]), np.nan)
    touch[:n_t, 0] = feats["touch"]
    vision, blotted = np.empty(n_rows, dtype=object), np.empty(n_rows, dtype=object)
    vision[n_t : n_t + n_p] = blotted[n_t : n_t + n_p] = feats["sift"]
    units = [(t,) for t in tid] + [(p,) for p in photo_ids]
    for i, (obj, view, idx) in enumerate(pairs[["object_id", "view", "trials"]].itertuples(index=False)):
        r, j = n_t + n_p + i, photo_at[(obj, view)]
        touch[r, : len(idx)] = feats["touch"][list(idx)]
        vision[r], blotted[r] = feats["sift"][j], feats["blotted"][j]
        units.append((photo_ids[j], *tid[list(idx)]))
    obj_ids = np.r_[groups, [o for o, _ in feats["keys"]], pairs["object_id"].to_numpy()]
    table = trials.objects
    labels = obj_ids if task == "instance" else table.loc[obj_ids, "category"].to_numpy(dtype=object)
    trial_ids = np.r_[tid, photo_ids, ["+".join(u) for u in units[n_t + n_p :]]]
    sets = table.groupby("category")["instance"].rank(method="first").loc[obj_ids].to_numpy(dtype=int)
    data = TaskData(MultimodalArrays({"vision": vision, "touch": touch}), labels, np.unique(labels), obj_ids,
                    trial_ids, source=trials)
    splitter = WithinSetCases if task == "instance" else LeaveOneSetOutCases
    protocol = splitter(sets, n_train={"vision": n_train, "touch": n_train}, units=units, n_repeats=n_repeats,
                        random_state=seed)
    return data, MultimodalArrays({"vision": blotted, "touch": touch}), protocol


def make_pipelines(n_touches, *, seed: int = 0, memory=None, n_components: int = 20) -> dict[str, Any]:
    """Vision, touch (paper bandwidth and LOO) and the three fusions with ``m`` touches at test, for every ``m``.

    ``n_components``: PCA dimensions of the touch vectors (paper 20; fewer where fewer touches train).
    """
    from sklearn.decomposition import PCA
    from sklearn.pipeline import make_pipeline

    from ..features import BagOfVisualWords
    from ..fusion import ConcatenationNNFusion, PosteriorProductFusion, SequencePrefix, WeightedAverageFusion
    from ..models import CorradiTouchClassifier, CorradiVisionClassifier

    # the dictionary is fitted on each fold's training photos, once per fold for all pipelines (memory)
    words = make_pipeline(BagOfVisualWords(descriptor="precomputed", random_state=seed), "passthrough", memory=memory)
    vision = make_pipeline(words, CorradiVisionClassifier(C=10.0, platt_cv=3, random_state=seed))
    touches = {"": CorradiTouchClassifier(n_components=n_components),
               "_loo": CorradiTouchClassifier(bandwidth="loo")}
    pipes: dict[str, Any] = {"vision": PosteriorProductFusion([("vision", vision), ("touch", "drop")])}
    for m in n_touches:
        for suffix, touch in touches.items():
            rules = {
                f"touch{suffix}": PosteriorProductFusion([("vision", "drop"), ("touch", touch)]),
                f"product{suffix}": PosteriorProductFusion([("vision", vision), ("touch", touch)]),
                f"average{suffix}": WeightedAverageFusion([("vision", vision), ("touch", touch)]),
            }
            pipes.update({f"{name}/{m}": make_pipeline(SequencePrefix(m), rule) for name, rule in rules.items()})
        concat = ConcatenationNNFusion([("vision", words), ("touch", PCA(n_components))], p=0.1)
        pipes[f"concatenation/{m}"] = make_pipeline(SequencePrefix(m), concat)
    return pipes


def _learning_curve(trials, feats, budgets, out_dir: Path, cfg, seed: int, cache, overwrite: bool) -> dict:
    """Paper 002's second experiment ("Learning efficiency", Fig. 8): one instance-task Evaluation per budget."""
    from ..evaluation import Evaluation, get_task

    n_objects = trials.objects["category"].nunique()  # objects per instance set: one per class
    fused = ("product", "average", "concatenation")
    points: dict[str, Any] = {}
    for b in budgets:  # one Evaluation per training budget; the folds are the splitter's
        # PCA 20 as the paper, or fewer where fewer touches train (a full-rank covariance needs n_train - 1)
        n_comp = min(20, n_objects * b - 1)
        pipes = {n: p for n, p in make_pipelines([CURVE_TOUCHES], seed=seed, memory=cache,
                                                 n_components=n_comp).items() if "_loo" not in n}
        pipes |= {f"blotted/{n}": p for n, p in pipes.items() if not n.startswith("touch")}
        task_data, blotted, protocol = make_data(trials, feats, "instance", n_train=b, n_repeats=cfg["n_repeats"],
                                                 seed=seed)
        evaluation = Evaluation(get_task(TASKS["instance"]), protocol, scoring="accuracy",
                                out=out_dir / "curve" / str(b), random_state=seed, overwrite=overwrite,
                                data=task_data)
        results = evaluation.run(pipes, X={n: blotted for n in pipes if n.startswith("blotted/")})
        table = results.summary()
        points[str(b)] = {
            "folder": f"curve/{b}",
            "n_folds": len(results.manifest),
            "touch_pca": n_comp,
            "pipelines": {
                r.pipeline: {"mean": round(r.mean, 3), "ci95": [round(r.ci_low, 3), round(r.ci_high, 3)],
                             "train_per_object": 2 * b if any(f in r.pipeline for f in fused) else b}
                for r in table.itertuples() if r.pipeline not in ("chance", "majority")
            },
            **{base: round(float(table.loc[table["pipeline"] == base, "mean"].iloc[0]), 3)
               for base in ("chance", "majority")},
        }
    curve = {"task": TASKS["instance"], "budget": "training photos and touches per object (each modality)",
             "touches_at_test": CURVE_TOUCHES, "protocol": results.record["protocol"]["description"],
             "source": "paper 002, section 'Learning efficiency: accuracy versus number of training samples', Fig. 8",
             "points": points}
    curve["figure"] = _plot_curve(points, out_dir / "learning_curve.png")
    return curve


def _plot_curve(points: dict, path: Path) -> str | None:
    """Accuracy against training budget per pipeline, chance and majority lines (paper 002, Fig. 8), from
    :mod:`hapticlearn.plotting`; None without matplotlib."""
    try:
        from ..plotting import plot_learning_curve, save_figure
        from ..plotting._base import pyplot

        plt = pyplot()
    except ImportError:
        return None
    budgets = [int(b) for b in points]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True, layout="constrained")
    for ax, blotted in zip(axes, (False, True), strict=True):
        names = [n for n in next(iter(points.values()))["pipelines"] if n.startswith("blotted/") == blotted
                 or (blotted and n.startswith("touch"))]
        scores = {n: [points[str(b)]["pipelines"][n]["mean"] for b in budgets] for n in names}
        low = {n: [points[str(b)]["pipelines"][n]["ci95"][0] for b in budgets] for n in names}
        high = {n: [points[str(b)]["pipelines"][n]["ci95"][1] for b in budgets] for n in names}
        plot_learning_curve(budgets, scores, ax=ax, low=low, high=high,
                            chance=[points[str(b)]["chance"] for b in budgets],
                            majority=[points[str(b)]["majority"] for b in budgets],
                            xlabel="training samples per object and modality", ylabel="accuracy (VT60 instance task)",
                            title="blotted photos at test" if blotted else "unaltered photos")
    return save_figure(fig, path).name


@register(
    "corradi2017",
    paper="002 (Corradi, Hall & Iravani 2017)",
    description="Visuo-tactile recognition from one photo and a few touches: touch, vision, posterior product, "
    "weighted average and L0.1 concatenation with 1/5/11 touches, unaltered and blotted photos, on VT60.",
    default_data="vt60-visuotactile",
)
def run(out_dir, *, data=None, fast: bool = False, seed: int = 0, overwrite: bool = False,
        n_repeats: int | None = None, curve: list[int] | None = None) -> dict[str, Any]:
    """Run both tasks into ``out_dir/instance`` and ``out_dir/class`` (Results files) and ``out_dir/results.json``.

    ``data``: the ``vt60-visuotactile`` folder or the data home holding it (default ``$HAPTICLEARN_DATA``).
    ``fast``: instances 1-3 of every class, 3 photos and 5 touches per object, 2 of each to train, one rotation.
    ``n_repeats``: rotations over the six instance sets, each with fresh draws (default 2; fast 1).
    ``curve``: training photos and touches per object of the learning curve (paper 002, Fig. 8), e.g.
    ``[1, 3, 6, 9]``; one instance-task Evaluation per budget into ``out_dir/curve/<b>``; default none.
    """
    from threadpoolctl import threadpool_limits

    from ..datasets import load_vt60, load_vt60_baseline
    from ..evaluation import Evaluation, get_task
    from ..utils import run_record, write_json
    from ._neural_data import compare_published

    out_dir = check_out_dir(out_dir, overwrite=overwrite)
    cfg = {**SETTINGS["fast" if fast else "full"], **({} if n_repeats is None else {"n_repeats": int(n_repeats)})}
    home = None if data is None else Path(data)
    home = home.parent if home is not None and (home / "touch").is_dir() else home
    trials, baseline = load_vt60(data_home=home), load_vt60_baseline(data_home=home)
    sets = trials.objects.groupby("category")["instance"].rank(method="first")
    views = {o: list(v)[: cfg["photos"]] for o, v in trials.object_images.items()}
    keep = np.isin(trials.groups, sets.index[sets <= cfg["instances"]])
    keep &= trials.metadata.groupby("object_id").cumcount().to_numpy() < cfg["touches"]
    trials = trials[keep]
    budgets = sorted({int(b) for b in ([] if curve is None else ([curve] if np.isscalar(curve) else curve))})
    top = min(cfg["photos"], cfg["touches"]) - 1  # one photo and one touch per object left to test
    if budgets and not 1 <= budgets[0] <= budgets[-1] <= top:
        raise ValueError(f"curve budgets must be in [1, {top}] ({cfg['photos']} photos and {cfg['touches']} "
                         f"touches per object{' in fast mode' if fast else ''}), got {budgets}")
    trials.object_images = {o: {v: trials.object_images[o][v] for v in views[o]} for o in trials.object_images}
    record: dict[str, Any] = {"reproduction": "corradi2017", "tasks": {}, "summary": {}}
    # one BLAS/OpenMP thread: on a shared 2-core machine k-means ran 6x slower oversubscribed
    with threadpool_limits(1), tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter()
        feats = _features(trials, baseline, seed)
        timings = {"features_s": time.perf_counter() - t0}
        for name, task in TASKS.items():
            t0 = time.perf_counter()
            task_data, blotted, protocol = make_data(trials, feats, name, n_train=cfg["n_train"],
                                                     n_repeats=cfg["n_repeats"], seed=seed)
            m_max = task_data.X["touch"].shape[1]
            pipes = make_pipelines([m for m in cfg["n_touches"] if m <= m_max], seed=seed, memory=cache)
            pipes |= {f"blotted/{n}": p for n, p in pipes.items() if not n.startswith("touch")}
            evaluation = Evaluation(get_task(task), protocol, scoring="accuracy", out=out_dir / name,
                                    random_state=seed, overwrite=overwrite, data=task_data)
            results = evaluation.run(pipes, X={n: blotted for n in pipes if n.startswith("blotted/")})
            timings[f"{name}_s"] = time.perf_counter() - t0
            table = results.summary()
            record["summary"][name] = {
                r.pipeline: {"mean": round(r.mean, 3), "ci95": [round(r.ci_low, 3), round(r.ci_high, 3)]}
                for r in table.itertuples()
            }
            record["tasks"][name] = {"folder": name, "data": results.record["task"]["data"], "n_folds":
                                     len(results.manifest), "protocol": results.record["protocol"]["description"],
                                     "n_rows": len(task_data.groups), "touches_per_case": m_max}
            if name == "instance":
                record["published"] = compare_published(
                    results, "accuracy", PUBLISHED,
                    note="ours: real VT60 (SIFT, not SURF), instance task, mean over folds; published: the paper's "
                    "own 10 objects, 700 simulations (same kind of data and task, other objects and descriptor)",
                )
        if budgets:
            t0 = time.perf_counter()
            record["curve"] = _learning_curve(trials, feats, budgets, out_dir, cfg, seed, cache, overwrite)
            timings["curve_s"] = time.perf_counter() - t0
    record |= run_record({**cfg, "fast": fast, "curve": budgets or None,
                          "data": None if data is None else str(data)}, seed)
    record["timings"] = timings
    write_json(out_dir / "results.json", record, overwrite=overwrite)
    return record
