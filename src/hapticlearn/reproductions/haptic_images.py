"""Gao et al. 2018 (paper 001): recognising multi-modal haptic images with the grouped CNN.

The five multi-modal image layouts (Table V) and the single-modal images (Tables II-IV), each trained with
the five-head CNN on the object split of 001 (about 10 of 56 objects held out, every category on both
sides), weighted F1 per head beside the published figures.

The images are built by the library's transformers: :func:`~hapticlearn.preprocessing.subsample_augment`
(§3.4, five sub-sampled copies of every trial, training and test alike as in the paper's 4,600 / 1,000
images) and :func:`~hapticlearn.preprocessing.haptic_image_pipeline` (§3.2 normalisation, §3.3 electrode
PCA, §3.5 trimming, §3.6 images), fitted on the training objects only. As in the paper, the two BioTacs of a
trial are two instances, and the stone and glass objects are dropped (too few).
"""

from __future__ import annotations

import time

import numpy as np

from ..preprocessing import HapticImage, haptic_image_pipeline, subsample_augment
from ..sim import simulate
from ..utils import progress, run_record, write_json
from ._registry import check_out_dir, register

#: Tables II-V of paper 001, weighted F1 in per cent
PUBLISHED = {
    "PACs (4x32)": {"roughness": 67.4, "texture": 61.4, "category": 64.2},
    "PDCs (4x32)": {"hardness": 46.9, "category": 51.4},
    "Electrodes (16x32)": {"hardness": 47.7, "category": 62.8},
    "TDCs (4x32)": {"thermal_conductivity": 56.4, "category": 59.3},
    "TACs (4x32)": {"thermal_conductivity": 64.0, "category": 68.6},
    "8x32": {"hardness": 58.6, "thermal_conductivity": 62.6, "roughness": 53.8, "texture": 53.5, "category": 60.5},
    "16x32": {"hardness": 58.8, "thermal_conductivity": 63.5, "roughness": 68.3, "texture": 68.8, "category": 69.0},
    "32x32": {"hardness": 73.7, "thermal_conductivity": 67.7, "roughness": 69.9, "texture": 77.5, "category": 74.8},
    "32x16": {"hardness": 55.9, "thermal_conductivity": 68.3, "roughness": 68.9, "texture": 75.6, "category": 67.6},
    "32x8": {"hardness": 57.0, "thermal_conductivity": 67.0, "roughness": 69.4, "texture": 67.4, "category": 67.2},
}
HEADS = ("hardness", "thermal_conductivity", "roughness", "texture", "category")
#: classes per head: hardness 1-6, thermal conductivity 1-6, roughness 1-4, texture 1-3, six categories
HEAD_CLASSES = {"hardness": 6, "thermal_conductivity": 6, "roughness": 4, "texture": 3, "category": 6}
#: table name -> (HapticImage layout, the heads the paper trains on it)
LAYOUTS = {
    "32x32": ("32x32", HEADS),
    "32x16": ("32x16", HEADS),
    "32x8": ("32x8", HEADS),
    "16x32": ("16x32", HEADS),
    "8x32": ("8x32", HEADS),
    "PACs (4x32)": ("pac_4x32", ("roughness", "texture", "category")),
    "PDCs (4x32)": ("pdc_4x32", ("hardness", "category")),
    "Electrodes (16x32)": ("electrodes_16x32", ("hardness", "category")),
    "TDCs (4x32)": ("tdc_4x32", ("thermal_conductivity", "category")),
    "TACs (4x32)": ("tac_4x32", ("thermal_conductivity", "category")),
}
FINGERS = ("biotac0", "biotac1")


