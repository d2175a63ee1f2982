"""NWB bridge (pynwb): a TrialSet as one ``NWBFile`` and back.

Layout: trials are laid end to end on one session clock (``gap`` seconds apart); each modality is one
``TimeSeries`` in ``acquisition`` (data ``(n_samples, n_channels)``, float64 timestamps at the
modality's rate from each EP's start); every (trial, EP) is a row of the ``eps`` ``TimeIntervals``
table (``trial_id``, ``object``, ``ep`` and references ``(idx_start, count)`` into the series it
covers); trials are rows of the NWB ``trials`` table (``trial_id``, ``object``, ``meta`` as JSON); the
object table and each multi-label table are ``DynamicTable`` objects in the processing module
``hapticlearn``. Object ids sit in columns named ``object`` because ``object_id`` is reserved in NWB.
Channel names, units, the rate and the sensor of each series are JSON in its ``description`` (a
``TimeSeries`` has one ``unit`` field: the common unit, or ``"mixed"``). Provenance is JSON in
``notes``. :func:`from_nwb` gives back an equal TrialSet (values bit for bit, names, units, rates, EP
order and boundaries, ids, metadata with types, object and multi-label tables, trial and object
images as ``Images`` containers in the same module: ``(H, W)``, ``(H, W, 3)`` or ``(H, W, 4)``, any
dtype). A modality must have one rate and one channel layout in the whole set.
"""

from __future__ import annotations

import json
import os
import tempfile
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._trial import Signal, Trial
from .._trialset import TrialSet

__all__ = ["to_nwb", "from_nwb"]

_TAG = "hapticlearn.to_nwb/1"
_EPOCH = datetime(1970, 1, 1, tzinfo=timezone.utc)


def _pynwb():
    try:
        import pynwb
    except ImportError as err:  # pragma: no cover - pynwb is in the [nwb] extra
        raise ImportError("the NWB bridge needs pynwb: pip install 'hapticlearn[nwb]'") from err
    return pynwb


def _table(name: str, description: str, frame: pd.DataFrame) -> Any:
    """A ``DynamicTable`` of ``frame`` (index -> column ``object``); missing strings: a ``<col>__missing`` mask."""
    from hdmf.common import DynamicTable, VectorData

    clash = [c for c in frame.columns if c == "object" or str(c).endswith("__missing")]
    if clash:
        raise ValueError(f"{name}: columns {clash} are reserved by the NWB layout; rename them")

    columns = [VectorData(name="object", description="object id", data=[str(i) for i in frame.index])]
    kinds = {}
    for col in frame.columns:
        values = frame[col]
        if pd.api.types.is_bool_dtype(values) or pd.api.types.is_numeric_dtype(values):
            columns.append(VectorData(name=str(col), description=f"{col} ({values.dtype})", data=values.to_numpy()))
            kinds[str(col)] = str(values.dtype)
        else:
            missing = values.isna().to_numpy()
            columns.append(VectorData(name=str(col), description=str(col),
                                      data=["" if m else str(v) for v, m in zip(values, missing)]))
            columns.append(VectorData(name=f"{col}__missing", description=f"{col} is missing", data=missing))
            kinds[str(col)] = f"string:{values.dtype}"
    return DynamicTable(name=name, description=json.dumps({"description": description, "columns": kinds}),
                        columns=columns)


def _frame(table: Any) -> pd.DataFrame:
    """Inverse of :func:`_table`."""
    kinds = json.loads(table.description)["columns"]
    index = pd.Index([str(v) for v in table["object"].data[:]], name="object_id")
    data = {}
    for col, kind in kinds.items():
        values = table[col].data[:]
        if kind.startswith("string:"):
            missing = np.asarray(table[f"{col}__missing"].data[:], dtype=bool)
            texts = [np.nan if m else (v.decode() if isinstance(v, bytes) else str(v)) for v, m in zip(values, missing)]
            data[col] = pd.Series(texts, index=index, dtype=kind.split(":", 1)[1])
        else:
            data[col] = pd.Series(np.asarray(values).astype(kind), index=index)
    return pd.DataFrame(data, index=index)


def _images(name: str, description: dict, images: dict[str, np.ndarray], where: str) -> Any:
    """An ``Images`` container of ``images`` (names, order and ``description`` as JSON in its description)."""
    from pynwb.base import Images
    from pynwb.image import GrayscaleImage, RGBAImage, RGBImage

    kinds = {3: RGBImage, 4: RGBAImage}
    items = []
    for key, img in images.items():
        img = np.asarray(img)
        kind = GrayscaleImage if img.ndim == 2 else kinds.get(img.shape[2])
        if kind is None:
            raise ValueError(f"{where}, image {key!r}: NWB holds (H, W), (H, W, 3) or (H, W, 4), got {img.shape}")
        items.append(kind(name=key, data=img))
    return Images(name=name, description=json.dumps({**description, "names": list(images)}), images=items)


