"""Calibration of the simulator against the real corpora: the same statistics on both, side by side.

It lives in ``evaluation``, above ``sim``: the report simulates corpora and scores them with
:class:`~hapticlearn.evaluation.Evaluation`, which itself builds its simulated tasks with ``sim``.

:func:`calibrate_simulator` computes, on a simulated corpus and on every real corpus present, (a) the PHAC static
features in penn mode against the stored Penn PHAC-2 features (per-feature Kolmogorov–Smirnov distance,
intra-class correlation over objects, best single-feature AUC per adjective on held-out objects); (b) raw
HOLD statistics against the 60 real HOLD trials and slide PAC spectra against the 1000 real slides;
(c) difficulty parity: one honest pipeline (static features + logistic regression, objects held out) on
simulated and on real adjectives, and the best one-feature depth-3 tree on each simulated grade against
its real adjective counterparts; (d) the ``vt`` preset against VT60 with the same simple baselines.
:func:`sim_to_real` trains on simulated Penn-style features and tests on the real ones.

Every number is computed the same way on both sides, so a gap is the simulator's, not the method's.
A real corpus that is absent is skipped, and the report says so.
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

logger = logging.getLogger(__name__)

__all__ = [
    "CalibrationReport",
    "GRADE_COUNTERPARTS",
    "PENN_EPS_SIM",
    "calibrate_simulator",
    "held_out_single_feature_auc",
    "icc",
    "ks_distance",
    "signed_log",
    "sim_penn_features",
    "sim_to_real",
    "single_feature_tree_f1",
    "hold_statistics",
    "slide_statistics",
]

#: The four EPs of the stored Penn features, by their hapticlearn names (the simulator also has ``tap``).
PENN_EPS_SIM = ("squeeze", "hold", "slow_slide", "fast_slide")
#: Simulated graded label -> its real adjective counterparts (issue 16).
GRADE_COUNTERPARTS = {
    "hardness": ("hard", "soft", "squishy", "compressible"),
    "thermal_conductivity": ("cool", "metallic"),
    "roughness": ("rough", "smooth"),
    "texture": ("textured", "fuzzy", "hairy"),
}
_PAC_BANDS = ((10.0, 50.0), (50.0, 150.0), (150.0, 400.0), (400.0, 700.0))


# -- statistics on arrays (pure functions, golden-tested) ---------------------------------------------------
def signed_log(X) -> np.ndarray:
    """``sign(x) · log1p(|x|)``, non-finite values as 0: tames the Penn columns' range (up to ~3e12)."""
    X = np.asarray(X, dtype=float)
    out = np.sign(X) * np.log1p(np.abs(X))
    return np.where(np.isfinite(out), out, 0.0)


def ks_distance(a, b) -> float:
    """Two-sample Kolmogorov–Smirnov statistic between the finite values of ``a`` and ``b`` (NaN if one is empty)."""
    from scipy.stats import ks_2samp

    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if not a.size or not b.size:
        return float("nan")
    return float(ks_2samp(a, b).statistic)


def icc(values, groups) -> float:
    """One-way intra-class correlation ICC(1): the share of a feature's variance that is between objects.

    ``(MSB − MSW) / (MSB + (k − 1) MSW)`` with ``k`` the mean number of trials per object; 1 means every trial of
    an object reads the same, 0 that objects are no more alike than any two trials. NaN for a constant feature.
    """
    x = np.asarray(values, dtype=float)
    g = np.asarray(groups, dtype=object)
    keep = np.isfinite(x)
    x, g = x[keep], g[keep]
    labels, inv = np.unique(g, return_inverse=True)
    n_groups = labels.size
    if n_groups < 2 or x.size <= n_groups:
        return float("nan")
    counts = np.bincount(inv)
    means = np.bincount(inv, weights=x) / counts
    grand = x.mean()
    ss_between = float((counts * (means - grand) ** 2).sum())
    ss_within = float(((x - means[inv]) ** 2).sum())
    msb = ss_between / (n_groups - 1)
    msw = ss_within / (x.size - n_groups)
    k = x.size / n_groups
    den = msb + (k - 1) * msw
    return float("nan") if den <= 0 else float((msb - msw) / den)


