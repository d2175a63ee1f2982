"""Haptic adjectives from physical parameters through a panel of simulated raters (PHAC-1's protocol).

Each adjective has a *perceptual score*: a fixed linear combination of standardised physical
parameters (``soft`` is low log-stiffness, ``cool`` is high log-effusivity, ``fuzzy`` is
fibrousness…) plus an object-specific idiosyncrasy for the evaluative words (``nice``,
``unpleasant``). Each simulated rater perceives the score with their own noise and says "yes"
above their own threshold; a strict majority of the panel makes the label positive, as PHAC-1's
majority vote did (paper 004). The mean thresholds are calibrated once, on a fixed reference
catalogue, so that every adjective's prevalence is close to PHAC-2's (but at least 8 %, so that
none is always off in a 60-object corpus).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd

__all__ = ["PHAC2_ADJECTIVES", "VHAC_MATERIALS", "rate_adjectives"]

#: The 24 PHAC-2 adjectives (alphabetical, as in the Penn files).
PHAC2_ADJECTIVES = (
    "absorbent",
    "bumpy",
    "compressible",
    "cool",
    "crinkly",
    "fuzzy",
    "hairy",
    "hard",
    "metallic",
    "nice",
    "porous",
    "rough",
    "scratchy",
    "slippery",
    "smooth",
    "soft",
    "solid",
    "springy",
    "squishy",
    "sticky",
    "textured",
    "thick",
    "thin",
    "unpleasant",
)

#: Eight material attributes a pressure-only NumaTac can ground (VHAC, paper 000, Table 3 names
#: eight; its contents are not in the text we have, so this set is ours: no thermal words).
VHAC_MATERIALS = ("hard", "soft", "compressible", "springy", "squishy", "solid", "smooth", "textured")

# PHAC-2 positives per adjective out of 60 objects (Penn labels), the prevalence targets.
_PHAC2_POSITIVES = {
    "absorbent": 11,
    "bumpy": 3,
    "compressible": 23,
    "cool": 9,
    "crinkly": 2,
    "fuzzy": 7,
    "hairy": 5,
    "hard": 23,
    "metallic": 3,
    "nice": 1,
    "porous": 7,
    "rough": 10,
    "scratchy": 6,
    "slippery": 9,
    "smooth": 28,
    "soft": 15,
    "solid": 25,
    "springy": 7,
    "squishy": 24,
    "sticky": 1,
    "textured": 18,
    "thick": 11,
    "thin": 2,
    "unpleasant": 1,
}
_MIN_PREVALENCE = 0.08

# Weights on standardised features: k=log stiffness, h=thickness, e=log effusivity, r=log roughness,
# w=log wavelength (coarseness), f=fibrousness, p=porosity, s=stickiness, m=kinetic friction,
# d=damping, i=idiosyncrasy (object-specific, unobservable by touch alone).
_WEIGHTS = {
    "absorbent": {"p": 1.0, "f": 0.6, "k": -0.4},
    "bumpy": {"w": 1.0, "r": 0.7},
    "compressible": {"k": -1.0, "h": 0.3},
    "cool": {"e": 1.0},
    "crinkly": {"h": -1.0, "k": 0.3, "i": 0.5},
    "fuzzy": {"f": 1.0, "r": 0.3},
    "hairy": {"f": 1.0, "w": 0.3},
    "hard": {"k": 1.0},
    "metallic": {"e": 1.0, "r": -0.3},
    "nice": {"k": -0.4, "f": 0.4, "r": -0.3, "i": 0.8},
    "porous": {"p": 1.0, "r": 0.3},
    "rough": {"r": 1.0, "w": 0.2},
    "scratchy": {"r": 0.8, "k": 0.4, "w": -0.3},
    "slippery": {"m": -1.0, "s": -0.5, "r": -0.4},
    "smooth": {"r": -1.0, "f": -0.3},
    "soft": {"k": -1.0, "f": 0.3},
    "solid": {"k": 0.8, "h": 0.4, "p": -0.3},
    "springy": {"k": -0.6, "d": -0.6, "h": 0.3},
    "squishy": {"k": -1.0, "d": 0.4, "h": 0.3},
    "sticky": {"s": 1.0, "m": 0.4},
    "textured": {"r": 0.8, "w": 0.5},
    "thick": {"h": 1.0},
    "thin": {"h": -1.0},
    "unpleasant": {"s": 0.6, "r": 0.4, "i": -0.8},
}


def _features(objects: pd.DataFrame) -> dict[str, np.ndarray]:
    return {
        "k": np.log10(objects["stiffness"].to_numpy(float)),
        "h": objects["thickness_mm"].to_numpy(float),
        "e": np.log10(objects["effusivity"].to_numpy(float)),
        "r": np.log10(objects["roughness_um"].to_numpy(float)),
        "w": np.log10(objects["texture_wavelength_mm"].to_numpy(float)),
        "f": objects["fibrousness"].to_numpy(float),
        "p": objects["porosity"].to_numpy(float),
        "s": objects["stickiness"].to_numpy(float),
        "m": objects["friction_kinetic"].to_numpy(float),
        "d": objects["damping"].to_numpy(float),
    }


def _idiosyncrasy(objects: pd.DataFrame) -> np.ndarray:
    """A per-object taste term, a deterministic function of the object id (independent of the panel)."""
    out = np.empty(len(objects))
    for j, oid in enumerate(objects.index):
        seed = [int(b) for b in str(oid).encode()]
        out[j] = np.random.default_rng(seed).normal()
    return out


def _raw_scores(objects: pd.DataFrame, stats: dict[str, tuple[float, float]]) -> dict[str, np.ndarray]:
    feats = _features(objects)
    z = {key: (val - stats[key][0]) / stats[key][1] for key, val in feats.items()}
    z["i"] = _idiosyncrasy(objects)
    return {adj: sum(wt * z[key] for key, wt in weights.items()) for adj, weights in _WEIGHTS.items()}


@lru_cache(maxsize=1)
def _calibration() -> tuple[dict[str, tuple[float, float]], dict[str, float], dict[str, float]]:
    """Feature standardisation, mean thresholds and score scales from a fixed reference catalogue."""
    from ._objects import make_objects

    reference = make_objects(2000, difficulty="medium", random_state=20240601)  # fixed: thresholds stay put
    feats = _features(reference)
    stats = {key: (float(v.mean()), float(v.std()) or 1.0) for key, v in feats.items()}
    scores = _raw_scores(reference, stats)
    thresholds, scales = {}, {}
    for adj, s in scores.items():
        prevalence = max(_PHAC2_POSITIVES[adj] / 60.0, _MIN_PREVALENCE)
        thresholds[adj] = float(np.quantile(s, 1.0 - prevalence))
        scales[adj] = float(s.std()) or 1.0
    return stats, thresholds, scales


def rate_adjectives(
    objects: pd.DataFrame,
    *,
    adjectives: tuple[str, ...] = PHAC2_ADJECTIVES,
    n_raters: int = 10,
    rater_noise: float = 1.0,
    random_state: int | None = 0,
) -> pd.DataFrame:
    """Binary adjective labels by majority vote of ``n_raters`` simulated raters.

    Parameters
    ----------
    objects : DataFrame
        A catalogue from :func:`~hapticlearn.sim.make_objects` (needs its physical columns).
    adjectives : tuple of str
        Which adjectives to rate (default: PHAC-2's 24; :data:`VHAC_MATERIALS` for VHAC).
    n_raters : int
        Panel size; a label is positive when more than half the raters say yes.
    rater_noise : float
        Scales each rater's threshold offset (sd 0.25 score units) and perception noise (sd 0.35).
    random_state : int, optional
        Seed of the panel.

    Returns
    -------
    DataFrame of 0/1, indexed like ``objects``, one column per adjective.
    """
    unknown = [a for a in adjectives if a not in _WEIGHTS]
    if unknown:
        raise ValueError(f"unknown adjectives {unknown}; choose from {sorted(_WEIGHTS)}")
    if n_raters < 1:
        raise ValueError(f"n_raters must be >= 1, got {n_raters}")
    stats, thresholds, scales = _calibration()
    scores = _raw_scores(objects, stats)
    rng = np.random.default_rng([0 if random_state is None else int(random_state), 202])
    out = {}
    for adj in adjectives:
        s = scores[adj] / scales[adj]
        own_threshold = thresholds[adj] / scales[adj] + rng.normal(0, 0.25 * rater_noise, (n_raters, 1))
        perceived = s[None, :] + rng.normal(0, 0.35 * rater_noise, (n_raters, len(s)))
        votes = (perceived > own_threshold).sum(axis=0)
        out[adj] = (votes > n_raters / 2).astype(np.int8)
    return pd.DataFrame(out, index=objects.index)
