"""Gao et al. 2018 (paper 001): recognising multi-modal haptic images with the grouped CNN.

The five multi-modal image layouts (Table V) and the single-modal images (Tables II-IV), each trained with
the five-head CNN on the object split of 001 (about 10 of 56 objects held out, every category on both
sides), weighted F1 per head beside the published figures.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..utils import progress, run_record, write_json
from ._registry import register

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
_HEAD_ORDER = ("hardness", "thermal_conductivity", "roughness", "texture", "category")


@register(
    "haptic-images",
    paper="001 Gao et al. 2018, multi-modal haptic images",
    description="five multi-modal and five single-modal haptic image layouts, weighted F1 per head",
    default_data="simulated PHAC preset",
)
def run(out_dir, *, data=None, fast: bool = False, seed: int = 0, layouts: tuple[str, ...] | None = None) -> dict:
    """Run the reproduction into ``out_dir``; ``fast`` uses the tiny preset and 2 epochs."""
    from sklearn.metrics import f1_score

    from ..evaluation._splits import object_train_test_split, split_manifest
    from ..models.torch import HapticImageCNNClassifier
    from ._neural_data import HAPTIC_IMAGE_LAYOUTS, HEAD_CLASSES, _set_electrode_components, load_phac_haptic_images

    if data is not None:
        raise ValueError("haptic-images runs on the simulated PHAC preset; --data is not supported yet")
    out_dir = Path(out_dir)
    if (out_dir / "results.json").exists():  # refuse before the training, not after it
        raise FileExistsError(f"{out_dir / 'results.json'} exists; choose another --out or remove it")
    start = time.perf_counter()
    loaded = load_phac_haptic_images("tiny" if fast else "default", random_state=seed)
    X, Y, groups = loaded["X"], loaded["Y"], loaded["groups"]
    category = Y[:, _HEAD_ORDER.index("category")]
    train, test = object_train_test_split(
        groups, test_size=10 / 56 if not fast else 0.3, stratify=category, random_state=seed
    )
    # the electrode PCA basis comes from the training objects only
    X = _set_electrode_components(X.copy(), loaded["electrodes"], fit_rows=train)
    electrode_pca = "fitted on the training objects only"
    chosen = layouts or tuple(HAPTIC_IMAGE_LAYOUTS)
    table = {}
    for name in progress(list(chosen), desc="haptic-image layouts"):
        rows, length, heads = HAPTIC_IMAGE_LAYOUTS[name]
        step = X.shape[2] // length
        Xl = X[:, rows, ::step][:, :, :length]
        cols = [_HEAD_ORDER.index(h) for h in heads]
        kernels = (5, 3) if length >= 16 else (3, 2)  # the 8-long images need smaller kernels
        est = HapticImageCNNClassifier(
            kernels=kernels,
            max_epochs=2 if fast else 60,
            patience=10,
            random_state=seed,
            classes=[list(range(HEAD_CLASSES[h])) for h in heads],
        )
        est.fit(Xl[train], Y[train][:, cols], groups=groups[train])
        pred = est.predict(Xl[test]).reshape(len(test), -1)
        f1 = {
            h: round(100 * f1_score(Y[test][:, c], pred[:, j], average="weighted", zero_division=0), 1)
            for j, (h, c) in enumerate(zip(heads, cols))
        }
        table[name] = {
            "image_shape": list(Xl.shape[1:]),
            "weighted_f1": f1,
            "average": round(float(np.mean(list(f1.values()))), 1),
            "published_f1": PUBLISHED[name],
            "n_parameters": est.n_parameters_,
            "n_epochs": est.n_epochs_,
        }
    summary = {name: {"ours": row["weighted_f1"], "published": row["published_f1"]} for name, row in table.items()}
    results = {
        **run_record({"fast": fast, "layouts": list(chosen), "n_cases": int(len(X))}, seed),
        "reproduction": "haptic-images",
        "data": loaded["source"],
        "split": f"object split: {len(np.unique(groups[train]))} training objects, "
        f"{len(np.unique(groups[test]))} test objects, every category on both sides (paper 001: 46 / 10)",
        "electrode_pca": electrode_pca,
        "split_manifest": split_manifest(None, groups=groups, folds=[(train, test)]),
        "results": table,
        "summary": summary,
        "wall_time_s": time.perf_counter() - start,
    }
    write_json(out_dir / "results.json", results, overwrite=False)
    return results
