"""Data for the neural reproductions kerzel2019 and mmm as arrays (haptic-images uses the transformers).

Each loader simulates the paper's preset with :func:`hapticlearn.sim.simulate` and converts the
:class:`~hapticlearn.TrialSet` (``to_array``, ``objects``, ``multilabels``, ``object_images``). The returned
``source`` string names the data, and every report repeats it. :func:`compare_published` puts an
:class:`~hapticlearn.evaluation.Evaluation`'s results beside a paper's figures.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from ..preprocessing import haptic_image_pipeline
from ..sim import simulate

__all__ = ["compare_published", "load_nico_arrays", "load_mmm_pairs", "load_mmm_arrays", "mmm_tactile"]

_SIZES = {"tiny": 0, "default": 1}


def _check_size(size: str) -> None:
    if size not in _SIZES:
        raise ValueError(f"size must be 'tiny' or 'default', got {size!r}")


# ---------------------------------------------------------------------------- NICO (paper 003)
def _nico_from_trials(trials) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper's 8 x 52 input: the 7 recorded channels plus the force norm, each scaled to [-1, 1]."""
    from sklearn.pipeline import make_pipeline

    from ..preprocessing import ForceNorm, SignalMinMaxScaler

    scaled = make_pipeline(ForceNorm(), SignalMinMaxScaler(feature_range=(-1.0, 1.0))).fit_transform(trials)
    X = scaled.to_array(eps="squeeze", modalities="nico_hand", n_timepoints=52, antialias=True)
    if X.shape[1:] != (8, 52):
        raise ValueError(f"expected 8 x 52 squeezes (7 channels and the force norm), got {X.shape[1:]}")
    return np.asarray(X, dtype=np.float32), np.asarray(trials.groups), np.asarray(trials.trial_ids)


def load_nico_arrays(size: str = "tiny", *, random_state: int = 0) -> dict[str, Any]:
    """NICO squeezes ``X (n, 8, 52)``, object labels ``y`` (the class *is* the object, as in paper 003), ``trial_ids``.

    Channels: finger position, thumb position, finger current, thumb current, force x, y, z and the force
    norm (:class:`~hapticlearn.preprocessing.ForceNorm`), each scaled to [-1, 1] over the whole corpus
    (:class:`~hapticlearn.preprocessing.SignalMinMaxScaler`) as the paper does (an unsupervised, label-free step).
    """
    _check_size(size)
    X, y, trial_ids = _nico_from_trials(simulate("nico", size=size, random_state=random_state))
    source = f"hapticlearn.sim.simulate('nico', size={size!r}, random_state={random_state})"
    return {"X": X, "y": y, "trial_ids": trial_ids, "source": source}


# ---------------------------------------------------------------------------- published figures
def compare_published(
    results, metric: str, published: dict, *, note: str, scale: float = 1.0, ndigits: int = 3
) -> dict[str, Any]:
    """Our mean and std over folds of ``metric`` beside the paper's figure, per pipeline and label, with baselines.

    ``published`` maps a pipeline to ``{label: figure}`` (label ``""``, shown as ``"all"``: the metric over all
    labels); ours are multiplied by ``scale`` (100 for per-cent tables). The baselines get every label of the
    published rows. ``note`` says what the two numbers are measured on.
    """
    from ..evaluation import BASELINES
    from ..utils import to_jsonable

    table = results.summary(ci=False)
    table = table[table["metric"] == metric].set_index(["pipeline", "label"])
    order = list(dict.fromkeys(results.frame["label"]))  # the task's own label order
    every = sorted({label for row in published.values() for label in row}, key=order.index)
    rows = {
        name: {
            label or "all": {
                "ours": round(scale * table.at[(name, label), "mean"], ndigits),
                "ours_std": round(scale * table.at[(name, label), "std"], ndigits),
                **({"published": published[name][label]} if name in published else {}),
            }
            for label in published.get(name, every)
        }
        for name in [*BASELINES, *published]
    }
    return to_jsonable({"metric": metric, "scale": scale, "note": note, "pipelines": rows})


# ---------------------------------------------------------------------------- visual-tactile (paper 000)
def _one_hot(values) -> tuple[np.ndarray, list[str]]:
    names = sorted(set(values))
    return np.array([[int(v == n) for n in names] for v in values], dtype=int), names


def _touch_index(groups) -> np.ndarray:
    """Position of every touch among its object's touches, in trial order (0, 1, 2, ... per object)."""
    seen: dict[str, int] = {}
    index = []
    for g in groups:
        index.append(seen.get(g, 0))
        seen[g] = index[-1] + 1
    return np.asarray(index, dtype=int)


def _photo_names(views) -> list[str]:
    """An object's photo names in natural order (``view2`` before ``view10``)."""

    def natural(name: str) -> list:
        parts = re.split(r"(\d+)", name)
        return [int(t) if t.isdigit() else t for t in parts]

    return sorted(views, key=natural)