def _auc_columns(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """AUC of every column of ``X`` as a score for the 0/1 ``y`` (Mann–Whitney, ties halved)."""
    from scipy.stats import rankdata

    pos = y == 1
    n_pos, n_neg = int(pos.sum()), int((~pos).sum())
    if not n_pos or not n_neg:
        return np.full(X.shape[1], np.nan)
    ranks = rankdata(X, axis=0)
    return (ranks[pos].sum(axis=0) - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg)


def held_out_single_feature_auc(X, y, groups, *, n_splits: int = 5, random_state: int = 0) -> tuple[float, int]:
    """Best single-feature AUC on held-out objects: mean test AUC and the most often chosen column.

    On each object-grouped fold the column and its direction are chosen on the training objects (largest
    ``|AUC − 0.5|``); the test AUC of that choice is recorded. Folds without both classes in test are skipped.
    """
    from ..model_selection import ObjectGroupKFold

    X = np.asarray(X, dtype=float)
    y = np.asarray(y).astype(int)
    groups = np.asarray(groups, dtype=object)
    n_splits = min(n_splits, np.unique(groups).size)
    scores, chosen = [], []
    for train, test in ObjectGroupKFold(n_splits, random_state=random_state).split(X, y, groups):
        auc_train = _auc_columns(X[train], y[train])
        if np.all(np.isnan(auc_train)):
            continue
        j = int(np.nanargmax(np.abs(auc_train - 0.5)))
        auc_test = _auc_columns(X[test][:, [j]], y[test])[0]
        if np.isnan(auc_test):
            continue
        scores.append(auc_test if auc_train[j] >= 0.5 else 1.0 - auc_test)
        chosen.append(j)
    if not scores:
        return float("nan"), -1
    return float(np.mean(scores)), int(np.bincount(chosen).argmax())


def single_feature_tree_f1(
    X, y, groups, *, n_splits: int = 5, max_depth: int = 3, random_state: int = 0
) -> tuple[float, int, float]:
    """Best one-feature depth-3 tree: ``(weighted F1, column, majority-baseline F1)`` with objects held out.

    Every column alone feeds a ``DecisionTreeClassifier(max_depth=3)``; its weighted F1 is pooled over the
    object-grouped folds; the best column is reported (an upper bound for one scalar, the same on both sides).
    """
    from sklearn.metrics import f1_score
    from sklearn.tree import DecisionTreeClassifier

    from ..model_selection import ObjectGroupKFold

    X = np.asarray(X, dtype=float)
    y = np.asarray(y)
    groups = np.asarray(groups, dtype=object)
    n_splits = min(n_splits, np.unique(groups).size)
    folds = list(ObjectGroupKFold(n_splits, random_state=random_state).split(X, y, groups))
    best, best_j = -1.0, -1
    for j in range(X.shape[1]):
        pred = np.empty_like(y)
        for train, test in folds:
            tree = DecisionTreeClassifier(max_depth=max_depth, random_state=random_state)
            pred[test] = tree.fit(X[train, j : j + 1], y[train]).predict(X[test, j : j + 1])
        f1 = float(f1_score(y, pred, average="weighted", zero_division=0))
        if f1 > best:
            best, best_j = f1, j
    majority = np.empty_like(y)
    for train, test in folds:
        values, counts = np.unique(y[train], return_counts=True)
        majority[test] = values[np.argmax(counts)]
    return best, best_j, float(f1_score(y, majority, average="weighted", zero_division=0))


# -- feature tables ------------------------------------------------------------------------------------------
def sim_penn_features(trials, *, eps: tuple[str, ...] = PENN_EPS_SIM) -> pd.DataFrame:
    """Penn-mode static features of a simulated PHAC corpus, columns named like ``PennFeatures.static``.

    The simulator's ``tap`` EP is the baseline (Penn used the arm's start-position phase before contact).
    """
    from ..features import PHACStaticFeatures

    fx = PHACStaticFeatures(mode="penn", eps=list(eps), baseline_ep="tap")
    X = fx.fit_transform(trials)
    return pd.DataFrame(X, index=pd.Index(trials.trial_ids, name="trial_id"), columns=list(fx.penn_names_))


def _central(x: np.ndarray, share: float = 0.8) -> np.ndarray:
    n = x.shape[-1]
    cut = int(n * (1 - share) / 2)
    return x[..., cut : n - cut]


def _robust_noise(x: np.ndarray) -> float:
    """Sample-to-sample noise of a series: MAD of its first difference, as a standard deviation."""
    d = np.diff(x.astype(float))
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(2))


def _band_powers(pac: np.ndarray, fs: float) -> dict[str, float]:
    from scipy.signal import welch

    f, p = welch(pac.astype(float) - pac.mean(), fs=fs, nperseg=min(512, pac.size))
    out = {}
    for lo, hi in _PAC_BANDS:
        band = (f >= lo) & (f < hi)
        out[f"pac_logpow_{lo:.0f}_{hi:.0f}Hz"] = float(np.log10(p[band].sum() + 1e-12))
    return out