def to_nwb(
    trials: TrialSet,
    fname: str | os.PathLike | None = None,
    *,
    overwrite: bool = False,
    gap: float = 1.0,
    session_start_time: datetime | None = None,
    identifier: str | None = None,
) -> Any:
    """The TrialSet as a ``pynwb.NWBFile``; with ``fname``, written there atomically and the path returned.

    ``session_start_time`` defaults to 1970-01-01 UTC and ``identifier`` to a name derived from the
    trial ids, so the same TrialSet always gives the same file content.
    """
    pynwb = _pynwb()
    from pynwb import TimeSeries
    from pynwb.epoch import TimeIntervals

    if not isinstance(trials, TrialSet):
        raise TypeError(f"to_nwb needs a TrialSet, got {type(trials).__name__}")
    if not gap > 0:
        raise ValueError(f"gap must be > 0 s (it keeps the EPs' samples apart on the session clock), got {gap}")
    if fname is not None:
        fname = Path(fname)
        if fname.suffix.lower() != ".nwb":
            raise ValueError(f"{fname}: an NWB file must end in .nwb")
        if fname.exists() and not overwrite:
            raise FileExistsError(f"{fname} exists; pass overwrite=True to replace it")
    # one layout per modality, and where each (trial, EP) lies on the session clock
    layout: dict[str, Signal] = {}
    rows, cursor = [], 0.0
    for t in trials:
        trial_start = cursor
        for ep, mods in t.signals.items():
            duration = max((s.duration for s in mods.values()), default=0.0)
            rows.append((t, ep, cursor, cursor + duration))
            for mod, sig in mods.items():
                first = layout.setdefault(mod, sig)
                if (sig.sfreq, sig.ch_names, sig.units, sig.sensor) != (first.sfreq, first.ch_names, first.units,
                                                                       first.sensor):
                    raise ValueError(
                        f"trial {t.trial_id!r}, EP {ep!r}, modality {mod!r}: rate, channels, units or sensor differ "
                        "from its first appearance; NWB holds one TimeSeries per modality"
                    )
            cursor += duration + gap
        if cursor == trial_start:
            cursor += gap
    nwb = pynwb.NWBFile(
        session_description=trials.provenance.get("source", "hapticlearn TrialSet"),
        identifier=identifier or f"hapticlearn-{len(trials)}-trials-{trials.trial_ids[0] if len(trials) else ''}",
        session_start_time=session_start_time or _EPOCH,
        notes=json.dumps({"format": _TAG, "provenance": trials.provenance}),
    )
    series, here_of = {}, {}
    for mod, first in layout.items():
        data, stamps, here = [], [], {}
        n = 0
        for k, (t, ep, start, _) in enumerate(rows):
            sig = t.signals[ep].get(mod)
            if sig is None:
                continue
            data.append(sig.data.T)
            stamps.append(start + np.arange(sig.n_samples) / sig.sfreq)
            here[k] = (n, sig.n_samples)
            n += sig.n_samples
        units = set(first.units)
        series[mod] = TimeSeries(
            name=mod,
            data=np.concatenate(data) if data else np.empty((0, first.n_channels)),
            timestamps=np.concatenate(stamps) if stamps else np.empty(0),
            unit=units.pop() if len(units) == 1 else "mixed",
            description=json.dumps({"ch_names": list(first.ch_names), "units": list(first.units),
                                    "sfreq": first.sfreq, "sensor": first.sensor}),
        )
        nwb.add_acquisition(series[mod])
        here_of[mod] = here
    eps = TimeIntervals(name="eps", description="one row per (trial, EP): the EP's span on the session clock")
    for col, desc in (("trial_id", "trial id"), ("object", "object id"), ("ep", "exploratory procedure")):
        eps.add_column(name=col, description=desc)
    for k, (t, ep, start, stop) in enumerate(rows):
        # the series this EP covers, in the trial's own modality order; pynwb finds (idx_start, count) from the
        # timestamps, which the gap between EPs makes unambiguous (checked against what was laid out)
        eps.add_interval(start_time=start, stop_time=stop, trial_id=t.trial_id, object=t.object_id, ep=ep,
                         timeseries=[series[mod] for mod in t.signals[ep]])
        for ref, mod in zip(eps["timeseries"][len(eps) - 1], t.signals[ep]):
            if (ref.idx_start, ref.count) != here_of[mod][k] and here_of[mod][k][1] > 0:
                raise AssertionError(f"trial {t.trial_id!r}, EP {ep!r}, {mod!r}: interval reference mismatch")
    nwb.add_time_intervals(eps)
    nwb.add_trial_column(name="trial_id", description="trial id")
    nwb.add_trial_column(name="object", description="object id")
    nwb.add_trial_column(name="meta", description="the trial's metadata as JSON (str/int/float/bool values)")
    for t in trials:
        spans = [(a, b) for tt, _, a, b in rows if tt is t]
        start, stop = (spans[0][0], spans[-1][1]) if spans else (0.0, 0.0)
        nwb.add_trial(start_time=start, stop_time=stop, trial_id=t.trial_id, object=t.object_id,
                      meta=json.dumps(t.meta))
    module = nwb.create_processing_module(name="hapticlearn", description="object labels of the TrialSet")
    module.add(_table("objects", "one row per object: single-label properties", trials.objects))
    for task, table in trials.multilabels.items():
        module.add(_table(f"multilabel_{task}", f"multi-label task {task!r}: 0/1 per object and label", table))
    for i, t in enumerate(trials):
        if t.images:
            images = {k: t.image(k) for k in t.images}
            module.add(_images(f"trial_images_{i:07d}", {"trial_id": t.trial_id}, images, f"trial {t.trial_id!r}"))
    for k, (obj, views) in enumerate(trials.object_images.items()):
        images = {v: trials.object_image(obj, v) for v in views}
        module.add(_images(f"object_images_{k:07d}", {"object_id": obj}, images, f"object {obj!r}"))
    if fname is None:
        return nwb
    fd, tmp = tempfile.mkstemp(dir=fname.parent, prefix=f".{fname.name}.", suffix=".tmp.nwb")
    os.close(fd)
    try:
        with pynwb.NWBHDF5IO(tmp, "w") as io:
            io.write(nwb)
        os.replace(tmp, fname)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return fname


