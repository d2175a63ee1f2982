"""``phac2-penn-bolt-features``: the Penn team's own PHAC-2 features, labels and splits.

These are per-trial feature vectors, not signals, so the loader returns a :class:`PennFeatures`
bundle of tables instead of a TrialSet. Every pickle is read with the restricted unpickler of
:mod:`._safe_pickle`.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ._base import DatasetInfo, dataset_path, register_dataset
from ._safe_pickle import load_penn_pickle

__all__ = [
    "PENN_ADJECTIVES",
    "PENN_EPS",
    "PENN_HMM_COLUMNS",
    "PENN_STATIC_COLUMNS",
    "PennFeatures",
    "load_phac2_penn_features",
]

NAME = "phac2-penn-bolt-features"

#: hapticlearn EP name -> (Penn controller state = file suffix, name in the paper), in Penn's ``phases`` order.
PENN_EPS: dict[str, tuple[str, str]] = {
    "squeeze": ("SQUEEZE_SET_PRESSURE_SLOW", "Squeeze"),
    "hold": ("HOLD_FOR_10_SECONDS", "Static Hold"),
    "slow_slide": ("SLIDE_5CM", "Slow Slide"),
    "fast_slide": ("MOVE_DOWN_5CM", "Fast Slide"),
}

#: The 24 PHAC-2 adjectives, in the Penn code's (alphabetical) order.
PENN_ADJECTIVES: tuple[str, ...] = (
    "absorbent", "bumpy", "compressible", "cool", "crinkly", "fuzzy", "hairy", "hard",
    "metallic", "nice", "porous", "rough", "scratchy", "slippery", "smooth", "soft",
    "solid", "springy", "squishy", "sticky", "textured", "thick", "thin", "unpleasant",
)  # fmt: skip

#: The 47 static columns in stored order (``_derived/feature_columns.csv``; defined in docs/features-penn.md).
PENN_STATIC_COLUMNS: tuple[str, ...] = (
    *(f"{feat}_f{k}" for feat in ("pdc_rise_count", "pdc_area", "pdc_max", "pac_energy", "pac_sc", "pac_sv",
                                  "pac_ss", "pac_sk", "tac_area", "tdc_exp_fit") for k in (0, 1)),
    "gripper_min", "gripper_mean", "transform_distance",
    *(f"elec_pc{pc}_c{c}" for pair in ((1, 3), (2, 4)) for c in range(6) for pc in pair),
)  # fmt: skip

#: The 4 HMM log-likelihood columns of each (adjective, EP) file, in stored order.
PENN_HMM_COLUMNS: tuple[str, ...] = ("hmm_pac", "hmm_pdc", "hmm_electrodes", "hmm_tac")

_TRIAL_RE = re.compile(r"^(?P<name>.+)_(?P<id>\d{3})_(?P<run>\d{2})$")

CITATION = (
    "V. Chu, I. McMahon, L. Riano, C. G. McDonald, Q. He, J. M. Perez-Tejada, M. Arrigo, T. Darrell, "
    "K. J. Kuchenbecker, 'Robotic learning of haptic adjectives through physical interaction', Robotics and "
    "Autonomous Systems 63(3):279-292, 2015 (PHAC-2). PHAC-1: V. Chu et al., 'Using robotic exploratory "
    "procedures to learn the meaning of haptic adjectives', Proc. IEEE ICRA 2013 (author list and pages "
    "not verified). Data: Penn haptics / BOLT team, GitHub IanTheEngineer/Penn-haptics-bolt."
)
SOURCE = (
    "GitHub IanTheEngineer/Penn-haptics-bolt, commit a89498a58d82ba0d4fac22e85cc2e755eeb67aaf: "
    "ml_data/mkl_unstandard_1_28/static/adjective_phase_set/static_feature_absorbent_<EP>.pkl and "
    "ml_data/hmm_results_1_20/adjective_phase_set/hmm_feature_<adjective>_<EP>.pkl "
    "(the `_derived/` CSVs are regenerated from them by `_derived/derive.py`)"
)
LICENCE = (
    "none stated (no licence file anywhere in the repository history; treat as all rights reserved by the "
    "authors: cite the papers, do not redistribute)"
)
CAVEATS = (
    "The HMM scores are leaky: Penn trained each HMM chain on the positive trials of the test-split objects "
    "too, so any result that uses them is optimistic.",
    "The Penn splits are not object-disjoint for nice (object 111), sticky (509) and unpleasant (502): "
    "those objects' runs are split 5 train / 5 test.",
    "16 of the 47 static columns depend on a per-trial baseline that is not in the files; electrode columns "
    "(23-46) are fragile (arbitrary PCA sign) and tdc_exp_fit has extreme outliers (up to ~3e12).",
    "The test objects are concentrated: 509 is in the test split of all 24 adjectives; many adjectives have "
    "a single positive test object, so per-adjective test metrics are very noisy.",
)


@dataclass
class PennFeatures:
    """The Penn PHAC-2 feature tables: 600 trials of 60 objects, 4 EPs, 24 adjectives.

    Every per-trial table has one row per trial, in the same order (sorted by object id, then run),
    indexed by the Penn trial name (``"acrylic_211_01"``). Object ids are the 3-digit Penn ids as
    strings (``"211"``), as in :attr:`hapticlearn.TrialSet.groups`.

    Attributes
    ----------
    metadata : DataFrame, shape (600, 4)
        ``trial_id``, ``object_id``, ``object_name``, ``run`` (1-10).
    eps : DataFrame, shape (4, 2)
        Indexed by the hapticlearn EP name (``squeeze``, ``hold``, ``slow_slide``, ``fast_slide``):
        the Penn controller state (``penn_name``) and the paper's name (``paper_name``).
    static : DataFrame, shape (600, 188)
        The 47 static features of each EP, columns ``"<ep>__<feature>"`` (feature names in
        :data:`PENN_STATIC_COLUMNS`), EPs in Penn's order: the paper's 188-dim vector.
    hmm : DataFrame, shape (600, 384)
        HMM log-likelihoods, columns ``"<adjective>__<ep>__<hmm_pac|hmm_pdc|hmm_electrodes|hmm_tac>"``.
        **Leaky**: the chains saw the test objects' positive trials (see :attr:`hmm_is_leaky`).
    adjectives : DataFrame, shape (60, 24)
        0/1 object x adjective matrix, indexed by object id, equal to
        ``_derived/adjective_labels_by_object.csv``.
    objects : DataFrame, shape (60, 1)
        ``name`` of every object (Penn-internal names; three names are shared by two ids).
    splits : DataFrame, shape (600, 24)
        ``"train"`` or ``"test"`` for every trial and adjective: Penn's predefined splits.
    provenance : dict
        Dataset name, source, licence and citation.
    """

    metadata: pd.DataFrame
    eps: pd.DataFrame
    static: pd.DataFrame
    hmm: pd.DataFrame
    adjectives: pd.DataFrame
    objects: pd.DataFrame
    splits: pd.DataFrame
    provenance: dict[str, str] = field(default_factory=dict)

    #: The HMM chains were trained on test-split positives: results that use :attr:`hmm` are optimistic.
    hmm_is_leaky = True
    static_feature_names = PENN_STATIC_COLUMNS
    hmm_feature_names = PENN_HMM_COLUMNS

    # -- sizes -------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.metadata)

    @property
    def trial_ids(self) -> np.ndarray:
        return self.metadata["trial_id"].to_numpy(dtype=object)

    @property
    def groups(self) -> np.ndarray:
        """Object id of every trial: the ``groups`` for object-held-out splitting."""
        return self.metadata["object_id"].to_numpy(dtype=object)

    @property
    def adjective_names(self) -> list[str]:
        return list(self.adjectives.columns)

    def __repr__(self) -> str:
        return (
            f"<PennFeatures | {len(self)} trials | {len(self.objects)} objects | EPs {list(self.eps.index)} | "
            f"{self.adjectives.shape[1]} adjectives>"
        )

    # -- features ----------------------------------------------------------------------------
    def _check_ep(self, ep: str) -> str:
        if ep not in self.eps.index:
            raise KeyError(f"unknown EP {ep!r}; the Penn features have {list(self.eps.index)}")
        return ep

    def _check_adjective(self, adjective: str) -> str:
        if adjective not in self.adjectives.columns:
            raise KeyError(f"unknown adjective {adjective!r}; PHAC-2 has {list(self.adjectives.columns)}")
        return adjective

    def static_features(self, ep: str) -> pd.DataFrame:
        """The 47 static features of one EP, with the plain names of :data:`PENN_STATIC_COLUMNS`."""
        cols = [f"{self._check_ep(ep)}__{c}" for c in PENN_STATIC_COLUMNS]
        return self.static[cols].set_axis(list(PENN_STATIC_COLUMNS), axis=1)

    def hmm_scores(self, adjective: str, eps: list[str] | str | None = None) -> pd.DataFrame:
        """The (leaky) HMM scores of one adjective: 4 per EP, 16 for all EPs."""
        eps = [eps] if isinstance(eps, str) else list(eps) if eps is not None else list(self.eps.index)
        adjective = self._check_adjective(adjective)
        cols = [f"{adjective}__{self._check_ep(ep)}__{c}" for ep in eps for c in PENN_HMM_COLUMNS]
        return self.hmm[cols]

    def features(self, eps: list[str] | str | None = None, *, hmm_adjective: str | None = None) -> pd.DataFrame:
        """Static features of ``eps`` (all four by default), plus one adjective's HMM scores if asked.

        Asking for ``hmm_adjective`` adds leaky columns (see :attr:`hmm_is_leaky`).
        """
        eps = [eps] if isinstance(eps, str) else list(eps) if eps is not None else list(self.eps.index)
        cols = [f"{self._check_ep(ep)}__{c}" for ep in eps for c in PENN_STATIC_COLUMNS]
        out = self.static[cols]
        if hmm_adjective is not None:
            out = pd.concat([out, self.hmm_scores(hmm_adjective, eps)], axis=1)
        return out

    # -- labels and splits -------------------------------------------------------------------
    def labels(self, adjective: str | None = None) -> np.ndarray:
        """0/1 label of every trial for ``adjective`` (shape (600,)), or all 24 (shape (600, 24))."""
        table = self.adjectives if adjective is None else self.adjectives[[self._check_adjective(adjective)]]
        y = table.loc[self.groups].to_numpy()
        return y if adjective is None else y[:, 0]

    def split_indices(self, adjective: str) -> tuple[np.ndarray, np.ndarray]:
        """Row positions ``(train, test)`` of Penn's split for ``adjective``."""
        side = self.splits[self._check_adjective(adjective)].to_numpy()
        return np.flatnonzero(side == "train"), np.flatnonzero(side == "test")

    def predefined_split(self, adjective: str):
        """Penn's split for ``adjective`` as a scikit-learn ``PredefinedSplit`` (one fold; test = fold 0)."""
        from sklearn.model_selection import PredefinedSplit

        side = self.splits[self._check_adjective(adjective)].to_numpy()
        return PredefinedSplit(np.where(side == "test", 0, -1))

    def is_object_disjoint(self, adjective: str) -> bool:
        """Whether no object of ``adjective``'s split has trials on both sides (False for nice, sticky, unpleasant)."""
        train, test = self.split_indices(adjective)
        return not set(self.groups[train]) & set(self.groups[test])

    def split_objects(self, adjective: str) -> dict[str, list[str]]:
        """Object ids of the train and test sides (an object split 5/5 appears in both)."""
        train, test = self.split_indices(adjective)
        key = lambda o: int(o)  # noqa: E731
        return {
            "train": sorted(set(self.groups[train]), key=key),
            "test": sorted(set(self.groups[test]), key=key),
        }

    @property
    def DESCR(self) -> str:
        """A description with caveats and citation (scikit-learn's name for it)."""
        from ._base import get_dataset_info

        info = get_dataset_info(NAME)
        return "\n\n".join([info.title, info.description, "Caveats:\n- " + "\n- ".join(info.caveats), info.citation])


