"""Data for the neural reproductions kerzel2019 and mmm as arrays (haptic-images uses the transformers).

Each loader simulates the paper's preset with :func:`hapticlearn.sim.simulate` and converts the
:class:`~hapticlearn.TrialSet` (``to_array``, ``objects``, ``multilabels``, ``object_images``). The returned
``source`` string names the data, and every report repeats it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..sim import simulate

__all__ = ["load_nico_arrays", "load_mmm_arrays"]

_SIZES = {"tiny": 0, "default": 1}


def _check_size(size: str) -> None:
    if size not in _SIZES:
        raise ValueError(f"size must be 'tiny' or 'default', got {size!r}")


# ---------------------------------------------------------------------------- NICO (paper 003)
def _nico_from_trials(trials) -> tuple[np.ndarray, np.ndarray]:
    """The paper's 8 x 52 input: the 7 recorded channels plus the force norm, each scaled to [-1, 1]."""
    from sklearn.pipeline import make_pipeline

    from ..preprocessing import ForceNorm, SignalMinMaxScaler

    scaled = make_pipeline(ForceNorm(), SignalMinMaxScaler(feature_range=(-1.0, 1.0))).fit_transform(trials)
    X = scaled.to_array(eps="squeeze", modalities="nico_hand", n_timepoints=52)
    if X.shape[1:] != (8, 52):
        raise ValueError(f"expected 8 x 52 squeezes (7 channels and the force norm), got {X.shape[1:]}")
    return np.asarray(X, dtype=np.float32), np.asarray(trials.groups)


def load_nico_arrays(size: str = "tiny", *, random_state: int = 0) -> dict[str, Any]:
    """NICO squeezes ``X (n, 8, 52)``, object labels ``y`` (the class *is* the object, as in paper 003).

    Channels: finger position, thumb position, finger current, thumb current, force x, y, z and the force
    norm (:class:`~hapticlearn.preprocessing.ForceNorm`), each scaled to [-1, 1] over the whole corpus
    (:class:`~hapticlearn.preprocessing.SignalMinMaxScaler`) as the paper does (an unsupervised, label-free step).
    """
    _check_size(size)
    X, y = _nico_from_trials(simulate("nico", size=size, random_state=random_state))
    return {"X": X, "y": y, "source": f"hapticlearn.sim.simulate('nico', size={size!r}, random_state={random_state})"}


# ---------------------------------------------------------------------------- visual-tactile (paper 000)
def _one_hot(values) -> tuple[np.ndarray, list[str]]:
    names = sorted(set(values))
    return np.array([[int(v == n) for n in names] for v in values], dtype=int), names


def _pairs(trials):
    """Pair touch ``k`` of every object with its photo ``k``; touches beyond the object's photos are left out.

    Paper 000: a PHAC-2 object has 10 touches but 8 photos, "thus only eight valid pairs".
    """
    seen: dict[str, int] = {}
    keep = []
    for i, g in enumerate(trials.groups):
        k = seen.get(g, 0)
        seen[g] = k + 1
        if k < len(trials.object_images[g]):
            keep.append(i)
    return trials[keep] if len(keep) < len(trials) else trials


def _mmm_from_trials(trials, preset: str, image_size: int):
    """Paired tactile / image cases and the merged colour, shape, material, category targets of paper 000."""
    trials = _pairs(trials)
    if preset == "phac2":
        eps = ["squeeze", "hold", "slow_slide", "fast_slide"]
        X, names = trials.to_array(eps=eps, modalities=["biotac0", "biotac0_pac"], n_timepoints=150, return_names=True)
        # electrodes 19 -> 4 by averaging four neighbouring groups (paper: "downsampled to 4 dimensions")
        groups_of = (range(1, 6), range(6, 11), range(11, 15), range(15, 20))
        blocks = []
        for ep in eps:
            idx = {n.split("/")[-1]: i for i, n in enumerate(names) if n.startswith(f"{ep}/")}
            rows = [X[:, idx[c]] for c in ("PDC", "PAC", "TDC", "TAC")]
            rows += [X[:, [idx[f"E{k}"] for k in g]].mean(axis=1) for g in groups_of]
            blocks.append(np.stack(rows, axis=1))
        tactile = np.concatenate(blocks, axis=1)
        attributes = trials.multilabels["adjectives"]
    else:
        tactile = trials.to_array(eps="grasp", n_timepoints=300)
        attributes = trials.multilabels["materials"]
    groups = np.asarray(trials.groups)
    table = trials.objects.loc[groups]
    colour, colours = _one_hot(table["colour"].tolist())
    shape, shapes = _one_hot(table["shape"].tolist())
    category, objects = _one_hot(groups.tolist())  # the category is the object, as in paper 000
    material = attributes.loc[groups].to_numpy(int)
    images = []
    seen: dict[str, int] = {}
    for g in groups:
        views = trials.object_images[g]
        k = seen.get(g, 0)
        seen[g] = k + 1
        img = np.asarray(views[sorted(views)[k]], dtype=np.float32)
        step = max(1, img.shape[0] // image_size)
        images.append(img[::step, ::step].transpose(2, 0, 1) / 255.0)
    Y = np.hstack([colour, shape, material, category])
    tasks = [
        ("colour", len(colours), "multilabel"),
        ("shape", len(shapes), "multilabel"),
        ("material", material.shape[1], "multilabel"),
        ("category", len(objects), "multiclass"),
    ]
    return np.asarray(tactile, dtype=np.float32), np.stack(images).astype(np.float32), Y, groups, tasks


def load_mmm_arrays(
    preset: str = "phac2", size: str = "tiny", *, image_size: int = 32, random_state: int = 0
) -> dict[str, Any]:
    """Paired tactile ``(n, C, T)`` and image ``(n, 3, s, s)`` cases with the merged multi-hot targets of 000.

    PHAC-2: 32 x 150 (PDC, PAC, TDC, TAC and four electrode groups in each of four EPs, BioTac 0), the 24
    adjectives; VHAC: 4 x 300 (PDC and PAC of both NumaTacs), the 8 material attributes. Touch ``k`` of an
    object is paired with its photo ``k``, and touches without a photo are left out (PHAC-2: 10 touches, 8
    photos, 8 pairs per object, as in the paper). The 64 x 64 photos are sub-sampled to ``image_size``.
    Colour and shape are one-hot blocks scored as multi-label.
    """
    _check_size(size)
    if preset not in ("phac2", "vhac"):
        raise ValueError(f"preset must be 'phac2' or 'vhac', got {preset!r}")
    sim_name = "phac" if preset == "phac2" else "vhac"
    trials = simulate(sim_name, size=size, random_state=random_state)
    tactile, images, Y, groups, tasks = _mmm_from_trials(trials, preset, image_size)
    return {
        "tactile": tactile,
        "image": images,
        "Y": Y,
        "groups": groups,
        "tasks": tasks,
        "source": f"hapticlearn.sim.simulate({sim_name!r}, size={size!r}, random_state={random_state})",
    }