def _read(nwb: Any) -> TrialSet:
    try:
        notes = json.loads(nwb.notes or "")
    except (TypeError, ValueError):
        notes = None
    if not isinstance(notes, dict) or notes.get("format") != _TAG:
        raise ValueError("this NWB file was not written by hapticlearn.io.to_nwb (no hapticlearn notes)")
    specs = {name: json.loads(ts.description) for name, ts in nwb.acquisition.items()}
    arrays = {name: np.asarray(ts.data[:]) for name, ts in nwb.acquisition.items()}
    trial_rows = nwb.trials.to_dataframe() if nwb.trials is not None else pd.DataFrame()
    signals: dict[str, dict[str, dict[str, Signal]]] = {str(r.trial_id): {} for r in trial_rows.itertuples()}
    eps = nwb.intervals["eps"]
    for k in range(len(eps)):
        tid, ep = str(eps["trial_id"][k]), str(eps["ep"][k])
        if tid not in signals:
            raise ValueError(f"EP interval {k} names trial {tid!r}, which is not in the trials table")
        mods = signals[tid].setdefault(ep, {})
        for ref in eps["timeseries"][k]:
            name, spec = ref.timeseries.name, specs[ref.timeseries.name]
            block = arrays[name][ref.idx_start : ref.idx_start + ref.count].T if ref.count > 0 else \
                np.empty((len(spec["ch_names"]), 0))
            mods[name] = Signal(np.ascontiguousarray(block, dtype=float), spec["sfreq"], spec["ch_names"],
                                spec["units"], spec["sensor"])
    module = nwb.processing["hapticlearn"]
    trial_images: dict[str, dict[str, np.ndarray]] = {}
    object_images: dict[str, dict[str, np.ndarray]] = {}
    for name in module.data_interfaces:
        if name.startswith(("trial_images_", "object_images_")):
            container = module[name]
            desc = json.loads(container.description)
            arrays = {k: np.asarray(container.images[k].data[:]) for k in desc["names"]}
            if name.startswith("trial_images_"):
                trial_images[desc["trial_id"]] = arrays
            else:
                object_images[desc["object_id"]] = arrays
    trials = [Trial(signals[str(r.trial_id)], trial_id=str(r.trial_id), object_id=str(r.object),
                    images=trial_images.get(str(r.trial_id)), meta=json.loads(r.meta)) for r in trial_rows.itertuples()]
    objects = _frame(module["objects"])
    multilabels = {name[len("multilabel_"):]: _frame(module[name]).astype(np.int8)
                   for name in module.data_interfaces if name.startswith("multilabel_")}
    return TrialSet(trials, objects=objects, multilabels=multilabels, object_images=object_images,
                    provenance=notes["provenance"])


def from_nwb(source: str | os.PathLike | Any) -> TrialSet:
    """Read a TrialSet from an NWB file (or an ``NWBFile`` in memory) written by :func:`to_nwb`."""
    pynwb = _pynwb()
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such file")
        with pynwb.NWBHDF5IO(str(path), "r") as io:
            try:
                return _read(io.read())
            except (KeyError, ValueError) as err:
                raise ValueError(f"{path}: {err}") from err
    return _read(source)