def hold_statistics(trials, *, ep: str = "hold", fingers: tuple[str, ...] = ("biotac0", "biotac1")) -> pd.DataFrame:
    """Raw-signal statistics of one EP, one row per trial and finger, on the central 80 % of its frames.

    Levels (median counts) and noise (MAD of the first difference) of PDC, TDC, TAC and PAC; PAC band powers
    (log10, Welch); electrode spread (sd over the 19 electrodes' medians) and mean electrode level.
    """
    rows = []
    for trial in trials:
        for finger in fingers:
            if finger not in trial.modalities(ep):
                continue
            sig = trial.signal(ep, finger)
            names = list(sig.ch_names)
            data = _central(np.asarray(sig.data, dtype=float))
            row: dict[str, Any] = {"trial_id": trial.trial_id, "object_id": trial.object_id, "finger": finger}
            for ch in ("PDC", "TDC", "TAC"):
                x = data[names.index(ch)]
                row[f"{ch.lower()}_level"] = float(np.median(x))
                row[f"{ch.lower()}_noise"] = _robust_noise(x)
            elec = data[[names.index(f"E{i}") for i in range(1, 20)]]
            med = np.median(elec, axis=1)
            row["electrode_spread"] = float(np.std(med))
            row["electrode_level"] = float(np.mean(med))
            pac_sig = trial.signal(ep, f"{finger}_pac")
            pac = _central(np.asarray(pac_sig.data, dtype=float).ravel())
            row["pac_level"] = float(np.median(pac))
            row["pac_noise"] = _robust_noise(pac)
            row.update(_band_powers(pac, float(pac_sig.sfreq)))
            rows.append(row)
    return pd.DataFrame(rows)


def slide_statistics(trials, roughness, *, ep: str, finger: str = "biotac0") -> pd.DataFrame:
    """PAC of one slide EP per trial: sd and band powers, beside the trial's roughness (``roughness[object]``)."""
    rows = []
    for trial in trials:
        pac_sig = trial.signal(ep, f"{finger}_pac")
        pac = _central(np.asarray(pac_sig.data, dtype=float).ravel())
        row = {"trial_id": trial.trial_id, "object_id": trial.object_id, "roughness": roughness[trial.object_id]}
        row["pac_sd"] = float(np.std(pac))
        row.update(_band_powers(pac, float(pac_sig.sfreq)))
        rows.append(row)
    return pd.DataFrame(rows)


# -- the report ----------------------------------------------------------------------------------------------
@dataclass
class CalibrationReport:
    """What :func:`calibrate_simulator` measured: the tidy ``table``, the Markdown ``summary``, figures, skips."""

    table: pd.DataFrame
    summary: str
    figures: dict[str, Path] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    cpu_s: float = 0.0
    wall_s: float = 0.0

    def parity(self) -> pd.DataFrame:
        """The difficulty-parity rows (honest F1, graded one-feature trees)."""
        return self.table[self.table["section"] == "parity"].reset_index(drop=True)


def _row(section, statistic, item, simulated, real, note="") -> dict:
    sim = float(simulated) if simulated is not None else np.nan
    rea = float(real) if real is not None else np.nan
    return {
        "section": section,
        "statistic": statistic,
        "item": item,
        "simulated": sim,
        "real": rea,
        "difference": sim - rea,
        "note": note,
    }


def _honest_pipeline():
    from sklearn.impute import SimpleImputer
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import FunctionTransformer, StandardScaler

    return make_pipeline(
        FunctionTransformer(signed_log),
        SimpleImputer(),
        StandardScaler(),
        LogisticRegression(C=0.1, class_weight="balanced", max_iter=2000),
    )


def honest_f1(X, Y, groups, trial_ids, labels, *, data: str, random_state: int = 0, n_repeats: int = 2) -> pd.Series:
    """F1 per label of the honest pipeline (signed log, standardise, logistic regression) through
    :class:`~hapticlearn.evaluation.Evaluation` with the per-adjective object split of paper 004."""
    from ..model_selection import AdjectiveStratifiedObjectSplit
    from ._evaluation import Evaluation
    from ._task import Task, TaskData

    Y = np.asarray(Y).astype(int)
    groups = np.asarray(groups, dtype=object)
    # a label needs two positive and two negative objects for both sides of a split; the others are NaN
    keep = [j for j in range(Y.shape[1])
            if 2 <= np.unique(groups[Y[:, j] == 1]).size <= np.unique(groups).size - 2]  # fmt: skip
    if not keep:
        return pd.Series(np.nan, index=[str(a) for a in labels])
    td = TaskData(np.asarray(X, dtype=float), Y[:, keep], np.asarray(labels, dtype=object)[keep], groups,
                  trial_ids)  # fmt: skip
    task = Task(f"calibrate/{data}-adjectives", dataset=f"calibrate:{data}", target="adjectives",
                kind="multilabel", data=data, loader=lambda data_home=None: td)  # fmt: skip
    protocol = AdjectiveStratifiedObjectSplit(n_repeats=n_repeats, random_state=random_state)
    ev = Evaluation(task, protocol=protocol, scoring=["f1"], random_state=random_state, baselines=False, data=td)
    summary = ev.run({"logreg": _honest_pipeline()}).summary(ci=False)
    rows = summary[(summary["pipeline"] == "logreg") & (summary["metric"] == "f1") & (summary["label"] != "")]
    return rows.set_index("label")["mean"].reindex([str(a) for a in labels])


