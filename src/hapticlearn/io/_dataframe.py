"""A TrialSet as one long pandas table (one row per sample of one channel) and back.

Long ("tidy") format is what pandas, seaborn and SQL tools expect: ``groupby`` by EP, modality or
channel, plot with ``hue=``. The table holds the signals exactly (values, channel names and order,
units, rates, sensors, EP and modality order, trial order, object ids); it does not hold trial
metadata, the object and multi-label tables, images or provenance: pass those back to
:func:`from_dataframe` (``ts.metadata``, ``ts.objects``, ``ts.multilabels``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from .._trial import Signal, Trial
from .._trialset import TrialSet

__all__ = ["DATAFRAME_COLUMNS", "to_dataframe", "from_dataframe"]

#: The columns of :func:`to_dataframe`, in order.
DATAFRAME_COLUMNS = (
    "trial_id",
    "object_id",
    "ep",
    "modality",
    "channel",
    "unit",
    "sensor",
    "sfreq",
    "sample",
    "time",
    "value",
)
_CATEGORICAL = ("trial_id", "object_id", "ep", "modality", "channel", "unit", "sensor")


def _as_list(value: str | Sequence[str] | None) -> list[str] | None:
    return [value] if isinstance(value, str) else list(value) if value is not None else None


def to_dataframe(
    trials: TrialSet, *, eps: str | Sequence[str] | None = None, modalities: str | Sequence[str] | None = None
) -> pd.DataFrame:
    """Every sample of every chosen signal as one row of a long table (columns :data:`DATAFRAME_COLUMNS`).

    ``sample`` is the index within the signal and ``time = sample / sfreq`` in seconds (every signal
    starts at 0 s within its EP). Text columns are categoricals, so a table of millions of rows stays
    small. Rows are ordered by trial, EP, modality, channel, then sample.
    """
    if not isinstance(trials, TrialSet):
        raise TypeError(f"to_dataframe needs a TrialSet, got {type(trials).__name__}")
    eps, modalities = _as_list(eps), _as_list(modalities)
    pieces: dict[str, list[np.ndarray]] = {c: [] for c in DATAFRAME_COLUMNS}
    for t in trials:
        for ep, mods in t.signals.items():
            if eps is not None and ep not in eps:
                continue
            for mod, sig in mods.items():
                if modalities is not None and mod not in modalities:
                    continue
                data = sig.data
                n_ch, n = data.shape
                size = n_ch * n
                samples = np.tile(np.arange(n), n_ch)
                for col, value in (
                    ("trial_id", t.trial_id),
                    ("object_id", t.object_id),
                    ("ep", ep),
                    ("modality", mod),
                    ("sensor", sig.sensor),
                ):
                    pieces[col].append(np.full(size, value, dtype=object))
                pieces["channel"].append(np.repeat(np.asarray(sig.ch_names, dtype=object), n))
                pieces["unit"].append(np.repeat(np.asarray(sig.units, dtype=object), n))
                pieces["sfreq"].append(np.full(size, sig.sfreq))
                pieces["sample"].append(samples)
                pieces["time"].append(samples / sig.sfreq)
                pieces["value"].append(data.reshape(-1))
    columns: dict[str, object] = {}
    for col in DATAFRAME_COLUMNS:
        if col in _CATEGORICAL:
            values = np.concatenate(pieces[col]) if pieces[col] else np.empty(0, dtype=object)
            columns[col] = pd.Categorical(values, categories=list(dict.fromkeys(values)))
        elif col == "sample":
            columns[col] = np.concatenate(pieces[col]) if pieces[col] else np.empty(0, dtype=np.int64)
        else:
            columns[col] = np.concatenate(pieces[col]) if pieces[col] else np.empty(0)
    return pd.DataFrame(columns)


def _one_value(group: pd.DataFrame, column: str, where: str) -> object:
    values = pd.unique(group[column].astype(object))
    if len(values) != 1:
        raise ValueError(f"{where}: column {column!r} must have one value, got {list(values)[:5]}")
    return values[0]


def from_dataframe(
    df: pd.DataFrame,
    *,
    metadata: pd.DataFrame | None = None,
    objects: pd.DataFrame | None = None,
    multilabels: Mapping[str, pd.DataFrame] | None = None,
    provenance: Mapping[str, str] | None = None,
) -> TrialSet:
    """Rebuild a TrialSet from a long table written by :func:`to_dataframe` (or built alike).

    Required columns: ``trial_id, object_id, ep, modality, channel, sample, value`` and ``sfreq``;
    ``unit`` and ``sensor`` are optional. Trials, EPs, modalities and channels keep their order of
    first appearance; within a channel, rows may come in any order, but the samples must be exactly
    ``0 .. n-1`` and every channel of a signal must have the same ``n``. ``metadata`` (one row per
    trial with a ``trial_id`` column, as :attr:`TrialSet.metadata`) gives back the trials' ``meta``.
    """
    required = ("trial_id", "object_id", "ep", "modality", "channel", "sfreq", "sample", "value")
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise ValueError(f"from_dataframe: missing columns {missing}; the table has {list(df.columns)}")
    meta_by_trial: dict[str, dict] = {}
    if metadata is not None:
        if "trial_id" not in metadata.columns:
            raise ValueError("from_dataframe: metadata needs a 'trial_id' column")
        for row in metadata.to_dict("records"):
            tid = str(row.pop("trial_id"))
            row.pop("object_id", None)
            meta_by_trial[tid] = {k: v for k, v in row.items() if not (np.isscalar(v) and pd.isna(v))}
    trials = []
    for tid, by_trial in df.groupby("trial_id", sort=False, observed=True):
        tid = str(tid)
        object_id = str(_one_value(by_trial, "object_id", f"trial {tid!r}"))
        signals: dict[str, dict[str, Signal]] = {}
        for (ep, mod), g in by_trial.groupby(["ep", "modality"], sort=False, observed=True):
            where = f"trial {tid!r}, EP {ep!r}, modality {mod!r}"
            channels, codes = pd.unique(g["channel"].astype(str)), pd.factorize(g["channel"].astype(str))[0]
            counts = np.bincount(codes, minlength=len(channels))
            if len(set(counts)) != 1:
                bad = channels[int(np.argmin(counts))]
                raise ValueError(f"{where}: channels have different numbers of samples {dict(zip(channels, counts))}"
                                 f" (first short channel {bad!r})")
            n = int(counts[0])
            sample = g["sample"].to_numpy()
            order = np.lexsort((sample, codes))
            got = sample[order].reshape(len(channels), n)
            if not (got == np.arange(n)).all():
                ch, k = np.argwhere(got != np.arange(n))[0]
                raise ValueError(
                    f"{where}, channel {channels[ch]!r}: samples must be 0..{n - 1} once each, "
                    f"got {got[ch, k]} at position {k}"
                )
            data = g["value"].to_numpy(dtype=float)[order].reshape(len(channels), n)
            sfreq = float(_one_value(g, "sfreq", where))
            sensor = str(_one_value(g, "sensor", where)) if "sensor" in g.columns else ""
            if "unit" in g.columns:
                units = [str(_one_value(u, "unit", f"{where}, channel {c!r}"))
                         for c, u in g.groupby(g["channel"].astype(str), sort=False)]
            else:
                units = None
            signals.setdefault(str(ep), {})[str(mod)] = Signal(data, sfreq, list(channels), units, sensor)
        trials.append(Trial(signals, trial_id=tid, object_id=object_id, meta=meta_by_trial.get(tid)))
    return TrialSet(trials, objects=objects, multilabels=multilabels, provenance=provenance)