def load_trials(size: str = "default", *, random_state: int = 0):
    """The simulated PHAC preset without the stone and glass objects, and its 0-based targets per trial.

    Returns ``(trials, Y, categories)``: ``Y`` has one column per head of :data:`HEADS` (grades minus one,
    the category as an index into ``categories``).
    """
    trials = simulate("phac", size=size, random_state=random_state)
    kept = trials.objects.index[~trials.objects["category"].isin(["stone", "glass"])]
    trials = trials[np.flatnonzero(np.isin(trials.groups, kept))]
    table = trials.objects.loc[trials.groups]
    categories = sorted(table["category"].unique().tolist())
    Y = np.column_stack(
        [table[h].to_numpy(int) - 1 for h in HEADS[:-1]]
        + [table["category"].map({c: k for k, c in enumerate(categories)}).to_numpy(int)]
    )
    return trials, Y, categories


def make_image_preprocessing():
    """The learned part of paper 001's processing, shared by the fingers and layouts of one split."""
    return haptic_image_pipeline()[:-1]


def finger_images(prepared, layout: str) -> np.ndarray:
    """Images of both BioTacs of every trial, BioTac 0's first: ``(2 * n_trials, rows, length)``."""
    return np.concatenate([HapticImage(layout=layout, finger=f).fit_transform(prepared) for f in FINGERS]).astype(
        np.float32
    )


def _split_images(trials, Y, train, test, *, augment: bool):
    """Augment both sides, fit the preprocessing on the training side, and return ``layout -> {side: (X, Y, g)}``.

    Rows are BioTac 0's images of every (augmented) trial, then BioTac 1's, so ``Y`` and ``g`` are tiled twice.
    """
    offsets = range(5) if augment else [0]
    groups = np.asarray(trials.groups)
    sides = {}
    for side, rows in (("train", train), ("test", test)):
        X_aug, Y_aug, g_aug, _ = subsample_augment(
            trials[rows], Y[rows], factor=5, offsets=offsets, groups=groups[rows]
        )
        sides[side] = (X_aug, np.tile(Y_aug, (2, 1)), np.tile(g_aug, 2))
    preprocessing = make_image_preprocessing().fit(sides["train"][0])  # training objects only
    prepared = {side: preprocessing.transform(X_aug) for side, (X_aug, _, _) in sides.items()}

    def images(layout: str) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        return {side: (finger_images(prepared[side], layout), Yt, gt) for side, (_, Yt, gt) in sides.items()}

    return images