def _merge_parts(obj: Any, path: str) -> dict[str, Any]:
    """Join the ``train`` and ``test`` parts of one Penn pickle, keeping which side each row came from."""
    try:
        parts = [(side, obj[side]) for side in ("train", "test")]
        names = np.concatenate([p["object_names"] for _, p in parts])
        out = {
            "trial_id": [n.decode("latin1") for n in names],
            "object_ids": np.concatenate([p["object_ids"] for _, p in parts]),
            "features": np.concatenate([p["features"] for _, p in parts]),
            "labels": np.concatenate([p["labels"] for _, p in parts]),
            "side": np.concatenate([np.full(len(p["object_names"]), side, dtype=object) for side, p in parts]),
        }
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(
            f"{path}: not a Penn feature file (train/test parts with features, labels, names): {err}"
        ) from None
    if len(set(out["trial_id"])) != len(out["trial_id"]):
        raise ValueError(f"{path}: duplicate trial names")
    return out


def load_phac2_penn_features(data_home: str | os.PathLike | None = None) -> PennFeatures:
    """Load the Penn team's PHAC-2 static features, HMM scores, adjective labels and splits.

    Parameters
    ----------
    data_home : str or path-like, optional
        Folder that contains ``phac2-penn-bolt-features/`` (see :func:`get_data_home`).

    Returns
    -------
    PennFeatures
        Tables for 600 trials of 60 objects; see :class:`PennFeatures`.

    Examples
    --------
    >>> feats = load_phac2_penn_features()  # doctest: +SKIP
    >>> X, y = feats.features(), feats.labels("smooth")  # doctest: +SKIP
    >>> train, test = feats.split_indices("smooth")  # doctest: +SKIP
    """
    folder = dataset_path(NAME, data_home=data_home)

    static_parts: dict[str, pd.DataFrame] = {}
    for ep, (penn, _) in PENN_EPS.items():
        path = folder / "static" / f"static_feature_absorbent_{penn}.pkl"
        part = _merge_parts(load_penn_pickle(path), str(path))
        if part["features"].shape[1] != len(PENN_STATIC_COLUMNS):
            raise ValueError(f"{path}: {part['features'].shape[1]} static columns, expected {len(PENN_STATIC_COLUMNS)}")
        static_parts[ep] = pd.DataFrame(
            part["features"], index=pd.Index(part["trial_id"], name="trial_id"), columns=list(PENN_STATIC_COLUMNS)
        )

    # trial order: by object id, then run (the order of the derived CSVs)
    rows = []
    for trial_id in static_parts["squeeze"].index:
        m = _TRIAL_RE.match(trial_id)
        if m is None:
            raise ValueError(f"{NAME}: trial name {trial_id!r} is not <object>_<3-digit id>_<2-digit run>")
        rows.append({"trial_id": trial_id, "object_id": m["id"], "object_name": m["name"], "run": int(m["run"])})
    metadata = pd.DataFrame(rows)
    metadata = metadata.sort_values(["object_id", "run"], key=lambda s: s.astype(int), kind="stable")
    metadata = metadata.reset_index(drop=True)
    order = pd.Index(metadata["trial_id"], name="trial_id")
    for ep, table in static_parts.items():
        if not table.index.sort_values().equals(order.sort_values()):
            raise ValueError(f"{NAME}: the static file of EP {ep!r} lists other trials than the squeeze file")
    static = pd.concat(
        [static_parts[ep].loc[order].add_prefix(f"{ep}__") for ep in PENN_EPS], axis=1
    )  # Penn's 188-dim order

    hmm_blocks, split_cols, label_cols = [], {}, {}
    for adjective in PENN_ADJECTIVES:
        sides = None
        for ep, (penn, _) in PENN_EPS.items():
            path = folder / "hmm" / f"hmm_feature_{adjective}_{penn}.pkl"
            part = _merge_parts(load_penn_pickle(path), str(path))
            frame = pd.DataFrame(
                part["features"],
                index=pd.Index(part["trial_id"], name="trial_id"),
                columns=[f"{adjective}__{ep}__{c}" for c in PENN_HMM_COLUMNS],
            )
            if not frame.index.sort_values().equals(order.sort_values()):
                raise ValueError(f"{path}: lists other trials than the static files")
            hmm_blocks.append(frame.loc[order])
            ep_sides = pd.Series(part["side"], index=frame.index).loc[order]
            ep_labels = pd.Series(part["labels"], index=frame.index).loc[order]
            if sides is None:
                sides, labels = ep_sides, ep_labels
            elif not (ep_sides.equals(sides) and ep_labels.equals(labels)):
                raise ValueError(f"{path}: split or labels differ from the other EP files of {adjective!r}")
        split_cols[adjective] = sides.to_numpy()
        label_cols[adjective] = labels.to_numpy()
    hmm = pd.concat(hmm_blocks, axis=1)
    splits = pd.DataFrame(split_cols, index=order)

    trial_labels = pd.DataFrame(label_cols, index=order)
    trial_labels.insert(0, "object_id", metadata["object_id"].to_numpy())
    per_object = trial_labels.groupby("object_id", sort=False)
    if (per_object.nunique() > 1).to_numpy().any():
        raise ValueError(f"{NAME}: some object has trials with different labels for one adjective")
    adjectives = per_object.first().astype(np.int64)
    adjectives.index.name = "object_id"
    adjectives.columns.name = None

    objects = metadata.drop_duplicates("object_id").set_index("object_id")[["object_name"]]
    objects = objects.rename(columns={"object_name": "name"})
    eps = pd.DataFrame(
        {"penn_name": [v[0] for v in PENN_EPS.values()], "paper_name": [v[1] for v in PENN_EPS.values()]},
        index=pd.Index(list(PENN_EPS), name="ep"),
    )
    return PennFeatures(
        metadata=metadata,
        eps=eps,
        static=static,
        hmm=hmm,
        adjectives=adjectives,
        objects=objects,
        splits=splits,
        provenance={"dataset": NAME, "source": SOURCE, "licence": LICENCE, "citation": CITATION},
    )


register_dataset(
    DatasetInfo(
        name=NAME,
        title="PHAC-2: the Penn team's static features and HMM scores (600 trials, 60 objects, 24 adjectives)",
        description=(
            "The Penn haptics team's own precomputed features for the Penn Haptic Adjective Corpus 2 "
            "(the 'official set used in RAS paper'): for each of 600 trials (60 objects x 10 runs) and 4 "
            "exploratory procedures (Squeeze, Static Hold, Slow Slide, Fast Slide), the 47 static features "
            "and, per adjective, 4 HMM log-likelihood scores; the 60 x 24 object-adjective matrix; and "
            "Penn's per-adjective train/test splits. No raw signals. Legacy Python 2 pickles, read with a "
            "restricted unpickler."
        ),
        citation=CITATION,
        licence=LICENCE,
        source=SOURCE,
        kind="features",
        loader=load_phac2_penn_features,
        caveats=CAVEATS,
    )
)
