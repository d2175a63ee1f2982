"""MNE-Python bridge: a TrialSet as ``mne.EpochsArray`` objects, one per (EP, sampling rate), and back.

MNE holds one sampling rate and one length per ``Epochs``, so every EP becomes one ``EpochsArray``
per rate (``biotac0`` at 100 Hz and ``biotac0_pac`` at 2200 Hz go to two objects). Channels are named
``"<modality>/<channel>"``; shorter trials are padded with NaN to the longest and their true lengths
kept in ``epochs.metadata`` (``n_samples/<modality>``, ``-1`` where a trial lacks the modality), with
``trial_id``, ``object_id`` and the trial metadata. MNE stores data in SI units: values are scaled
by :data:`MNE_UNITS` (``mm`` → m × 1e-3, ``deg`` → rad × π/180, ``mA`` → A × 1e-3 …); dimensionless
units (``counts``, ``a.u.``, unknown) are kept as they are with ``FIFF_UNIT_NONE``. The original unit
strings, sensors, modality and trial order travel as JSON in ``info["description"]``, so
:func:`from_mne` gives the same signals back: bit for bit for SI and dimensionless units, within
one rounding (relative 1e-15) for scaled ones. What MNE cannot hold: images, the object and
multi-label tables (pass them to :func:`from_mne`) and provenance.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from .._trial import Signal, Trial
from .._trialset import TrialSet

__all__ = ["MNE_UNITS", "to_mne", "from_mne"]

_TAG = "hapticlearn.to_mne/1"

#: unit string -> (FIFF unit constant name, factor that turns a value into SI).
MNE_UNITS: dict[str, tuple[str, float]] = {
    "N": ("FIFF_UNIT_N", 1.0),
    "m": ("FIFF_UNIT_M", 1.0),
    "mm": ("FIFF_UNIT_M", 1e-3),
    "s": ("FIFF_UNIT_SEC", 1.0),
    "V": ("FIFF_UNIT_V", 1.0),
    "mV": ("FIFF_UNIT_V", 1e-3),
    "A": ("FIFF_UNIT_A", 1.0),
    "mA": ("FIFF_UNIT_A", 1e-3),
    "Pa": ("FIFF_UNIT_PA", 1.0),
    "kPa": ("FIFF_UNIT_PA", 1e3),
    "rad": ("FIFF_UNIT_RAD", 1.0),
    "deg": ("FIFF_UNIT_RAD", math.pi / 180),
    "K": ("FIFF_UNIT_K", 1.0),
    "degC": ("FIFF_UNIT_CEL", 1.0),
    "°C": ("FIFF_UNIT_CEL", 1.0),
}
_FIFF_TO_UNIT = {"FIFF_UNIT_N": "N", "FIFF_UNIT_M": "m", "FIFF_UNIT_SEC": "s", "FIFF_UNIT_V": "V",
                 "FIFF_UNIT_A": "A", "FIFF_UNIT_PA": "Pa", "FIFF_UNIT_RAD": "rad", "FIFF_UNIT_K": "K",
                 "FIFF_UNIT_CEL": "degC"}


def _mne():
    try:
        import mne
    except ImportError as err:  # pragma: no cover - mne is in the [mne] extra
        raise ImportError("the MNE bridge needs mne: pip install 'hapticlearn[mne]'") from err
    return mne


def _fiff(unit: str) -> tuple[int, float]:
    from mne.io.constants import FIFF

    name, scale = MNE_UNITS.get(unit, ("FIFF_UNIT_NONE", 1.0))
    return int(getattr(FIFF, name)), scale


def to_mne(
    trials: TrialSet,
    *,
    eps: str | Sequence[str] | None = None,
    modalities: str | Sequence[str] | None = None,
    ch_type: str | Mapping[str, str] = "misc",
) -> dict[tuple[str, float], Any]:
    """One ``mne.EpochsArray`` per (EP, sampling rate), keyed ``(ep, sfreq)``; one epoch per trial with that EP.

    Parameters
    ----------
    eps, modalities : str or list of str, optional
        What to export (default: everything).
    ch_type : str or mapping of modality to str
        MNE channel type of every channel, or per modality (default and missing modalities: ``"misc"``;
        tactile channels have no MNE type of their own).
    """
    mne = _mne()
    eps = [eps] if isinstance(eps, str) else list(eps) if eps is not None else trials.eps
    wanted = [modalities] if isinstance(modalities, str) else modalities
    out: dict[tuple[str, float], Any] = {}
    for ep in eps:
        rows = [(i, t) for i, t in enumerate(trials) if ep in t.signals]
        by_rate: dict[float, dict[str, Signal]] = {}  # rate -> modality -> first signal seen (the layout)
        for _, t in rows:
            for mod, sig in t.signals[ep].items():
                if wanted is None or mod in wanted:
                    layout = by_rate.setdefault(sig.sfreq, {})
                    if mod not in layout:
                        layout[mod] = sig
                    elif (sig.ch_names, sig.units, sig.sensor) != (layout[mod].ch_names, layout[mod].units,
                                                                 layout[mod].sensor):
                        raise ValueError(
                            f"trial {t.trial_id!r}, EP {ep!r}, modality {mod!r}: channels {sig.ch_names} or units "
                            f"differ from trial {rows[0][1].trial_id!r}'s; MNE needs one channel layout per Epochs"
                        )
        for sfreq, layout in by_rate.items():
            members = [(i, t) for i, t in rows if any(t.signals[ep].get(m) is not None
                                                      and t.signals[ep][m].sfreq == sfreq for m in layout)]
            n_times = max(t.signals[ep][m].n_samples for _, t in members for m in layout if m in t.signals[ep])
            ch_names = [f"{m}/{c}" for m, s in layout.items() for c in s.ch_names]
            data = np.full((len(members), len(ch_names), n_times), np.nan)
            lengths = {m: [] for m in layout}
            for k, (_, t) in enumerate(members):
                row = 0
                for m, s in layout.items():
                    sig = t.signals[ep].get(m)
                    if sig is not None and sig.sfreq != sfreq:
                        raise ValueError(f"trial {t.trial_id!r}, EP {ep!r}, modality {m!r}: {sig.sfreq:g} Hz, "
                                         f"other trials {sfreq:g} Hz")
                    if sig is not None:
                        scale = np.array([_fiff(u)[1] for u in s.units])[:, np.newaxis]
                        values = sig.data
                        data[k, row : row + s.n_channels, : sig.n_samples] = values * scale if (scale != 1).any() \
                            else values
                    lengths[m].append(sig.n_samples if sig is not None else -1)
                    row += s.n_channels
            types = [ch_type.get(m, "misc") if isinstance(ch_type, Mapping) else ch_type
                     for m, sig in layout.items() for _ in sig.ch_names]
            info = mne.create_info(ch_names, sfreq, ch_types=types, verbose=False)
            with info._unlock():
                for ch, unit in zip(info["chs"], [u for s in layout.values() for u in s.units]):
                    ch["unit"] = _fiff(unit)[0]
                info["description"] = json.dumps({
                    "format": _TAG,
                    "ep": ep,
                    "trial_order": [str(t) for t in trials.trial_ids],
                    "modalities": {m: {"ch_names": list(s.ch_names), "units": list(s.units), "sensor": s.sensor}
                                   for m, s in layout.items()},
                })
            meta = pd.DataFrame([{"trial_id": t.trial_id, "object_id": t.object_id, **t.meta} for _, t in members])
            for m, n in lengths.items():
                meta[f"n_samples/{m}"] = n
            events = np.column_stack([np.arange(len(members)) * n_times, np.zeros(len(members), int),
                                      np.ones(len(members), int)])
            out[(ep, sfreq)] = mne.EpochsArray(data, info, events=events, event_id={ep: 1}, tmin=0.0,
                                               metadata=meta, baseline=None, verbose=False)
    return out


def _layout_of(epochs: Any, ep: str | None) -> tuple[str, dict[str, dict], list[str]]:
    """The EP, per-modality layout and trial order recorded by :func:`to_mne`, or inferred from foreign Epochs."""
    try:
        desc = json.loads(epochs.info["description"] or "")
    except (TypeError, ValueError):
        desc = None
    if isinstance(desc, dict) and desc.get("format") == _TAG:
        return desc["ep"], desc["modalities"], desc.get("trial_order", [])
    from mne.io.constants import FIFF

    names = {int(getattr(FIFF, k)): k for k in _FIFF_TO_UNIT}
    layout: dict[str, dict] = {}
    for ch in epochs.info["chs"]:
        mod, _, name = ch["ch_name"].partition("/") if "/" in ch["ch_name"] else ("mne", "", ch["ch_name"])
        entry = layout.setdefault(mod, {"ch_names": [], "units": [], "sensor": ""})
        entry["ch_names"].append(name)
        entry["units"].append(_FIFF_TO_UNIT.get(names.get(int(ch["unit"]), ""), ""))
    return ep or "epochs", layout, []


def from_mne(
    epochs: Any | Mapping[Any, Any] | Iterable[Any],
    *,
    ep: str | None = None,
    objects: pd.DataFrame | None = None,
    multilabels: Mapping[str, pd.DataFrame] | None = None,
    provenance: Mapping[str, str] | None = None,
) -> TrialSet:
    """Rebuild a TrialSet from the output of :func:`to_mne` (a dict or list of Epochs, or one Epochs).

    Epochs from elsewhere work too: the EP is ``ep`` (default ``"epochs"``), channels named
    ``"modality/channel"`` are grouped by modality (others go to modality ``"mne"``), values are
    taken as SI, trial and object ids come from ``epochs.metadata`` (``trial_id``, ``object_id``)
    or are ``"epoch<i>"``.
    """
    if isinstance(epochs, Mapping):
        items = list(epochs.values())
    elif isinstance(epochs, Iterable) and not hasattr(epochs, "info"):
        items = list(epochs)
    else:
        items = [epochs]
    if not items:
        raise ValueError("from_mne: no Epochs given")
    per_trial: dict[str, dict[str, Any]] = {}
    order: dict[str, int] = {}
    for epo in items:
        ep_name, layout, trial_order = _layout_of(epo, ep)
        for tid in trial_order:
            order.setdefault(tid, len(order))
        data = epo.get_data(copy=False)
        meta = epo.metadata if epo.metadata is not None else pd.DataFrame(index=range(len(epo)))
        sfreq = float(epo.info["sfreq"])
        for k in range(len(epo)):
            row = meta.iloc[k].to_dict() if len(meta.columns) else {}
            tid = str(row.pop("trial_id", f"epoch{k}"))
            entry = per_trial.setdefault(tid, {"object_id": str(row.pop("object_id", tid)), "signals": {}, "meta": {}})
            row.pop("object_id", None)
            start = 0
            for mod, spec in layout.items():
                n_ch = len(spec["ch_names"])
                n = int(row.get(f"n_samples/{mod}", data.shape[2]))
                if n >= 0:
                    block = np.array(data[k, start : start + n_ch, :n], dtype=float)
                    scale = np.array([_fiff(u)[1] for u in spec["units"]])[:, np.newaxis]
                    if (scale != 1).any():
                        block = block / scale
                    sig = Signal(block, sfreq, spec["ch_names"], spec["units"], spec.get("sensor", ""))
                    entry["signals"].setdefault(ep_name, {})[mod] = sig
                start += n_ch
            entry["meta"].update({c: v for c, v in row.items() if not c.startswith("n_samples/")
                                  and not (np.isscalar(v) and pd.isna(v))})
    ids = sorted(per_trial, key=lambda tid: order.get(tid, len(order)))  # the TrialSet's order (stable otherwise)
    trials = [Trial(per_trial[tid]["signals"], trial_id=tid, object_id=per_trial[tid]["object_id"],
                    meta=per_trial[tid]["meta"]) for tid in ids]
    return TrialSet(trials, objects=objects, multilabels=multilabels, provenance=provenance)
