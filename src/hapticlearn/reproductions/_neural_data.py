"""Data for the neural reproductions (kerzel2019, haptic-images, mmm) as arrays.

Each loader simulates the paper's preset with :func:`hapticlearn.sim.simulate` and converts the
:class:`~hapticlearn.TrialSet` (``to_array``, ``objects``, ``multilabels``, ``object_images``). The returned
``source`` string names the data, and every report repeats it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..sim import simulate

__all__ = ["load_nico_arrays", "load_phac_haptic_images", "load_mmm_arrays", "HAPTIC_IMAGE_LAYOUTS"]

_SIZES = {"tiny": 0, "default": 1}


def _check_size(size: str) -> None:
    if size not in _SIZES:
        raise ValueError(f"size must be 'tiny' or 'default', got {size!r}")


# ---------------------------------------------------------------------------- NICO (paper 003)
def _nico_from_trials(trials) -> tuple[np.ndarray, np.ndarray]:
    """The paper's 8 x 52 input: 7 recorded channels plus the Euclidean norm of the force, scaled to [-1, 1]."""
    X, names = trials.to_array(eps="squeeze", modalities="nico_hand", n_timepoints=52, return_names=True)
    X = np.asarray(X, dtype=np.float64)
    force = [i for i, n in enumerate(names) if n.split("/")[-1].startswith("force_")]
    if X.shape[1:] != (7, 52) or len(force) != 3:
        raise ValueError(f"expected 7 x 52 squeezes with force_x/y/z, got {X.shape[1:]} and channels {names}")
    X = np.concatenate([X, np.linalg.norm(X[:, force], axis=1, keepdims=True)], axis=1)
    lo, hi = X.min(axis=(0, 2), keepdims=True), X.max(axis=(0, 2), keepdims=True)
    X = 2 * (X - lo) / np.where(hi > lo, hi - lo, 1) - 1
    return X.astype(np.float32), np.asarray(trials.groups)


def load_nico_arrays(size: str = "tiny", *, random_state: int = 0) -> dict[str, Any]:
    """NICO squeezes ``X (n, 8, 52)``, object labels ``y`` (the class *is* the object, as in paper 003).

    Channels: finger position, thumb position, finger current, thumb current, force x, y, z and the force
    norm, each scaled to [-1, 1] over the whole corpus as the paper does (an unsupervised, label-free step).
    """
    _check_size(size)
    X, y = _nico_from_trials(simulate("nico", size=size, random_state=random_state))
    return {"X": X, "y": y, "source": f"hapticlearn.sim.simulate('nico', size={size!r}, random_state={random_state})"}


# ---------------------------------------------------------------------------- PHAC haptic images (paper 001)
_SIGNALS = ("pac", "pdc", "tac", "tdc", "e1", "e2", "e3", "e4")
_EPS = ("squeeze", "hold", "slow_slide", "fast_slide")


def _rows(signals, eps=_EPS) -> list[int]:
    return [e * len(_SIGNALS) + _SIGNALS.index(s) for e in range(len(eps)) for s in signals]


#: name -> (rows of the 32-row full image, image length, target heads); Tables II-V of paper 001.
#: The 16- and 8-row multi-modal layouts keep PAC, PDC, TAC, TDC (16) and PAC, PDC (8) of every EP: the
#: paper shows them only in its Figure 8.
HAPTIC_IMAGE_LAYOUTS = {
    "32x32": (_rows(_SIGNALS), 32, ("hardness", "thermal_conductivity", "roughness", "texture", "category")),
    "32x16": (_rows(_SIGNALS), 16, ("hardness", "thermal_conductivity", "roughness", "texture", "category")),
    "32x8": (_rows(_SIGNALS), 8, ("hardness", "thermal_conductivity", "roughness", "texture", "category")),
    "16x32": (
        _rows(("pac", "pdc", "tac", "tdc")),
        32,
        ("hardness", "thermal_conductivity", "roughness", "texture", "category"),
    ),
    "8x32": (_rows(("pac", "pdc")), 32, ("hardness", "thermal_conductivity", "roughness", "texture", "category")),
    "PACs (4x32)": (_rows(("pac",)), 32, ("roughness", "texture", "category")),
    "PDCs (4x32)": (_rows(("pdc",)), 32, ("hardness", "category")),
    "Electrodes (16x32)": (_rows(("e1", "e2", "e3", "e4")), 32, ("hardness", "category")),
    "TDCs (4x32)": (_rows(("tdc",)), 32, ("thermal_conductivity", "category")),
    "TACs (4x32)": (_rows(("tac",)), 32, ("thermal_conductivity", "category")),
}
HEAD_CLASSES = {"hardness": 6, "thermal_conductivity": 6, "roughness": 4, "texture": 3, "category": 6}