def _pairs(trials):
    """Pair touch ``k`` of every object with its photo ``k``; touches beyond the object's photos are left out.

    Paper 000: a PHAC-2 object has 10 touches but 8 photos, "thus only eight valid pairs".
    """
    index = _touch_index(trials.groups)
    keep = [i for i, (g, k) in enumerate(zip(trials.groups, index)) if k < len(trials.object_images[g])]
    return trials[keep] if len(keep) < len(trials) else trials


def mmm_tactile(trials, preset: str, fit_rows=None) -> np.ndarray:
    """The tactile input of paper 000 for paired ``trials``.

    PHAC-2: 32 x 150 haptic images of BioTac 0 by paper 001's processing
    (:func:`~hapticlearn.preprocessing.haptic_image_pipeline`), which approximates the Gao et al. 2016
    processing paper 000 cites, fitted on ``trials[fit_rows]`` (default: every trial).
    VHAC: 4 x 300, PDC and PAC of both NumaTacs resampled to 300 samples (nothing is learned).
    """
    if preset == "phac2":
        fit = trials if fit_rows is None else trials[np.asarray(fit_rows)]
        return haptic_image_pipeline("32x150").fit(fit).transform(trials).astype(np.float32)
    return np.asarray(trials.to_array(eps="grasp", n_timepoints=300, antialias=True), dtype=np.float32)


def load_mmm_pairs(
    preset: str = "phac2", size: str = "tiny", *, image_size: int = 32, random_state: int = 0
) -> dict[str, Any]:
    """Visual-tactile pairs of paper 000: the paired ``trials``, photos ``(n, 3, s, s)``, merged targets ``Y``.

    Touch ``k`` of an object is paired with its photo ``k``, and touches without a photo are left out (PHAC-2:
    10 touches, 8 photos, 8 pairs per object, as in the paper). The simulated 64 x 64 photos are sub-sampled
    to ``image_size`` (a divisor of 64; default 32). ``Y`` concatenates one-hot colour and shape (scored as
    multi-label), the attributes (PHAC-2: 24 adjectives; VHAC: 8 materials) and the category, which is the
    object as in the paper; ``tasks`` names the blocks. :func:`mmm_tactile` makes the tactile input.
    """
    _check_size(size)
    if preset not in ("phac2", "vhac"):
        raise ValueError(f"preset must be 'phac2' or 'vhac', got {preset!r}")
    sim_name = "phac" if preset == "phac2" else "vhac"
    trials = _pairs(simulate(sim_name, size=size, random_state=random_state))
    groups = np.asarray(trials.groups)
    table = trials.objects.loc[groups]
    colour, colours = _one_hot(table["colour"].tolist())
    shape, shapes = _one_hot(table["shape"].tolist())
    category, objects = _one_hot(groups.tolist())  # the category is the object, as in paper 000
    material = trials.multilabels["adjectives" if preset == "phac2" else "materials"].loc[groups].to_numpy(int)
    images = []
    for g, k in zip(groups, _touch_index(groups)):
        views = trials.object_images[g]
        img = np.asarray(views[_photo_names(views)[k]], dtype=np.float32)
        if image_size < 1 or img.shape[0] % image_size or img.shape[1] % image_size:
            raise ValueError(f"image_size={image_size} must divide the {img.shape[0]} x {img.shape[1]} photos")
        images.append(img[:: img.shape[0] // image_size, :: img.shape[1] // image_size].transpose(2, 0, 1) / 255.0)
    return {
        "trials": trials,
        "image": np.stack(images).astype(np.float32),
        "Y": np.hstack([colour, shape, material, category]),
        "groups": groups,
        "tasks": [
            ("colour", len(colours), "multilabel"),
            ("shape", len(shapes), "multilabel"),
            ("material", material.shape[1], "multilabel"),
            ("category", len(objects), "multiclass"),
        ],
        "source": f"hapticlearn.sim.simulate({sim_name!r}, size={size!r}, random_state={random_state})",
    }


def load_mmm_arrays(
    preset: str = "phac2", size: str = "tiny", *, image_size: int = 32, random_state: int = 0
) -> dict[str, Any]:
    """:func:`load_mmm_pairs` with the tactile input ``(n, C, T)``, its preprocessing fitted on every pair.

    PHAC-2: 32 x 150; VHAC: 4 x 300 (see :func:`mmm_tactile`). Fitting the label-free preprocessing on every
    pair is fine for a first look; the ``mmm`` reproduction refits it on each partition's training pairs.
    """
    data = load_mmm_pairs(preset, size, image_size=image_size, random_state=random_state)
    data["tactile"] = mmm_tactile(data["trials"], preset)
    return data