def _load_real(name: str, data_home):
    from ..datasets import DatasetNotFoundError, load_dataset

    try:
        return load_dataset(name, data_home=data_home), ""
    except (DatasetNotFoundError, FileNotFoundError) as exc:
        return None, f"{name} absent ({str(exc).splitlines()[0][:160]})"


def _phac_section(sim_feats, sim_trials, real, rows, figs, out, random_state):
    """(a) per-feature KS and ICC, per-adjective best held-out single-feature AUC; (c) parity."""
    common = [c for c in sim_feats.columns if c in real.static.columns]
    Xs = sim_feats[common].to_numpy(float)
    Xr = real.static[common].to_numpy(float)
    gs, gr = np.asarray(sim_trials.groups, dtype=object), real.groups
    ks, icc_s, icc_r = [], [], []
    for j, col in enumerate(common):
        ks.append(ks_distance(Xs[:, j], Xr[:, j]))
        icc_s.append(icc(Xs[:, j], gs))
        icc_r.append(icc(Xr[:, j], gr))
        rows.append(_row("phac_features", "ks_distance", col, ks[-1], 0.0, "0 = same distribution"))
        rows.append(_row("phac_features", "icc", col, icc_s[-1], icc_r[-1]))
    Ys, adj_s = sim_trials.labels("adjectives")
    adj_s = [str(a) for a in adj_s]
    Yr = real.labels()
    adjectives = [a for a in real.adjective_names if a in adj_s]
    auc = {}
    for a in adjectives:
        ys = Ys[:, adj_s.index(a)]
        yr = Yr[:, real.adjective_names.index(a)]
        a_s, _ = held_out_single_feature_auc(signed_log(Xs), ys, gs, random_state=random_state)
        a_r, _ = held_out_single_feature_auc(signed_log(Xr), yr, gr, random_state=random_state)
        auc[a] = (a_s, a_r)
        rows.append(_row("phac_features", "best_single_feature_auc", a, a_s, a_r, "held-out objects"))
    # (c) parity: the honest pipeline on both
    f1_s = honest_f1(Xs, Ys[:, [adj_s.index(a) for a in adjectives]], gs, sim_trials.trial_ids, adjectives,
                     data="simulated", random_state=random_state)  # fmt: skip
    f1_r = honest_f1(Xr, Yr[:, [real.adjective_names.index(a) for a in adjectives]], gr, real.trial_ids,
                     adjectives, data="real", random_state=random_state)  # fmt: skip
    pos_s = sim_trials.objects.reindex(np.unique(gs)).index  # objects
    n_pos_s = {a: int(sim_trials.multilabels["adjectives"].loc[pos_s, a].sum()) for a in adjectives}
    n_pos_r = {a: int(real.adjectives[a].sum()) for a in adjectives}
    matched = [a for a in adjectives if n_pos_s[a] >= 2 and n_pos_r[a] >= 2]
    for a in adjectives:
        rows.append(_row("parity", "honest_f1", a, f1_s[a], f1_r[a],
                         f"positive objects sim {n_pos_s[a]}, real {n_pos_r[a]}"))  # fmt: skip
    note = f"{len(matched)} adjectives, >= 2 positive objects on both sides; target |diff| <= 0.07"
    rows.append(_row("parity", "honest_f1_mean", "matched", f1_s[matched].mean(), f1_r[matched].mean(), note))
    rows.append(_row("parity", "honest_f1_mean", "all", f1_s.mean(), f1_r.mean(), f"{len(adjectives)} adjectives"))
    # graded labels: best one-feature depth-3 tree, simulated grade vs real counterparts
    grades = {}
    for grade, counterparts in GRADE_COUNTERPARTS.items():
        if grade not in sim_trials.objects.columns:
            continue
        yg, _ = sim_trials.labels(grade)
        f_s, j_s, maj_s = single_feature_tree_f1(Xs, yg, gs, random_state=random_state)
        real_best = []
        for a in counterparts:
            f_r, j_r, maj_r = single_feature_tree_f1(Xr, Yr[:, real.adjective_names.index(a)], gr,
                                                     random_state=random_state)  # fmt: skip
            real_best.append(f_r)
            rows.append(_row("parity", "tree1_f1_real_counterpart", f"{grade}<-{a}", np.nan, f_r,
                             f"feature {common[j_r]}; majority {maj_r:.2f}"))  # fmt: skip
        best_real = float(np.max(real_best))
        grades[grade] = (f_s, best_real, maj_s)
        rows.append(_row("parity", "tree1_f1_grade", grade, f_s, best_real,
                         f"sim feature {common[j_s]}; sim majority {maj_s:.2f}; target diff <= 0.10"))  # fmt: skip
    figs.update(_phac_figures(out, common, np.array(ks), np.array(icc_s), np.array(icc_r), auc, f1_s, f1_r, grades))