def _subsample(x: np.ndarray, length: int) -> np.ndarray:
    """Every k-th sample so that ``length`` remain (paper 001 sub-samples rather than filters)."""
    idx = np.linspace(0, x.shape[-1] - 1, length).round().astype(int)
    return x[..., idx]


def _haptic_images_from_trials(trials, length: int = 32):
    """Paper 001's 32 x ``length`` images from a simulated PHAC TrialSet, one per trial and BioTac.

    Per EP (squeeze, hold, slow slide, fast slide): the PAC's stable part (the middle third; start and end
    dropped), PDC, TAC, TDC and the 19 electrodes, every non-PAC signal cut to the EP's shortest length
    ``l_min`` from its start, then all sub-sampled to ``length``. The electrodes are reduced to four
    principal components, fitted here on every trial (as in the paper); the reproduction refits them on the
    training objects (:func:`_set_electrode_components`). Returns ``(X, groups, electrodes)``.
    """
    rows, groups = [], []
    for finger in (0, 1):
        for trial in trials:
            per_ep = []
            for ep in _EPS:
                dc = trial.signal(ep, f"biotac{finger}")
                pac = trial.signal(ep, f"biotac{finger}_pac").data[0]
                per_ep.append((dc, pac))
            rows.append(per_ep)
            groups.append(trial.object_id)
    l_min = {ep: min(r[e][0].n_samples for r in rows) for e, ep in enumerate(_EPS)}
    X = np.empty((len(rows), 32, length), dtype=np.float32)
    elec = np.empty((len(rows), 4, 19, length))
    for i, per_ep in enumerate(rows):
        for e, ep in enumerate(_EPS):
            dc, pac = per_ep[e]
            names = list(dc.ch_names)
            data = dc.data[:, : l_min[ep]]
            third = len(pac) // 3
            base = e * 8
            X[i, base + 0] = _subsample(pac[third : 2 * third], length)
            for j, ch in enumerate(("PDC", "TAC", "TDC")):
                X[i, base + 1 + j] = _subsample(data[names.index(ch)], length)
            elec[i, e] = _subsample(data[[names.index(f"E{k}") for k in range(1, 20)]], length)
    _set_electrode_components(X, elec)
    return X, np.asarray(groups), elec


def _set_electrode_components(X: np.ndarray, elec: np.ndarray, fit_rows=None) -> np.ndarray:
    """Write the four electrode principal components of every image into ``X`` (in place, rows 4-7 of each EP).

    The PCA basis is fitted on the images ``fit_rows`` only (default: all): pass the training rows so that
    test objects never shape the basis.
    """
    from sklearn.decomposition import PCA

    n, n_eps, n_electrodes, length = elec.shape
    fit = elec if fit_rows is None else elec[fit_rows]
    pca = PCA(n_components=4, random_state=0).fit(fit.transpose(0, 1, 3, 2).reshape(-1, n_electrodes))
    for e in range(n_eps):
        comps = pca.transform(elec[:, e].transpose(0, 2, 1).reshape(-1, n_electrodes)).reshape(n, length, 4)
        X[:, e * 8 + 4 : e * 8 + 8] = comps.transpose(0, 2, 1)
    return X


