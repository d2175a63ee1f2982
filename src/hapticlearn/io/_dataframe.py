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
    categories: dict[str, dict[str, int]] = {c: {} for c in _CATEGORICAL}
    codes: dict[str, list[np.ndarray]] = {c: [] for c in _CATEGORICAL}
    numbers: dict[str, list[np.ndarray]] = {"sfreq": [], "sample": [], "time": [], "value": []}

    def code(column: str, value: str) -> int:
        return categories[column].setdefault(value, len(categories[column]))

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
                for col, value in (("trial_id", t.trial_id), ("object_id", t.object_id), ("ep", ep),
                                   ("modality", mod), ("sensor", sig.sensor)):
                    codes[col].append(np.full(size, code(col, value), dtype=np.int32))
                for col, values in (("channel", sig.ch_names), ("unit", sig.units)):
                    codes[col].append(np.repeat(np.array([code(col, v) for v in values], dtype=np.int32), n))
                samples = np.tile(np.arange(n, dtype=np.int64), n_ch)
                numbers["sfreq"].append(np.full(size, sig.sfreq))
                numbers["sample"].append(samples)
                numbers["time"].append(samples / sig.sfreq)
                numbers["value"].append(data.reshape(-1))
    columns: dict[str, object] = {}
    for col in DATAFRAME_COLUMNS:
        if col in _CATEGORICAL:
            values = np.concatenate(codes[col]) if codes[col] else np.empty(0, dtype=np.int32)
            columns[col] = pd.Categorical.from_codes(values, categories=list(categories[col]))
        else:
            empty = np.empty(0, dtype=np.int64 if col == "sample" else float)
            columns[col] = np.concatenate(numbers[col]) if numbers[col] else empty
    return pd.DataFrame(columns)


def _codes(df: pd.DataFrame, column: str) -> tuple[np.ndarray, np.ndarray]:
    """``(codes, values)`` of a column, codes numbered in order of first appearance."""
    codes, uniques = pd.factorize(df[column], sort=False)
    if (codes < 0).any():
        first = int(np.argmax(codes < 0))
        raise ValueError(f"from_dataframe: column {column!r} has missing values (first at row {first})")
    return codes, np.asarray(uniques, dtype=object)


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
    trial, trial_names = _codes(df, "trial_id")
    obj, obj_names = _codes(df, "object_id")
    ep, ep_names = _codes(df, "ep")
    mod, mod_names = _codes(df, "modality")
    chan, chan_names = _codes(df, "channel")
    unit, unit_names = _codes(df, "unit") if "unit" in df.columns else (None, None)
    sensor, sensor_names = _codes(df, "sensor") if "sensor" in df.columns else (None, None)
    sample = df["sample"].to_numpy()
    value = df["value"].to_numpy(dtype=float)
    sfreq = df["sfreq"].to_numpy(dtype=float)
    key = (trial.astype(np.int64) * len(ep_names) + ep) * len(mod_names) + mod
    order = np.argsort(key, kind="stable")
    keys, starts = np.unique(key[order], return_index=True)
    stops = np.r_[starts[1:], len(order)]
    first_row = order[starts]
    signals: dict[int, dict[str, dict[str, Signal]]] = {}
    object_of: dict[int, int] = {}
    for g in np.argsort(first_row, kind="stable"):  # groups in order of first appearance
        rows = order[starts[g] : stops[g]]
        t, e, m = int(trial[rows[0]]), int(ep[rows[0]]), int(mod[rows[0]])
        where = f"trial {trial_names[t]!r}, EP {ep_names[e]!r}, modality {mod_names[m]!r}"
        o = np.unique(obj[rows])
        if len(o) != 1 or object_of.setdefault(t, int(o[0])) != int(o[0]):
            raise ValueError(f"trial {trial_names[t]!r}: column 'object_id' must have one value per trial")
        ch_codes, ch_first = np.unique(chan[rows], return_index=True)
        ch_codes = ch_codes[np.argsort(ch_first)]
        rank = np.empty(int(chan_names.size), dtype=np.int64)
        rank[ch_codes] = np.arange(len(ch_codes))
        r = rank[chan[rows]]
        channels = [str(chan_names[c]) for c in ch_codes]
        counts = np.bincount(r, minlength=len(channels))
        if len(set(counts.tolist())) != 1:
            sizes = dict(zip(channels, counts.tolist()))
            raise ValueError(f"{where}: channels have different numbers of samples {sizes}")
        n = int(counts[0])
        within = np.lexsort((sample[rows], r))
        got = sample[rows][within].reshape(len(channels), n)
        if not (got == np.arange(n)).all():
            c, k = np.argwhere(got != np.arange(n))[0]
            raise ValueError(f"{where}, channel {channels[c]!r}: samples must be 0..{n - 1} once each, "
                             f"got {got[c, k]} at position {k}")
        rates = np.unique(sfreq[rows])
        if len(rates) != 1:
            raise ValueError(f"{where}: column 'sfreq' must have one value, got {rates[:5].tolist()}")
        name = ""
        if sensor is not None:
            found = np.unique(sensor[rows])
            if len(found) != 1:
                raise ValueError(f"{where}: column 'sensor' must have one value, got {sensor_names[found].tolist()}")
            name = str(sensor_names[found[0]])
        units = None
        if unit is not None:
            per_channel = unit[rows][within].reshape(len(channels), n)
            if (per_channel != per_channel[:, :1]).any():
                c = int(np.argwhere((per_channel != per_channel[:, :1]).any(axis=1))[0, 0])
                raise ValueError(f"{where}, channel {channels[c]!r}: column 'unit' must have one value")
            units = [str(unit_names[u]) for u in per_channel[:, 0]] if n else [""] * len(channels)
        data = value[rows][within].reshape(len(channels), n)
        signals.setdefault(t, {}).setdefault(str(ep_names[e]), {})[str(mod_names[m])] = Signal(
            data, float(rates[0]), channels, units, name
        )
    trials = [
        Trial(sig, trial_id=str(trial_names[t]), object_id=str(obj_names[object_of[t]]),
              meta=meta_by_trial.get(str(trial_names[t])))
        for t, sig in signals.items()
    ]
    return TrialSet(trials, objects=objects, multilabels=multilabels, provenance=provenance)