def _hold_section(sim_trials, real_hold, rows, figs, out):
    st_s = hold_statistics(sim_trials)
    st_r = hold_statistics(real_hold)
    stats = [c for c in st_s.columns if c not in ("trial_id", "object_id", "finger")]
    med = {}
    for c in stats:
        med[c] = (float(st_s[c].median()), float(st_r[c].median()))
        rows.append(_row("hold_raw", "median", c, *med[c], f"IQR sim {_iqr(st_s[c])}, real {_iqr(st_r[c])}"))
        rows.append(_row("hold_raw", "ks_distance", c, ks_distance(st_s[c], st_r[c]), 0.0))
    figs["sim_hold"] = _hold_figure(out, st_s, st_r, stats)


def _iqr(x: pd.Series) -> str:
    q = np.nanpercentile(x.to_numpy(float), [25, 75])
    return f"{q[0]:.3g}–{q[1]:.3g}"


def _slide_section(sim_trials, real_slides, rows, figs, out, max_slides):
    from scipy.stats import spearmanr

    rough_s = sim_trials.objects["roughness"].to_dict()
    st_s = slide_statistics(sim_trials, rough_s, ep="slow_slide")
    idx = np.arange(len(real_slides))
    if max_slides is not None and len(idx) > max_slides:
        idx = idx[:: int(np.ceil(len(idx) / max_slides))]
    subset = real_slides[idx.tolist()] if hasattr(real_slides, "__getitem__") else real_slides
    rough_r = real_slides.objects["roughness_ordinal"].to_dict()
    st_r = slide_statistics(subset, rough_r, ep="slide")
    for c in [c for c in st_s.columns if c.startswith("pac_")]:
        rho_s = spearmanr(st_s["roughness"], st_s[c]).statistic
        rho_r = spearmanr(st_r["roughness"], st_r[c]).statistic
        note = f"sim grade 1-4 ({len(st_s)} slow slides); real ordinal 0-2 ({len(st_r)} slides)"
        rows.append(_row("slide_raw", "spearman_vs_roughness", c, rho_s, rho_r, note))
        rows.append(_row("slide_raw", "median", c, st_s[c].median(), st_r[c].median()))
    figs["sim_slide"] = _slide_figure(out, st_s, st_r)