def load_phac_haptic_images(size: str = "tiny", *, random_state: int = 0) -> dict[str, Any]:
    """Full 32 x 32 haptic images ``X``, targets ``Y`` (hardness, thermal, roughness, texture, category), groups.

    The rows are (PAC, PDC, TAC, TDC, E1..E4 after PCA) x (squeeze, hold, slow slide, fast slide); the
    layouts of the paper's tables are row/column selections (:data:`HAPTIC_IMAGE_LAYOUTS`). As in paper 001
    the two BioTacs are two instances of a trial, and the stone and glass objects are dropped (too few).
    Grades are 0-based (hardness 0-5, thermal 0-5, roughness 0-3, texture 0-2); categories are indices into
    ``categories``. Built from the simulation, the dict also holds ``electrodes`` (the raw E1..E19 per EP,
    ``(n, 4, 19, length)``) so that the electrode PCA can be refitted on training objects only.
    """
    _check_size(size)
    trials = simulate("phac", size=size, random_state=random_state)
    keep = ~trials.objects["category"].isin(["stone", "glass"])
    kept = set(trials.objects.index[keep])
    trials = trials[[i for i, g in enumerate(trials.groups) if g in kept]]
    X, groups, electrodes = _haptic_images_from_trials(trials)
    table = trials.objects.loc[groups]
    categories = sorted(table["category"].unique().tolist())
    Y = np.column_stack(
        [table[c].to_numpy(int) - 1 for c in ("hardness", "thermal_conductivity", "roughness", "texture")]
        + [table["category"].map({c: k for k, c in enumerate(categories)}).to_numpy(int)]
    )
    return {
        "X": X,
        "Y": Y,
        "groups": groups,
        "categories": categories,
        "electrodes": electrodes,
        "source": f"hapticlearn.sim.simulate('phac', size={size!r}, random_state={random_state})",
    }


# ---------------------------------------------------------------------------- visual-tactile (paper 000)
def _one_hot(values) -> tuple[np.ndarray, list[str]]:
    names = sorted(set(values))
    return np.array([[int(v == n) for n in names] for v in values], dtype=int), names


def _mmm_from_trials(trials, preset: str, image_size: int):
    """Paired tactile / image cases and the merged colour, shape, material, category targets of paper 000."""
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
    step = max(1, 64 // image_size)
    for g in groups:
        views = trials.object_images[g]
        keys = sorted(views)
        k = seen.get(g, 0)
        seen[g] = k + 1
        img = np.asarray(views[keys[k % len(keys)]], dtype=np.float32)[::step, ::step] / 255.0
        images.append(img.transpose(2, 0, 1))
    Y = np.hstack([colour, shape, material, category])
    tasks = [
        ("colour", len(colours), "multilabel"),
        ("shape", len(shapes), "multilabel"),
        ("material", material.shape[1], "multilabel"),
        ("category", len(objects), "multiclass"),
    ]
    return np.asarray(tactile, dtype=np.float32), np.stack(images).astype(np.float32), Y, groups, tasks


def load_mmm_arrays(preset: str = "phac2", size: str = "tiny", *, random_state: int = 0) -> dict[str, Any]:
    """Paired tactile ``(n, C, T)`` and image ``(n, 3, s, s)`` cases with the merged multi-hot targets of 000.

    PHAC-2: 32 x 150 (PDC, PAC, TDC, TAC and four electrode groups in each of four EPs, BioTac 0), the 24
    adjectives; VHAC: 4 x 300 (PDC and PAC of both NumaTacs), the 8 material attributes. Trial ``k`` of an
    object is paired with its view ``k`` (cycling). Colour and shape are one-hot blocks scored as multi-label.
    """
    _check_size(size)
    if preset not in ("phac2", "vhac"):
        raise ValueError(f"preset must be 'phac2' or 'vhac', got {preset!r}")
    sim_name = "phac" if preset == "phac2" else "vhac"
    image_size = 32 if size == "tiny" else 64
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
