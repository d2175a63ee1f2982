"""`TrialSet`: an ordered collection of trials with a metadata table and object-level labels.

Modelled on MNE's ``Epochs``: one metadata row per trial, indexing returns a new object, labels live
in object-level tables joined by object id (every trial of an object shares them).
"""

from __future__ import annotations

import copy as _copy
import functools
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd

from ._trial import LazyArray, Signal, Trial, _materialise, check_name

__all__ = ["TrialSet"]

Align = Literal["resample", "truncate", "pad"]


def _resample_linear(x: np.ndarray, n: int) -> np.ndarray:
    """Linearly interpolate each row of ``x`` onto ``n`` points spanning the same duration."""
    if x.shape[1] == n:
        return x
    if x.shape[1] == 1:
        return np.repeat(x, n, axis=1)
    old = np.linspace(0.0, 1.0, x.shape[1])
    new = np.linspace(0.0, 1.0, n)
    return np.stack([np.interp(new, old, row) for row in x])


#: Largest denominator of the rational factor ``up/down`` used to down-sample in :meth:`TrialSet.to_array`.
_MAX_DENOMINATOR = 128


@functools.lru_cache(maxsize=64)
def _poly_filter(up: int, down: int) -> np.ndarray:
    """The low-pass FIR filter ``scipy.signal.resample_poly`` designs for ``up/down`` (its default), designed once."""
    from scipy.signal import firwin

    max_rate = max(up, down)
    return firwin(2 * 10 * max_rate + 1, 1.0 / max_rate, window=("kaiser", 5.0))


def _poly(x: np.ndarray, up: int, down: int) -> np.ndarray:
    from scipy.signal import resample_poly

    if up == down:  # a factor of 1 (e.g. 1001 -> 1000 samples, nearest to 1/1): nothing to filter
        return x
    return resample_poly(x, up, down, axis=1, window=_poly_filter(up, down))  # it copies the filter