def _vt_baselines(trials) -> dict[str, float]:
    """Category accuracy of two simple baselines with objects held out: 16×16 tactile thumbnails + logistic
    regression (per touch), and the median centre colour of the photos + 3-NN (per photo)."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.neighbors import KNeighborsClassifier
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    from ..model_selection import ObjectGroupKFold

    y, classes = trials.labels("category")
    groups = np.asarray(trials.groups, dtype=object)
    thumbs = np.stack([_thumb(np.asarray(t.image("tactile"))) for t in trials])
    acc_touch = []
    for train, test in ObjectGroupKFold(5, random_state=0).split(thumbs, y, groups):
        model = make_pipeline(StandardScaler(), LogisticRegression(C=0.1, max_iter=2000))
        acc_touch.append(float((model.fit(thumbs[train], y[train]).predict(thumbs[test]) == y[test]).mean()))
    cat = trials.objects["category"]
    feats, ys, gs = [], [], []
    for oid, views in trials.object_images.items():
        for img in views.values():
            a = np.asarray(img, dtype=float)
            h, w = a.shape[:2]
            centre = a[h // 3 : 2 * h // 3, w // 3 : 2 * w // 3].reshape(-1, a.shape[2] if a.ndim == 3 else 1)
            feats.append(np.median(centre, axis=0))
            ys.append(cat[oid])
            gs.append(oid)
    out = {"touch_thumbnail_logreg": float(np.mean(acc_touch)), "chance": 1.0 / len(classes)}
    if feats:
        F, Y, G = np.stack(feats), np.asarray(ys), np.asarray(gs, dtype=object)
        acc_photo = []
        for train, test in ObjectGroupKFold(5, random_state=0).split(F, Y, G):
            knn = KNeighborsClassifier(3).fit(F[train], Y[train])
            acc_photo.append(float((knn.predict(F[test]) == Y[test]).mean()))
        out["photo_centre_colour_3nn"] = float(np.mean(acc_photo))
    return out


def _thumb(img: np.ndarray, size: int = 16) -> np.ndarray:
    a = img.astype(float)
    if a.ndim == 3:
        a = a.mean(axis=2)
    h, w = a.shape
    a = a[: h - h % size, : w - w % size]
    return a.reshape(size, a.shape[0] // size, size, a.shape[1] // size).mean(axis=(1, 3)).ravel()


def calibrate_simulator(
    out: str | os.PathLike | None = None,
    *,
    size: str = "default",
    difficulty: str | None = None,
    random_state: int = 0,
    data_home: str | os.PathLike | None = None,
    parts: tuple[str, ...] = ("phac", "hold", "slide", "vt"),
    max_slides: int | None = 250,
    overwrite: bool = False,
    sim_trials=None,
    sim_features: pd.DataFrame | None = None,
) -> CalibrationReport:
    """The calibration report: simulated vs real statistics, side by side; written under ``out`` if given.

    Parameters
    ----------
    out : path, optional
        Folder for ``calibration.csv`` (the tidy table), ``calibration.md`` and the PNG figures.
    size, difficulty, random_state
        The simulated ``phac`` and ``vt`` corpora (:func:`~hapticlearn.sim.simulate`; ``difficulty=None`` is
        the simulator's default).
    data_home : path, optional
        Where the real corpora are (default ``$HAPTICLEARN_DATA``); each absent one is skipped and named.
    parts : tuple of {"phac", "hold", "slide", "vt"}
        Sections to compute (``phac`` includes the difficulty parity).
    max_slides : int, optional
        Evenly spaced subset of the 1000 real slides read for the PAC statistics (``None``: all).
    overwrite : bool
        Replace an existing ``calibration.csv`` under ``out``.
    sim_trials, sim_features : optional
        A simulated ``phac`` corpus and its :func:`sim_penn_features`, to reuse instead of generating them.
    """
    from ..sim import simulate

    unknown = set(parts) - {"phac", "hold", "slide", "vt"}
    if unknown:
        raise ValueError(f"parts: unknown sections {sorted(unknown)}; choose from phac, hold, slide, vt")
    out_path = Path(out) if out is not None else None
    if out_path is not None and (out_path / "calibration.csv").exists() and not overwrite:
        raise FileExistsError(f"{out_path / 'calibration.csv'} exists; pass overwrite=True or choose another out")
    t0, c0 = time.perf_counter(), time.process_time()
    kw = {} if difficulty is None else {"difficulty": difficulty}
    rows: list[dict] = []
    figs: dict[str, Path] = {}
    skipped: dict[str, str] = {}
    fig_dir = out_path
    real: dict[str, Any] = {}
    for part, name in (("phac", "phac2-penn-bolt-features"), ("hold", "pr2-biotac-hold-6obj"),
                       ("slide", "biotac-slide-20mat"), ("vt", "vt60-visuotactile")):  # fmt: skip
        if part in parts:
            real[part], why = _load_real(name, data_home)
            if real[part] is None:
                skipped[name] = why
    if sim_trials is None and any(real.get(p) is not None for p in ("phac", "hold", "slide")):
        sim_trials = simulate("phac", size=size, random_state=random_state, **kw)  # only when compared
    if real.get("phac") is not None:
        if sim_features is None:
            sim_features = sim_penn_features(sim_trials)
        _phac_section(sim_features, sim_trials, real["phac"], rows, figs, fig_dir, random_state)
    if real.get("hold") is not None:
        _hold_section(sim_trials, real["hold"], rows, figs, fig_dir)
    if real.get("slide") is not None:
        _slide_section(sim_trials, real["slide"], rows, figs, fig_dir, max_slides)
    if real.get("vt") is not None:
        vt = simulate("vt", size=size, random_state=random_state, **kw)
        b_s, b_r = _vt_baselines(vt), _vt_baselines(real["vt"])
        for k in b_s:
            rows.append(_row("vt", "accuracy", k, b_s[k], b_r.get(k), "category, objects held out (5 folds)"))
    table = pd.DataFrame(rows, columns=["section", "statistic", "item", "simulated", "real", "difference", "note"])
    figs = {k: v for k, v in figs.items() if v is not None}
    report = CalibrationReport(table, "", figs, skipped, time.process_time() - c0, time.perf_counter() - t0)
    report.summary = _summary(report, size=size, difficulty=difficulty, random_state=random_state)
    if out_path is not None:
        out_path.mkdir(parents=True, exist_ok=True)
        _write_text(out_path / "calibration.csv", table.to_csv(index=False))
        _write_text(out_path / "calibration.md", report.summary)
    return report


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _summary(report: CalibrationReport, *, size, difficulty, random_state) -> str:
    t = report.table
    lines = [
        "# Simulator calibration report",
        "",
        f"Simulated: `phac`/`vt` presets, size `{size}`, difficulty `{difficulty or 'default'}`, seed {random_state}. "
        f"CPU {report.cpu_s:.0f} s, wall {report.wall_s:.0f} s.",
        "",
    ]
    for name, why in report.skipped.items():
        lines.append(f"- **skipped** {name}: {why}")
    par = t[t["section"] == "parity"]
    if len(par):
        lines += ["", "## Difficulty parity", "", "| statistic | item | simulated | real | difference |",
                  "| --- | --- | ---: | ---: | ---: |"]  # fmt: skip
        for r in par[par["statistic"].isin(["honest_f1_mean", "tree1_f1_grade"])].itertuples():
            lines.append(f"| {r.statistic} | {r.item} | {r.simulated:.3f} | {r.real:.3f} | {r.difference:+.3f} |")
    feats = t[t["section"] == "phac_features"]
    if len(feats):
        ks = feats[feats["statistic"] == "ks_distance"]["simulated"]
        ic = feats[feats["statistic"] == "icc"]
        auc = feats[feats["statistic"] == "best_single_feature_auc"]
        lines += [
            "",
            "## PHAC penn-mode static features",
            "",
            f"- KS distance over {len(ks)} features: median {ks.median():.2f}, share > 0.5: {(ks > 0.5).mean():.0%}",
            f"- ICC (between-object share of variance): median sim {ic['simulated'].median():.2f}, "
            f"real {ic['real'].median():.2f}",
            f"- best single-feature AUC on held-out objects, mean over adjectives: sim {auc['simulated'].mean():.3f}, "
            f"real {auc['real'].mean():.3f}",
        ]
    for section, title in (("hold_raw", "Raw HOLD statistics (medians)"), ("slide_raw", "Slides: PAC vs roughness")):
        sub = t[(t["section"] == section) & t["statistic"].isin(["median", "spearman_vs_roughness"])]
        if len(sub):
            lines += ["", f"## {title}", "", "| statistic | item | simulated | real |", "| --- | --- | ---: | ---: |"]
            for r in sub.itertuples():
                lines.append(f"| {r.statistic} | {r.item} | {r.simulated:.3g} | {r.real:.3g} |")
    vt = t[t["section"] == "vt"]
    if len(vt):
        lines += ["", "## vt preset vs VT60 (category accuracy, objects held out)", "",
                  "| baseline | simulated | real |", "| --- | ---: | ---: |"]  # fmt: skip
        for r in vt.itertuples():
            lines.append(f"| {r.item} | {r.simulated:.3f} | {r.real:.3f} |")
    if report.figures:
        lines += ["", "## Figures", ""] + [f"![{k}]({p.name})" for k, p in report.figures.items()]
    return "\n".join(lines) + "\n"


# -- figures -------------------------------------------------------------------------------------------------
def _phac_figures(out, common, ks, icc_s, icc_r, auc, f1_s, f1_r, grades) -> dict[str, Path]:
    if out is None:
        return {}
    from ..plotting import save_figure
    from ..plotting._base import pyplot

    plt = pyplot()
    figs = {}
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), layout="constrained")
    eps = [c.split("__")[0] for c in common]
    for ep in PENN_EPS_SIM:
        m = np.array([e == ep for e in eps])
        axes[0].hist(ks[m], bins=np.linspace(0, 1, 21), alpha=0.5, label=ep)
    axes[0].set(xlabel="KS distance sim vs real (per feature)", ylabel="features", title="feature distributions")
    axes[0].legend(fontsize=7)
    axes[1].scatter(icc_r, icc_s, s=8)
    axes[1].plot([0, 1], [0, 1], color="0.5", lw=1)
    axes[1].set(xlabel="ICC real", ylabel="ICC simulated", title="between-object share of variance")
    figs["sim_features"] = save_figure(fig, Path(out) / "sim_features.png", dpi=80)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
    names = list(auc)
    x = np.arange(len(names))
    axes[0].bar(x - 0.2, [auc[a][0] for a in names], 0.4, label="simulated")
    axes[0].bar(x + 0.2, [auc[a][1] for a in names], 0.4, label="real")
    axes[0].axhline(0.5, color="0.25", ls="--", lw=1)
    axes[0].set_xticks(x, names, rotation=90, fontsize=7)
    axes[0].set(ylabel="best 1-feature AUC, held-out objects", ylim=(0.3, 1.0))
    axes[0].legend(fontsize=7)
    axes[1].bar(x - 0.2, f1_s.to_numpy(), 0.4, label="simulated")
    axes[1].bar(x + 0.2, f1_r.to_numpy(), 0.4, label="real")
    axes[1].set_xticks(x, names, rotation=90, fontsize=7)
    axes[1].set(ylabel="honest pipeline F1", ylim=(0, 1))
    axes[1].legend(fontsize=7)
    figs["sim_parity"] = save_figure(fig, Path(out) / "sim_parity.png", dpi=80)
    if grades:
        fig, ax = plt.subplots(figsize=(5, 3.2), layout="constrained")
        g = list(grades)
        x = np.arange(len(g))
        ax.bar(x - 0.2, [grades[k][0] for k in g], 0.4, label="simulated grade")
        ax.bar(x + 0.2, [grades[k][1] for k in g], 0.4, label="best real counterpart")
        ax.scatter(x - 0.2, [grades[k][2] for k in g], color="tab:red", marker="_", s=200, label="sim majority")
        ax.set_xticks(x, g, fontsize=8)
        ax.set(ylabel="1-feature depth-3 tree, weighted F1", ylim=(0, 1))
        ax.legend(fontsize=7)
        figs["sim_grades"] = save_figure(fig, Path(out) / "sim_grades.png", dpi=80)
    return figs


def _hold_figure(out, st_s, st_r, stats):
    if out is None:
        return None
    from ..plotting import save_figure
    from ..plotting._base import pyplot

    plt = pyplot()
    fig, axes = plt.subplots(2, (len(stats) + 1) // 2, figsize=(12, 4.6), layout="constrained")
    for ax, c in zip(axes.ravel(), stats):
        ax.boxplot([st_s[c].dropna(), st_r[c].dropna()], tick_labels=["sim", "real"], widths=0.6)
        ax.set_title(c, fontsize=7)
        ax.tick_params(labelsize=6)
    for ax in axes.ravel()[len(stats) :]:
        ax.set_visible(False)
    return save_figure(fig, Path(out) / "sim_hold.png", dpi=70)


def _slide_figure(out, st_s, st_r):
    if out is None:
        return None
    from ..plotting import save_figure
    from ..plotting._base import pyplot

    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2), layout="constrained")
    for ax, st, title in ((axes[0], st_s, "simulated slow slide"), (axes[1], st_r, "real slides (20 materials)")):
        cols = [c for c in st.columns if c.startswith("pac_logpow")]
        levels = sorted(st["roughness"].unique())
        for lv in levels:
            ax.plot(range(len(cols)), st[st["roughness"] == lv][cols].median(), marker="o", label=f"roughness {lv}")
        ax.set_xticks(range(len(cols)), [c.replace("pac_logpow_", "") for c in cols], fontsize=7)
        ax.set(title=title, ylabel="log10 PAC band power")
        ax.legend(fontsize=7)
    return save_figure(fig, Path(out) / "sim_slide.png", dpi=80)


# -- sim-to-real ---------------------------------------------------------------------------------------------
def sim_to_real(
    sim_features: pd.DataFrame,
    sim_labels: pd.DataFrame,
    real,
    *,
    n_repeats: int = 3,
    random_state: int = 0,
) -> pd.DataFrame:
    """Train on simulated Penn-style features, test on real ones; and real + simulated vs real only.

    ``sim_features`` (one row per simulated trial, columns as ``PennFeatures.static``) and ``sim_labels`` (0/1
    per trial and adjective); ``real`` a :class:`~hapticlearn.datasets.PennFeatures`. Each domain is signed-log
    transformed and standardised on its own (the features' units differ between the two): the simulated features
    on all of them (they are all training data), the real ones on each fold's real *training* objects only, so no
    statistic of a test object reaches the model, not even a label-free one. Folds: the per-adjective
    object split of paper 004 on the real objects, the same folds for every arm. Returns one row per arm and
    adjective with the test F1 (mean over folds), beside the chance (prevalence) and majority (0) baselines.
    """
    from sklearn.metrics import f1_score
    from sklearn.preprocessing import StandardScaler

    from ..model_selection import AdjectiveStratifiedObjectSplit, check_split

    common = [c for c in sim_features.columns if c in real.static.columns]
    Xs = StandardScaler().fit_transform(signed_log(sim_features[common].to_numpy(float)))
    Xr_raw = signed_log(real.static[common].to_numpy(float))
    Yr = real.labels()
    splitter = AdjectiveStratifiedObjectSplit(n_repeats=n_repeats, random_state=random_state)
    rows = []
    for j, adj in enumerate(real.adjective_names):
        if adj not in sim_labels.columns:
            continue
        ys = sim_labels[adj].to_numpy(int)
        yr = Yr[:, j]
        scores: dict[str, list[float]] = {"sim_only": [], "real_only": [], "real_plus_sim": [], "chance": []}
        for train, test in splitter.split(Xr_raw, yr, real.groups):
            check_split(splitter, real.groups, train, test)
            if yr[test].sum() == 0:
                continue
            Xr = np.empty_like(Xr_raw)
            scaler = StandardScaler().fit(Xr_raw[train])
            Xr[train], Xr[test] = scaler.transform(Xr_raw[train]), scaler.transform(Xr_raw[test])
            arms = {"sim_only": (Xs, ys), "real_only": (Xr[train], yr[train]),
                    "real_plus_sim": (np.vstack([Xr[train], Xs]), np.concatenate([yr[train], ys]))}  # fmt: skip
            for arm, (Xt, yt) in arms.items():
                if np.unique(yt).size < 2:
                    scores[arm].append(0.0)
                    continue
                pred = _honest_pipeline()[-1].fit(Xt, yt).predict(Xr[test])
                scores[arm].append(float(f1_score(yr[test], pred, zero_division=0)))
            scores["chance"].append(float(yr[test].mean()))
        if not scores["chance"]:
            continue
        for arm, vals in scores.items():
            rows.append({"adjective": adj, "arm": arm, "f1": float(np.mean(vals)), "n_folds": len(vals)})
        rows.append({"adjective": adj, "arm": "majority", "f1": 0.0, "n_folds": len(scores["chance"])})
    return pd.DataFrame(rows)