@register(
    "haptic-images",
    paper="001 Gao et al. 2018, multi-modal haptic images",
    description="five multi-modal and five single-modal haptic image layouts, weighted F1 per head",
    default_data="simulated PHAC preset",
)
def run(
    out_dir,
    *,
    data=None,
    fast: bool = False,
    seed: int = 0,
    layouts: tuple[str, ...] | None = None,
    augment: bool = True,
    n_splits: int = 1,
) -> dict:
    """Run the reproduction into ``out_dir``; ``fast`` uses the tiny preset and 2 epochs.

    ``augment`` adds the five sub-sampled copies of every training trial (paper 001 §3.4). ``n_splits``
    repeats the object split with seeds ``seed, seed + 1, ...`` (the paper: one split); the table gives the
    mean and standard deviation over splits, since ten test objects make one split's F1 noisy.
    """
    from sklearn.metrics import f1_score

    from ..model_selection import check_object_disjoint, object_train_test_split, split_manifest
    from ..models.torch import HapticImageCNNClassifier

    if data is not None:
        raise ValueError("haptic-images runs on the simulated PHAC preset; --data is not supported yet")
    chosen = tuple(LAYOUTS) if layouts is None else tuple(dict.fromkeys(layouts))
    unknown = sorted(set(chosen) - set(LAYOUTS))
    if unknown:
        raise ValueError(f"unknown layout(s) {unknown}; choose from {list(LAYOUTS)}")
    if n_splits < 1:
        raise ValueError(f"n_splits must be at least 1, got {n_splits}")
    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    start = time.perf_counter()
    size = "tiny" if fast else "default"
    trials, Y, categories = load_trials(size, random_state=seed)
    groups = np.asarray(trials.groups)
    splits = [
        object_train_test_split(
            groups, test_size=0.3 if fast else 10 / 56, stratify=Y[:, HEADS.index("category")], random_state=seed + r
        )
        for r in range(n_splits)
    ]
    per_split: dict[str, list[dict]] = {name: [] for name in chosen}
    models: dict[str, dict] = {}
    for r, (train, test) in enumerate(splits):
        check_object_disjoint(groups[train], groups[test])
        images = _split_images(trials, Y, train, test, augment=augment)
        for name in progress(list(chosen), desc=f"haptic-image layouts, split {r + 1}/{n_splits}"):
            layout, heads = LAYOUTS[name]
            data = images(layout)
            (X_train, Y_train, g_train), (X_test, Y_test, _) = data["train"], data["test"]
            cols = [HEADS.index(h) for h in heads]
            est = HapticImageCNNClassifier(
                kernels=(5, 3) if X_train.shape[2] >= 16 else (3, 2),  # the 8-long images need smaller kernels
                max_epochs=2 if fast else 60,
                patience=10,
                random_state=seed + r,
                classes=[list(range(HEAD_CLASSES[h])) for h in heads],
            )
            est.fit(X_train, Y_train[:, cols], groups=g_train)
            pred = est.predict(X_test).reshape(len(X_test), -1)
            f1 = {
                h: 100 * f1_score(Y_test[:, c], pred[:, j], average="weighted", zero_division=0)
                for j, (h, c) in enumerate(zip(heads, cols))
            }
            per_split[name].append(
                {
                    "weighted_f1": f1,
                    "n_epochs": est.n_epochs_,
                    "n_train_images": len(X_train),
                    "n_test_images": len(X_test),
                }
            )
            models[name] = {"image_shape": list(X_train.shape[1:]), "n_parameters": est.n_parameters_}
    table = {}
    for name in chosen:
        heads = LAYOUTS[name][1]
        scores = [row["weighted_f1"] for row in per_split[name]]
        f1 = {h: round(float(np.mean([s[h] for s in scores])), 1) for h in heads}
        table[name] = {
            **models[name],
            "weighted_f1": f1,
            "weighted_f1_std": {h: round(float(np.std([s[h] for s in scores])), 1) for h in heads},
            "average": round(float(np.mean(list(f1.values()))), 1),
            "published_f1": PUBLISHED[name],
            "per_split": [
                {**row, "weighted_f1": {h: round(v, 1) for h, v in row["weighted_f1"].items()}}
                for row in per_split[name]
            ],
        }
    summary = {name: {"ours": row["weighted_f1"], "published": row["published_f1"]} for name, row in table.items()}
    n_test_objects = [len(np.unique(groups[test])) for _, test in splits]
    results = {
        **run_record(
            {
                "fast": fast,
                "layouts": list(chosen),
                "augment": augment,
                "n_splits": n_splits,
                "n_trials": int(len(trials)),
                "max_epochs": 2 if fast else 60,
            },
            seed,
        ),
        "reproduction": "haptic-images",
        "data": f"hapticlearn.sim.simulate('phac', size={size!r}, random_state={seed}) without stone and glass",
        "categories": categories,
        "split": f"{n_splits} object split(s) of {len(np.unique(groups))} objects, {n_test_objects} held out, every "
        "category on both sides (paper 001: one split, 46 / 10); both BioTacs of a trial are instances on its side",
        "augmentation": "five sub-sampled copies of every trial, training and test, each test image scored (as the "
        "paper's 1,000 test images)"
        if augment
        else "none (every trial sub-sampled once, at offset 0)",
        "preprocessing": "haptic_image_pipeline (normalisation, electrode PCA, trimming) fitted on the training "
        "objects only",
        "split_manifest": split_manifest(None, groups=groups, folds=splits),
        "results": table,
        "summary": summary,
        "wall_time_s": time.perf_counter() - start,
    }
    write_json(out_dir / "results.json", results, overwrite=False)
    return results
