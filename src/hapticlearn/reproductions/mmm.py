"""Zhang et al. (paper 000): object description with multitask-multilabel (MMM) classification.

The five multitask methods on the same fused visual-tactile extractor (tactile 1D CNN + visual CNN), on
the simulated PHAC-2 (1:7 pair partition: one of eight visual-tactile pairs per object tested) and VHAC
(1:9: two of twenty) presets, five repeats: AUC per task (colour, shape, material), category accuracy,
exact-match accuracy and parameter counts. The category is the object here, as in the paper, so the
partitions split an object's pairs, not objects: attribute scores are within-object (leaky by design of
the paper) and say nothing about unseen objects.
"""

from __future__ import annotations

import time

import numpy as np

from ..utils import progress, run_record, write_json
from ._registry import check_out_dir, register

# The per-task scores of Figure 9 and the counts of Table 6 are in figures the text does not carry;
# the text states MMM's exact-match advantage of 5-10 % over the other methods.
PUBLISHED = {"exact_match_gain_of_mmm": "5-10 % higher than the other methods (section VI)"}
#: full-mode epochs with Adam at lr 1e-3 (the paper: 250 epochs at lr 2e-5, batch 4)
MAX_EPOCHS = 40


def _partition(groups: np.ndarray, n_test_per_object: int, rng: np.random.Generator):
    test = []
    for g in np.unique(groups):
        idx = np.flatnonzero(groups == g)
        test.extend(rng.choice(idx, size=n_test_per_object, replace=False))
    mask = np.zeros(len(groups), dtype=bool)
    mask[test] = True
    return np.flatnonzero(~mask), np.flatnonzero(mask)


def _scores(Y: np.ndarray, proba: np.ndarray, pred: np.ndarray, slices: dict[str, slice]) -> dict[str, float]:
    from sklearn.metrics import roc_auc_score

    out = {}
    for task, sl in slices.items():
        if task == "category":
            out["category_accuracy"] = float(np.mean(pred[:, sl].argmax(1) == Y[:, sl].argmax(1)))
            continue
        keep = [j for j in range(sl.start, sl.stop) if 0 < Y[:, j].sum() < len(Y)]
        out[f"{task}_auc"] = float(roc_auc_score(Y[:, keep], proba[:, keep], average="macro")) if keep else float("nan")
    out["exact_match"] = float(np.mean((pred == Y).all(axis=1)))
    return out


@register(
    "mmm",
    paper="000 Zhang et al., object description from visual and tactile data",
    description="five multitask methods on simulated PHAC-2 / VHAC: AUC per task, exact match, parameters",
    default_data="simulated PHAC and VHAC presets",
)
def run(
    out_dir,
    *,
    data=None,
    fast: bool = False,
    seed: int = 0,
    presets=("phac2", "vhac"),
    n_repeats: int | None = None,
    image_size: int = 32,
) -> dict:
    """Run the reproduction into ``out_dir``; ``fast``: tiny presets, one repeat, 2 epochs (the paper: 5 repeats).

    ``image_size``: the side the simulated 64 x 64 photos are sub-sampled to for the small visual CNN.
    """
    from ..evaluation import split_manifest
    from ..models.torch import MultitaskClassifier
    from ..models.torch._multitask import MULTITASK_METHODS
    from ._neural_data import load_mmm_pairs, mmm_tactile

    if data is not None:
        raise ValueError("mmm runs on the simulated PHAC/VHAC presets; --data is not supported yet")
    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    start = time.perf_counter()
    if n_repeats is None:
        n_repeats = 1 if fast else 5
    table: dict = {}
    sources = {}
    for preset in presets:
        loaded = load_mmm_pairs(preset, "tiny" if fast else "default", image_size=image_size, random_state=seed)
        sources[preset] = loaded["source"]
        Y, groups, tasks = loaded["Y"], loaded["groups"], loaded["tasks"]
        per_object = int(np.unique(groups, return_counts=True)[1].min())
        n_test = 1 if preset == "phac2" else max(1, int(round(per_object / 10)))  # 1:7 of 8, 1:9 of 20
        rows = {}
        partitions = [_partition(groups, n_test, np.random.default_rng(seed + r)) for r in range(n_repeats)]
        # the tactile preprocessing (PHAC-2: electrode PCA, EP lengths) is fitted on each partition's training pairs
        if preset == "phac2":
            tactile = [mmm_tactile(loaded["trials"], preset, fit_rows=train) for train, _ in partitions]
        else:  # nothing learned: one array serves every partition
            tactile = [mmm_tactile(loaded["trials"], preset)] * len(partitions)
        inputs = [{"tactile": t, "image": loaded["image"]} for t in tactile]
        for method in progress(list(MULTITASK_METHODS), desc=f"mmm {preset}"):
            repeats = []
            for r, (train, test) in enumerate(partitions):  # the same partitions for every method
                est = MultitaskClassifier(
                    method=method,
                    tasks=tasks,
                    visual="small",
                    max_epochs=2 if fast else MAX_EPOCHS,
                    lr=1e-3,
                    batch_size=16,
                    patience=None,
                    validation_fraction=0,
                    random_state=seed + r,
                )
                Xtr = {k: v[train] for k, v in inputs[r].items()}
                Xte = {k: v[test] for k, v in inputs[r].items()}
                est.fit(Xtr, Y[train])
                repeats.append(_scores(Y[test], est.predict_proba(Xte), est.predict(Xte), est.task_slices()))
            keys = repeats[0].keys()
            rows[method] = {
                **{k: float(np.nanmean([s[k] for s in repeats])) for k in keys},
                **{f"{k}_std": float(np.nanstd([s[k] for s in repeats])) for k in keys},
                "n_parameters": est.n_parameters_,
            }
        paper = "1:7, one of eight" if preset == "phac2" else "1:9, two of twenty"
        partition = f"{n_test} of {per_object} pairs per object tested (paper: {paper})"
        table[preset] = {
            "partition": partition,
            "n_pairs": int(len(Y)),
            "pairs_per_object": per_object,
            "split_manifest": split_manifest(None, groups=groups, folds=partitions),
            "methods": rows,
        }
    summary = {
        p: {
            m: {"exact_match": round(r["exact_match"], 3), "n_parameters": r["n_parameters"]}
            for m, r in t["methods"].items()
        }
        for p, t in table.items()
    }
    results = {
        **run_record(
            {
                "fast": fast,
                "presets": list(presets),
                "n_repeats": n_repeats,
                "image_size": image_size,
                "max_epochs": 2 if fast else MAX_EPOCHS,
            },
            seed,
        ),
        "reproduction": "mmm",
        "data": sources,
        "tactile_input": "PHAC-2: 32 x 150 haptic images by paper 001's processing (haptic_image_pipeline, "
        "approximating the Gao et al. 2016 processing paper 000 cites), fitted on each partition's training pairs; "
        "VHAC: PDC and PAC of both NumaTacs resampled to 300",
        "visual_branch": "small CNN from scratch (EfficientNet-Lite0 stands in for DenseNet169/MINC-2500 on real "
        "images; DenseNet169-on-MINC cannot be had here)",
        "published": PUBLISHED,
        "object_overlap": True,
        "leaky": True,
        "warning": "the partitions split each object's pairs: every test object has pairs in training, so the "
        "scores describe new pairs of known objects, not unseen objects",
        "results": table,
        "summary": summary,
        "wall_time_s": time.perf_counter() - start,
    }
    write_json(out_dir / "results.json", results, overwrite=False)
    return results