def _resample_antialiased(x: np.ndarray, n: int) -> np.ndarray:
    """Down-sample each row of ``x`` onto ``n`` points with a low-pass (anti-aliasing) polyphase filter.

    The straight line through each row's first and last samples is taken out, so offsets (a BioTac
    reads ~2000 counts) and ramps pass exactly and the row starts and ends at 0 for the filter's zero
    padding; the rest goes through ``scipy.signal.resample_poly`` by the nearest rational factor
    ``up/down`` (denominator at most ``_MAX_DENOMINATOR``; a factor above 8 goes through integer
    decimation stages of at most 10 first, which keeps the filters short), is interpolated onto the same grid as
    up-sampling uses (``n`` points from the first to the last sample; past the last filtered sample the
    line through the last two is extended, less than one output sample), and the line is added back.
    """
    from fractions import Fraction

    n_in = x.shape[1]
    first, last = x[:, :1], x[:, -1:]
    line = first + (last - first) * (np.arange(n_in) / (n_in - 1))
    y, step = x - line, 1
    while y.shape[1] > 8 * n:  # a large factor: integer stages of at most 10 first (filters of <= 201 taps)
        q = min(10, y.shape[1] // (4 * n))
        y, step = _poly(y, 1, q), step * q
    n_mid = y.shape[1]
    ratio = Fraction(n, n_mid).limit_denominator(max(_MAX_DENOMINATOR, -(-n_mid // n)))
    if ratio == 0:
        ratio = Fraction(1, -(-n_mid // n))
    y = _poly(y, ratio.numerator, ratio.denominator)
    pos = np.arange(y.shape[1]) * (step * ratio.denominator / ratio.numerator)
    target = np.linspace(0.0, n_in - 1.0, n)
    out = np.stack([np.interp(target, pos, row) for row in y])
    beyond = target > pos[-1]
    if beyond.any() and y.shape[1] > 1:
        slope = (y[:, -1] - y[:, -2]) / (pos[-1] - pos[-2])
        out[:, beyond] = y[:, -1:] + slope[:, np.newaxis] * (target[beyond] - pos[-1])
    return out + first + (last - first) * (target / (n_in - 1))

def _merge_tables(tables: list[pd.DataFrame], what: str) -> pd.DataFrame:
    """Stack per-object tables into one row per object; where an object appears twice its values must agree.

    A value missing in one table is taken from another, so joining sets labelled with different
    columns loses nothing; two different values for one object and column are an error.
    """
    merged = pd.concat(tables)
    if not merged.index.has_duplicates:
        return merged
    grouped = merged.groupby(level=0, sort=False)
    n_values = grouped.nunique(dropna=True)
    conflicts = n_values[(n_values > 1).any(axis=1)]
    if len(conflicts):
        obj = conflicts.index[0]
        columns = [c for c in conflicts.columns if conflicts.loc[obj, c] > 1]
        raise ValueError(
            f"{what}: object {obj!r} has different values of {columns} in the TrialSets being joined"
            f" ({len(conflicts)} objects disagree)"
        )
    return grouped.first().reindex(columns=merged.columns)


def _warn_downsampled(blocks: Mapping[tuple[str, str], list[tuple[float, int]]], n_timepoints: int) -> None:
    """One ``UserWarning`` naming every (EP, modality) block that ``to_array`` down-sampled, with its rates."""
    import warnings

    parts = []
    for (ep, mod), seen in blocks.items():
        rates = sorted({r for r, _ in seen})
        lengths = [n for _, n in seen]
        rate = "/".join(f"{r:g}" for r in rates)
        span = f"{min(lengths)}" if min(lengths) == max(lengths) else f"{min(lengths)}-{max(lengths)}"
        parts.append(f"EP {ep!r}, modality {mod!r} ({rate} Hz, {span} samples in {len(seen)} trials)")
    warnings.warn(
        f"to_array down-sampled to n_timepoints={n_timepoints} with an anti-aliasing filter "
        f"(scipy.signal.resample_poly): {'; '.join(parts)}. Pass antialias=True to do so without this warning, "
        "or antialias=False for plain linear interpolation (aliases).",
        UserWarning,
        stacklevel=3,
    )



def merge_provenance(provenances: Sequence[dict[str, str]]) -> dict[str, str]:
    """Provenance of joined TrialSets: a key whose values differ keeps every value, in order, joined by ``" | "``."""
    merged: dict[str, str] = {}
    for provenance in provenances:
        for key, value in provenance.items():
            values = merged[key].split(" | ") if key in merged else []
            merged[key] = " | ".join(values if value in values else [*values, value])
    return merged

class TrialSet:
    """An ordered collection of :class:`Trial` with metadata and object-level labels.

    Parameters
    ----------
    trials : sequence of Trial
        Trial ids must be unique.
    objects : DataFrame, optional
        One row per object, indexed by object id: single-label properties (``category``,
        ``material``, ``hardness``…) and descriptions (``name``). Objects that have trials but no row
        get one with missing values; rows for objects without trials are an error.
    multilabels : mapping of str to DataFrame, optional
        Multi-label tasks (``"adjectives"``): a 0/1 table per task, indexed by object id, one column
        per label.
    object_images : mapping of str to mapping of str to array, optional
        Images that belong to an object rather than a trial (turntable photos): ``{object_id: {view:
        image}}``. They pair with trials only through the object (see :meth:`sample_pairs`).
    provenance : mapping of str to str, optional
        Where the data comes from: ``source``, ``licence``, ``citation``…

    Examples
    --------
    >>> from hapticlearn.sim import make_demo_trials
    >>> trials = make_demo_trials(n_objects=4, n_trials=3, random_state=0)
    >>> len(trials), trials.n_objects
    (12, 4)
    >>> X = trials.to_array(eps=["squeeze"], modalities=["biotac0"], n_timepoints=50)
    >>> X.shape
    (12, 22, 50)
    """

    def __init__(
        self,
        trials: Sequence[Trial],
        *,
        objects: pd.DataFrame | None = None,
        multilabels: Mapping[str, pd.DataFrame] | None = None,
        object_images: Mapping[str, Mapping[str, np.ndarray | LazyArray]] | None = None,
        provenance: Mapping[str, str] | None = None,
    ) -> None:
        self._trials: list[Trial] = list(trials)
        for i, t in enumerate(self._trials):
            if not isinstance(t, Trial):
                raise TypeError(f"trials[{i}] is a {type(t).__name__}, not a Trial")
        ids = [t.trial_id for t in self._trials]
        if len(set(ids)) != len(ids):
            dup = sorted({i for i in ids if ids.count(i) > 1})
            raise ValueError(f"duplicate trial ids: {dup[:10]}")
        present = list(dict.fromkeys(t.object_id for t in self._trials))
        self.objects = self._check_objects(objects, present)
        self.multilabels = {
            check_name(task, "multilabel task"): self._check_multilabel(task, table, present)
            for task, table in (multilabels or {}).items()
        }
        self.object_images: dict[str, dict[str, np.ndarray | LazyArray]] = {}
        for obj, views in (object_images or {}).items():
            if str(obj) not in self.objects.index:
                raise ValueError(f"object images for unknown object {obj!r} (no trial explores it)")
            self.object_images[str(obj)] = {check_name(v, "image view"): img for v, img in views.items()}
        self.provenance = {str(k): str(v) for k, v in (provenance or {}).items()}
        self._metadata: pd.DataFrame | None = None

    # -- validation --------------------------------------------------------------------------
    @staticmethod
    def _check_objects(objects: pd.DataFrame | None, present: list[str]) -> pd.DataFrame:
        if objects is None:
            objects = pd.DataFrame(index=pd.Index(present, name="object_id"))
        objects = objects.copy()
        objects.index = objects.index.astype(str)
        objects.index.name = "object_id"
        if objects.index.has_duplicates:
            raise ValueError(
                f"duplicate object ids in the objects table: {objects.index[objects.index.duplicated()].tolist()}"
            )
        unknown = objects.index.difference(pd.Index(present))
        if len(unknown):
            raise ValueError(f"labels for unknown objects (no trial explores them): {sorted(unknown)[:10]}")
        missing = [o for o in present if o not in objects.index]
        if missing:
            objects = pd.concat([objects, pd.DataFrame(index=pd.Index(missing, name="object_id"))])
        return objects.loc[present]

    @staticmethod
    def _check_multilabel(task: str, table: pd.DataFrame, present: list[str]) -> pd.DataFrame:
        table = table.copy()
        table.index = table.index.astype(str)
        table.index.name = "object_id"
        table.columns = [str(c) for c in table.columns]
        if table.index.has_duplicates:
            dup = table.index[table.index.duplicated()].unique().tolist()
            raise ValueError(f"multilabel task {task!r}: duplicate object ids {dup[:10]}")
        unknown = table.index.difference(pd.Index(present))
        if len(unknown):
            raise ValueError(f"multilabel task {task!r}: labels for unknown objects {sorted(unknown)[:10]}")
        bad = ~table.isin((0, 1))
        if bad.to_numpy().any():
            obj, label = next((o, c) for o, row in bad.iterrows() for c in bad.columns if row[c])
            value = table.loc[obj, label]
            value = value.item() if isinstance(value, np.generic) else value
            raise ValueError(
                f"multilabel task {task!r}: values must be 0 or 1, got {value!r} for object {obj!r}, label {label!r}"
            )
        return table.astype(np.int8).loc[[o for o in present if o in table.index]]

    # -- sizes and tables -------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._trials)

    @property
    def shape(self) -> tuple[int]:
        """``(n_trials,)``; lets scikit-learn index a TrialSet like an array."""
        return (len(self._trials),)

    @property
    def n_objects(self) -> int:
        """Number of distinct objects explored by the trials."""
        return len(self.objects)

    @property
    def trials(self) -> list[Trial]:
        """The trials, in order (a new list; the trials themselves are shared)."""
        return list(self._trials)

    @property
    def trial_ids(self) -> np.ndarray:
        """Id of every trial, in order (object array)."""
        return np.array([t.trial_id for t in self._trials], dtype=object)

    @property
    def groups(self) -> np.ndarray:
        """Object id of every trial: the ``groups`` for object-held-out splitting."""
        return np.array([t.object_id for t in self._trials], dtype=object)

    @property
    def metadata(self) -> pd.DataFrame:
        """One row per trial: ``trial_id``, ``object_id`` and every key of the trials' ``meta``."""
        if self._metadata is None:
            rows = [{"trial_id": t.trial_id, "object_id": t.object_id, **t.meta} for t in self._trials]
            self._metadata = pd.DataFrame(rows, columns=None if rows else ["trial_id", "object_id"])
        return self._metadata.copy()

    @property
    def eps(self) -> list[str]:
        """EPs recorded in at least one trial, in order of first appearance."""
        return list(dict.fromkeys(ep for t in self._trials for ep in t.eps))

    def modalities(self, ep: str | None = None) -> list[str]:
        """Modalities recorded (in ``ep`` or in any EP), in order of first appearance."""
        out: dict[str, None] = {}
        for t in self._trials:
            if ep is None:
                out.update(dict.fromkeys(t.modalities()))
            elif ep in t.signals:
                out.update(dict.fromkeys(t.signals[ep]))
        return list(out)

    @property
    def tasks(self) -> dict[str, str]:
        """Label tasks and their kind: ``"single"`` (a column of :attr:`objects`) or ``"multilabel"``."""
        out = {c: "single" for c in self.objects.columns}
        out.update({t: "multilabel" for t in self.multilabels})
        return out

    # -- indexing ---------------------------------------------------------------------------
    def __iter__(self) -> Iterator[Trial]:
        return iter(self._trials)

    def __getitem__(self, key: Any) -> Trial | TrialSet:
        """``ts[i]`` → Trial; ``ts[slice | int array | bool mask | list]`` → TrialSet; ``ts["query"]``."""
        if isinstance(key, tuple) and len(key) == 2 and key[1] is Ellipsis:  # scikit-learn's X[idx, ...]
            key = key[0]
        if isinstance(key, (int, np.integer)):
            return self._trials[int(key)]
        if isinstance(key, str):
            return self.query(key)
        if isinstance(key, slice):
            return self._subset(np.arange(len(self))[key])
        idx = np.asarray(key)
        if idx.dtype == bool:
            if idx.shape != (len(self),):
                raise IndexError(f"boolean mask of shape {idx.shape} for a TrialSet of {len(self)} trials")
            idx = np.flatnonzero(idx)
        elif idx.size == 0:
            idx = idx.astype(int)
        elif not np.issubdtype(idx.dtype, np.integer):
            raise IndexError(f"cannot index a TrialSet with an array of dtype {idx.dtype}")
        if idx.ndim != 1:
            raise IndexError(f"index arrays must be 1-D, got shape {idx.shape}")
        if idx.size and (idx.max() >= len(self) or idx.min() < -len(self)):
            raise IndexError(f"index out of range for a TrialSet of {len(self)} trials")
        return self._subset(idx)

    def _subset(self, idx: np.ndarray) -> TrialSet:
        trials = [self._trials[i] for i in idx]
        present = list(dict.fromkeys(t.object_id for t in trials))
        return TrialSet(
            trials,
            objects=self.objects.loc[present],
            multilabels={k: v.loc[[o for o in present if o in v.index]] for k, v in self.multilabels.items()},
            object_images={o: v for o, v in self.object_images.items() if o in present},
            provenance=self.provenance,
        )

    def query(self, expr: str) -> TrialSet:
        """Trials whose metadata (joined with the object table) satisfies a pandas query ``expr``."""
        table = self.metadata
        extra = [c for c in self.objects.columns if c not in table.columns]
        table = table.join(self.objects[extra], on="object_id")
        try:
            mask = table.eval(expr)
        except Exception as err:
            raise ValueError(f"cannot evaluate query {expr!r} on columns {list(table.columns)}: {err}") from err
        mask = np.asarray(mask)
        if mask.dtype != bool or mask.shape != (len(self),):
            raise ValueError(f"query {expr!r} must give one True/False per trial, got {mask.dtype} values")
        return self[mask]

    def split(self, by: str = "object_id") -> dict[Any, TrialSet]:
        """Split into one TrialSet per value of a metadata or object column (braindecode's ``split``)."""
        table = self.metadata
        if by not in table.columns:
            if by not in self.objects.columns:
                raise KeyError(f"no metadata or object column {by!r}")
            values = self.objects[by].reindex(table["object_id"]).to_numpy()
        else:
            values = table[by].to_numpy()
        codes, uniques = pd.factorize(values, use_na_sentinel=True)
        if (codes < 0).any():
            bad = table["trial_id"].to_numpy()[codes < 0].tolist()
            raise ValueError(f"split by {by!r}: {len(bad)} trials have no value (first: {bad[:5]})")
        return {v: self[np.flatnonzero(codes == k)] for k, v in enumerate(uniques)}

    def copy(self) -> TrialSet:
        """A copy whose tables can be changed without touching this one (signals are shared)."""
        new = _copy.copy(self)
        new._trials = list(self._trials)
        new.objects = self.objects.copy()
        new.multilabels = {k: v.copy() for k, v in self.multilabels.items()}
        new.object_images = {o: dict(v) for o, v in self.object_images.items()}
        new.provenance = dict(self.provenance)
        new._metadata = None
        return new

    def load(self) -> TrialSet:
        """Read every lazy signal and image into memory; returns a new TrialSet."""
        return TrialSet(
            [t.load() for t in self._trials],
            objects=self.objects,
            multilabels=self.multilabels,
            object_images={o: {k: _materialise(v) for k, v in d.items()} for o, d in self.object_images.items()},
            provenance=self.provenance,
        )

    @classmethod
    def concatenate(cls, trialsets: Sequence[TrialSet]) -> TrialSet:
        """Join TrialSets; object, multilabel tables and object images are merged (they must agree).

        Provenance entries are merged too: a key whose values differ keeps every value, joined by ``" | "``.
        """
        if not trialsets:
            raise ValueError("nothing to concatenate")
        objects = _merge_tables([ts.objects for ts in trialsets], "objects table")
        tasks = dict.fromkeys(t for ts in trialsets for t in ts.multilabels)
        multilabels = {
            task: _merge_tables(
                [ts.multilabels[task] for ts in trialsets if task in ts.multilabels], f"multilabel task {task!r}"
            )
            for task in tasks
        }
        images: dict[str, dict] = {}
        for ts in trialsets:
            for obj, views in ts.object_images.items():
                merged = images.setdefault(obj, {})
                for view, image in views.items():
                    if view in merged and merged[view] is not image and not np.array_equal(merged[view], image):
                        raise ValueError(f"object {obj!r} has two different images named {view!r}; rename one")
                    merged[view] = image
        return cls(
            [t for ts in trialsets for t in ts],
            objects=objects,
            multilabels=multilabels,
            object_images=images,
            provenance=merge_provenance([ts.provenance for ts in trialsets]),
        )

    # -- arrays and labels ------------------------------------------------------------------
    def _common(self, found: list[list[str]], what: str) -> list[str]:
        if not found:
            return []
        common = [x for x in found[0] if all(x in f for f in found[1:])]
        if not common:
            raise ValueError(f"no {what} is shared by all trials")
        return common

    def to_array(
        self,
        eps: Sequence[str] | str | None = None,
        modalities: Sequence[str] | str | None = None,
        channels: Sequence[str] | Mapping[str, Sequence[str]] | None = None,
        *,
        n_timepoints: int | None = None,
        align: Align = "resample",
        pad_value: float = 0.0,
        return_names: bool = False,
        antialias: bool | None = None,
    ) -> np.ndarray | tuple[np.ndarray, list[str]]:
        """Stack chosen EPs, modalities and channels into ``(n_cases, n_channels, n_timepoints)``.

        Every (EP, modality) block of every trial is brought to ``n_timepoints`` samples by an
        explicit rule, then blocks are stacked along the channel axis in the order EP, modality,
        channel:

        - ``"resample"``: onto ``n_timepoints`` points spanning the block's duration (default
          length: the shortest block). Up-sampling interpolates linearly; down-sampling first
          low-pass filters (``scipy.signal.resample_poly``, see ``antialias``), so a 2200 Hz PAC
          brought to 1000 points does not alias;
        - ``"truncate"``: keep the first ``n_timepoints`` samples (default: the shortest block);
          a shorter block is an error naming the trial;
        - ``"pad"``: pad shorter blocks at the end with ``pad_value`` and cut longer ones
          (default length: the longest block).

        Parameters
        ----------
        eps, modalities : str or list of str, optional
            Default: those recorded in every trial.
        channels : list of str or mapping modality -> list of str, optional
            Channel names kept in every modality (a list), or per modality (a mapping).
        return_names : bool
            Also return the ``"ep/modality/channel"`` name of every output channel.
        antialias : bool, optional
            How ``align="resample"`` down-samples a block to fewer samples than it has. ``None``
            (default): anti-aliased, with one ``UserWarning`` per call naming the blocks and rates;
            ``True``: anti-aliased, silently (the caller asked for it); ``False``: the linear
            interpolation of hapticlearn <= 0.1 (aliases), silently.
        """
        if align not in ("resample", "truncate", "pad"):
            raise ValueError(f"align must be 'resample', 'truncate' or 'pad', got {align!r}")
        if not len(self):
            raise ValueError("to_array on an empty TrialSet")
        eps = [eps] if isinstance(eps, str) else list(eps) if eps is not None else None
        modalities = [modalities] if isinstance(modalities, str) else modalities
        if eps is None:
            eps = self._common([t.eps for t in self._trials], "EP")
        if modalities is None:
            modalities = self._common(
                [[m for m in t.modalities() if all(m in t.signals.get(e, {}) for e in eps)] for t in self._trials],
                "modality",
            )
        blocks: list[tuple[str, str, tuple[str, ...] | None]] = []
        for ep in eps:
            for mod in modalities:
                if channels is None:
                    chs = None
                elif isinstance(channels, Mapping):
                    chs = tuple(channels[mod]) if mod in channels else None
                else:
                    chs = tuple(channels)
                blocks.append((ep, mod, chs))

        per_trial: list[list[np.ndarray]] = []
        names: list[str] = []
        reference: list[tuple[str, ...]] = []
        for i, t in enumerate(self._trials):
            arrays = []
            for ep, mod, chs in blocks:
                try:
                    sig = t.signal(ep, mod)
                except KeyError as err:
                    raise KeyError(f"trials[{i}]: {err.args[0]}") from None
                if chs is not None:
                    sig = sig.pick(list(chs))
                if i == 0:
                    reference.append(sig.ch_names)
                    names.extend(f"{ep}/{mod}/{c}" for c in sig.ch_names)
                elif sig.ch_names != reference[len(arrays)]:
                    raise ValueError(
                        f"trial {t.trial_id!r}, EP {ep!r}, modality {mod!r}: channels {sig.ch_names} "
                        f"differ from the first trial's {reference[len(arrays)]}; pass channels=... to choose"
                    )
                arrays.append(sig.data)
            per_trial.append(arrays)

        lengths = np.array([[a.shape[1] for a in arrays] for arrays in per_trial])
        if n_timepoints is None:
            n_timepoints = int(lengths.max() if align == "pad" else lengths.min())
        if n_timepoints < 1:
            raise ValueError(f"n_timepoints must be >= 1, got {n_timepoints}")
        out = np.empty((len(self), len(names), n_timepoints))
        downsampled: dict[tuple[str, str], list[tuple[float, int]]] = {}
        for i, arrays in enumerate(per_trial):
            row = []
            for (ep, mod, _), a in zip(blocks, arrays):
                if align == "resample":
                    if a.shape[1] > n_timepoints and antialias is not False:
                        sfreq = self._trials[i].signal(ep, mod).sfreq
                        downsampled.setdefault((ep, mod), []).append((sfreq, a.shape[1]))
                        row.append(_resample_antialiased(a, n_timepoints))
                    else:
                        row.append(_resample_linear(a, n_timepoints))
                elif align == "truncate":
                    if a.shape[1] < n_timepoints:
                        raise ValueError(
                            f"trial {self._trials[i].trial_id!r}, EP {ep!r}, modality {mod!r} has "
                            f"{a.shape[1]} samples, fewer than n_timepoints={n_timepoints}; use align='pad'"
                        )
                    row.append(a[:, :n_timepoints])
                else:
                    padded = np.full((a.shape[0], n_timepoints), float(pad_value))
                    k = min(a.shape[1], n_timepoints)
                    padded[:, :k] = a[:, :k]
                    row.append(padded)
            out[i] = np.concatenate(row, axis=0)
        if downsampled and antialias is None:
            _warn_downsampled(downsampled, n_timepoints)
        return (out, names) if return_names else out

    def labels(self, task: str) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(y, classes)`` for ``task``.

        ``y`` is 1-D for a single-label task (an :attr:`objects` column or a metadata column) and a
        ``(n_trials, n_labels)`` 0/1 matrix for a multi-label task; ``classes`` lists the class or
        label names (for single-label tasks, every value the object table knows, sorted).
        """
        objects = self.groups
        if task in self.multilabels:
            table = self.multilabels[task]
            missing = sorted(set(objects) - set(table.index))
            if missing:
                raise ValueError(f"task {task!r}: no labels for objects {missing[:10]}")
            return table.loc[objects].to_numpy(), np.asarray(table.columns, dtype=object)
        if task in self.objects.columns:
            column = self.objects[task]
            y = column.loc[objects].to_numpy()
        elif task in self.metadata.columns and task not in ("trial_id", "object_id"):
            column = self.metadata[task]
            y = column.to_numpy()
        else:
            raise KeyError(f"unknown task {task!r}; this TrialSet has tasks {sorted(self.tasks)}")
        missing_mask = pd.isna(y)
        if missing_mask.any():
            bad = sorted(set(objects[missing_mask]))
            raise ValueError(f"task {task!r}: no label for objects {bad[:10]}")
        classes = np.asarray(sorted(column.dropna().unique()))
        return y, classes

    # -- images -----------------------------------------------------------------------------
    def object_image(self, object_id: str, view: str) -> np.ndarray:
        """An object-level image as an array (read from disk if lazy)."""
        try:
            return _materialise(self.object_images[object_id][view])
        except KeyError:
            raise KeyError(f"no image {view!r} of object {object_id!r}") from None

    def sample_pairs(
        self, n_touches: int, *, n_pairs: int | None = None, random_state: int | None = None
    ) -> pd.DataFrame:
        """Pair object images with touches of the same object, seeded.

        Each row pairs one photo (``object_id``, ``view``) with ``n_touches`` distinct trials of that
        object (row positions in ``trials``), drawn without replacement — one photo with k touches,
        as Corradi et al. (paper 002) do. By default one pair per photo.
        """
        rng = np.random.default_rng(random_state)
        by_object = pd.Series(np.arange(len(self))).groupby(self.groups).apply(list).to_dict()
        photos = [(o, v) for o, views in self.object_images.items() for v in views]
        if not photos:
            raise ValueError("this TrialSet has no object images to pair")
        if n_pairs is not None:
            photos = [photos[i] for i in rng.choice(len(photos), size=n_pairs, replace=n_pairs > len(photos))]
        rows = []
        for obj, view in photos:
            pool = by_object.get(obj, [])
            if len(pool) < n_touches:
                raise ValueError(f"object {obj!r} has {len(pool)} trials, fewer than n_touches={n_touches}")
            rows.append({"object_id": obj, "view": view, "trials": tuple(rng.choice(pool, n_touches, replace=False))})
        return pd.DataFrame(rows)

    # -- files and display ------------------------------------------------------------------
    def save(self, fname: str | Path, *, overwrite: bool = False, compression: str | None = "default") -> Path:
        """Write to the hapticlearn HDF5 format (``docs/format.md``), atomically.

        ``compression``: ``"lzf"``, ``"gzip"``, ``"none"``/``None``; ``"default"`` is the measured default
        (``hapticlearn.io.DEFAULT_COMPRESSION``).
        """
        from .io import DEFAULT_COMPRESSION, write_trialset

        filt = DEFAULT_COMPRESSION if compression == "default" else compression
        return write_trialset(self, fname, overwrite=overwrite, compression=filt)

    def plot(self, trial: int | str = 0, **kwargs: Any):
        """Draw one trial, by position or trial id (:func:`hapticlearn.plotting.plot_trial`); returns the Figure."""
        from .plotting import plot_trial

        if isinstance(trial, str):
            ids = list(self.trial_ids)
            if trial not in ids:
                raise KeyError(f"no trial {trial!r} in this TrialSet; the first trial ids are {ids[:5]}")
            trial = ids.index(trial)
        if not -len(self) <= int(trial) < len(self):
            raise IndexError(f"trial position {trial} out of range for {len(self)} trials")
        return plot_trial(self._trials[int(trial)], **kwargs)

    # -- bridges to other libraries (hapticlearn.io._mne, _dataframe, _nwb; docs/bridges.md) ------------------
    def to_dataframe(self, **kwargs: Any) -> pd.DataFrame:
        """Every sample as one row of a long table (:func:`hapticlearn.io.to_dataframe`)."""
        from .io import to_dataframe

        return to_dataframe(self, **kwargs)

    def to_mne(self, **kwargs: Any) -> dict[tuple[str, float], Any]:
        """One ``mne.EpochsArray`` per (EP, sampling rate) (:func:`hapticlearn.io.to_mne`)."""
        from .io import to_mne

        return to_mne(self, **kwargs)

    @classmethod
    def from_mne(cls, epochs: Any, **kwargs: Any) -> TrialSet:
        """A TrialSet from ``mne.Epochs`` (:func:`hapticlearn.io.from_mne`)."""
        from .io import from_mne

        return from_mne(epochs, **kwargs)

    def to_nwb(self, fname: str | Path | None = None, **kwargs: Any) -> Any:
        """An ``NWBFile``, or an NWB file written atomically when ``fname`` is given (:func:`hapticlearn.io.to_nwb`)."""
        from .io import to_nwb

        return to_nwb(self, fname, **kwargs)

    @classmethod
    def from_nwb(cls, source: Any, **kwargs: Any) -> TrialSet:
        """A TrialSet from an NWB file or ``NWBFile`` written by :meth:`to_nwb` (:func:`hapticlearn.io.from_nwb`)."""
        from .io import from_nwb

        return from_nwb(source, **kwargs)

    @classmethod
    def from_arrays(
        cls,
        arrays: Mapping[str, np.ndarray],
        *,
        sfreq: Mapping[str, float],
        object_ids: Sequence[str],
        ch_names: Mapping[str, Sequence[str]] | None = None,
        trial_ids: Sequence[str] | None = None,
        objects: pd.DataFrame | None = None,
        multilabels: Mapping[str, pd.DataFrame] | None = None,
    ) -> TrialSet:
        """Build a TrialSet from ``{"ep/modality": array (n_trials, n_channels, n_samples)}``.

        The door for data that did not come from a reader (MNE's ``EpochsArray``).
        """
        n = len(object_ids)
        trial_ids = list(trial_ids) if trial_ids is not None else [f"trial{i:05d}" for i in range(n)]
        if len(trial_ids) != n:
            raise ValueError(f"{len(trial_ids)} trial_ids for {n} object_ids; give one per trial")
        signals: list[dict[str, dict[str, Signal]]] = [{} for _ in range(n)]
        for key, arr in arrays.items():
            if key.count("/") != 1:
                raise ValueError(f"array keys must be 'ep/modality', got {key!r}")
            ep, mod = key.split("/")
            arr = np.asarray(arr, dtype=float)
            if arr.ndim != 3 or arr.shape[0] != n:
                raise ValueError(f"{key!r}: expected shape ({n}, n_channels, n_samples), got {arr.shape}")
            if key not in sfreq:
                raise KeyError(f"no sampling rate for {key!r} in sfreq")
            names = list(ch_names[key]) if ch_names and key in ch_names else [f"ch{c}" for c in range(arr.shape[1])]
            for i in range(n):
                signals[i].setdefault(ep, {})[mod] = Signal(arr[i], sfreq[key], names)
        trials = [Trial(s, trial_id=tid, object_id=o) for s, tid, o in zip(signals, trial_ids, object_ids)]
        return cls(trials, objects=objects, multilabels=multilabels)

    def info(self) -> dict[str, Any]:
        """A JSON-ready summary: counts, EPs, modalities with rates and channel counts, tasks."""
        mods: dict[str, dict[str, Any]] = {}
        for t in self._trials:
            for ep, sigs in t.signals.items():
                for m, s in sigs.items():
                    entry = mods.setdefault(m, {"sfreq": s.sfreq, "n_channels": s.n_channels, "eps": []})
                    if ep not in entry["eps"]:
                        entry["eps"].append(ep)
        return {
            "n_trials": len(self),
            "n_objects": self.n_objects,
            "eps": self.eps,
            "modalities": mods,
            "tasks": self.tasks,
            "n_trial_images": sum(len(t.images) for t in self._trials),
            "n_object_images": sum(len(v) for v in self.object_images.values()),
            "provenance": self.provenance,
        }

    def __repr__(self) -> str:
        return (
            f"<TrialSet | {len(self)} trials | {self.n_objects} objects | EPs {self.eps} | tasks {sorted(self.tasks)}>"
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, TrialSet):
            return NotImplemented
        return (
            self._trials == other._trials
            and self.objects.equals(other.objects)
            and self.multilabels.keys() == other.multilabels.keys()
            and all(self.multilabels[k].equals(other.multilabels[k]) for k in self.multilabels)
            and self.provenance == other.provenance
            and {o: set(v) for o, v in self.object_images.items()}
            == {o: set(v) for o, v in other.object_images.items()}
            and all(
                np.array_equal(self.object_image(o, v), other.object_image(o, v))
                for o, views in self.object_images.items()
                for v in views
            )
        )

    __hash__ = None  # type: ignore[assignment]
