"""Reader of schema-version-1 files (one group per trial, metadata in attributes); kept so old files still open."""

from __future__ import annotations

from typing import Any

import h5py
import numpy as np
import pandas as pd

from .._trial import Signal, Trial
from .._trialset import TrialSet
from ._hdf5_common import FormatError, H5LazyArray, bounded_json, check_array, check_stored, guard

__all__ = ["read_v1"]


def _attr(node: h5py.HLObject, key: str, path: str, where: str) -> Any:
    with guard(path, f"{where}: attribute {key!r}"):
        if key not in node.attrs:
            raise FormatError(f"{path}: {where}: missing attribute {key!r}")
        value = node.attrs[key]
    return value.decode("utf-8") if isinstance(value, bytes) else value


def _str_attr(node: h5py.HLObject, key: str, path: str, where: str) -> str:
    value = _attr(node, key, path, where)
    if not isinstance(value, str):
        raise FormatError(f"{path}: {where}: attribute {key!r} must be a string, got {type(value).__name__}")
    return value


def _json_attr(node: h5py.HLObject, key: str, path: str, where: str, kind: type, depth: int = 1) -> Any:
    value = bounded_json(_str_attr(node, key, path, where), depth, path, f"{where}: attribute {key!r}")
    if not isinstance(value, kind):
        raise FormatError(f"{path}: {where}: attribute {key!r} must be a JSON {kind.__name__}")
    return value


def _names(value: list, path: str, where: str) -> list[str]:
    if not all(isinstance(v, str) for v in value) or len(set(value)) != len(value):
        raise FormatError(f"{path}: {where}: names must be unique strings, got {value[:10]!r}")
    return value


def _child(group: h5py.Group, name: str, path: str, where: str, dataset: bool = False) -> Any:
    with guard(path, f"{where}: {name!r}"):
        if name not in group:
            raise FormatError(f"{path}: {where}: missing {name!r}")
        node = group[name]
    if dataset and not isinstance(node, h5py.Dataset):
        raise FormatError(f"{path}: {where}: {name!r} is not a dataset")
    if not dataset and not isinstance(node, h5py.Group):
        raise FormatError(f"{path}: {where}: {name!r} is not a group")
    return node


def _array(ds: h5py.Dataset, role: str, preload: bool, path: str, where: str, stamp: Any) -> Any:
    with guard(path, where):
        shape, dtype = ds.shape, ds.dtype
        if dtype.kind not in "iuf":
            raise FormatError(f"{path}: {where}: dtype {dtype} is not a real number type")
        if not preload:
            return H5LazyArray(path, ds.name, shape, dtype, where, stamp, role)
        check_stored(ds, path, where, checksummed=False)
        return check_array(ds[()], role, path, where)


def _read_table(group: h5py.Group, path: str, where: str) -> pd.DataFrame:
    columns = _names(_json_attr(group, "columns", path, where, list), path, f"{where}: columns")
    with guard(path, f"{where}/index"):
        raw = _child(group, "index", path, where, dataset=True)[()]
        index = [s.decode("utf-8") if isinstance(s, bytes) else s for s in np.asarray(raw, dtype=object).ravel()]
    if not all(isinstance(i, str) for i in index):
        raise FormatError(f"{path}: {where}/index: object ids must be strings")
    data = {}
    for i, col in enumerate(columns):
        cw = f"{where}/c{i:04d} (column {col!r})"
        ds = _child(group, f"c{i:04d}", path, where, dataset=True)
        kind = _str_attr(ds, "kind", path, cw)
        with guard(path, cw):
            values = ds[()]
            if values.shape != (len(index),):
                raise FormatError(f"{path}: {cw}: {values.shape} values for {len(index)} objects")
            if kind == "numeric":
                if values.dtype.kind not in "biuf":
                    raise FormatError(f"{path}: {cw}: numeric column of dtype {values.dtype}")
                data[col] = values
            elif kind == "string":
                missing = np.asarray(_attr(ds, "missing", path, cw))
                if missing.dtype != bool or missing.shape != values.shape:
                    raise FormatError(f"{path}: {cw}: attribute 'missing' must be {len(index)} bools")
                cells = [None if m else bounded_json(s.decode("utf-8"), 0, path, cw) for s, m in zip(values, missing)]
                if not all(c is None or isinstance(c, str) for c in cells):
                    raise FormatError(f"{path}: {cw}: string column holds non-string values")
                data[col] = np.array(cells, dtype=object)
            else:
                raise FormatError(f"{path}: {cw}: unknown column kind {kind!r}")
    return pd.DataFrame(data, index=pd.Index(index, name="object_id"), columns=columns)


def read_v1(f: h5py.File, path: str, preload: bool, stamp: Any) -> TrialSet:
    """Read an open schema-1 file (validated: every failure is a :class:`FormatError`)."""
    for group in ("trials", "objects", "multilabels", "object_images"):
        _child(f, group, path, "/")
    trials = []
    with guard(path, "trials"):
        keys = sorted(f["trials"])
    for key in keys:
        g = _child(f["trials"], key, path, "trials")
        tw = f"trials/{key}"
        trial_id = _str_attr(g, "trial_id", path, tw)
        tw = f"trial {trial_id!r} (trials/{key})"
        object_id = _str_attr(g, "object_id", path, tw)
        meta = _json_attr(g, "meta", path, tw, dict)
        signals: dict[str, dict[str, Signal]] = {}
        sg = _child(g, "signals", path, tw)
        for ep in _names(_json_attr(g, "eps", path, tw, list), path, f"{tw}: eps"):
            eg = _child(sg, ep, path, f"{tw}, signals")
            signals[ep] = {}
            for mod in _names(_json_attr(eg, "modalities", path, f"{tw}, EP {ep!r}", list), path, f"{tw}, EP {ep!r}"):
                sw = f"{tw}, EP {ep!r}, modality {mod!r}"
                ds = _child(eg, mod, path, f"{tw}, EP {ep!r}", dataset=True)
                ch_names = _names(_json_attr(ds, "ch_names", path, sw, list), path, f"{sw}: ch_names")
                units = _json_attr(ds, "units", path, sw, list)
                if not all(isinstance(u, str) for u in units):
                    raise FormatError(f"{path}: {sw}: units must be strings")
                with guard(path, sw):
                    shape = ds.shape
                if len(shape) != 2 or shape[0] != len(ch_names) or len(units) != len(ch_names):
                    raise FormatError(
                        f"{path}: {sw}: data shape {shape} does not match {len(ch_names)} channel names "
                        f"and {len(units)} units"
                    )
                sfreq = _attr(ds, "sfreq", path, sw)
                if not isinstance(sfreq, (float, np.floating)) or not np.isfinite(sfreq) or sfreq <= 0:
                    raise FormatError(f"{path}: {sw}: attribute 'sfreq' must be a positive float, got {sfreq!r}")
                with guard(path, sw):
                    signals[ep][mod] = Signal(
                        _array(ds, "signal", preload, path, sw, stamp),
                        float(sfreq),
                        ch_names,
                        units,
                        _str_attr(ds, "sensor", path, sw),
                    )
        images = {}
        if "images" in g:
            ig = _child(g, "images", path, tw)
            for name in _names(_json_attr(ig, "names", path, f"{tw}, images", list), path, f"{tw}, images"):
                iw = f"{tw}, image {name!r}"
                images[name] = _array(_child(ig, name, path, f"{tw}, images", True), "image", preload, path, iw, stamp)
        with guard(path, tw):
            trials.append(Trial(signals, trial_id=trial_id, object_id=object_id, images=images, meta=meta))
    n_trials = _attr(f, "n_trials", path, "/")
    if not isinstance(n_trials, (int, np.integer)) or isinstance(n_trials, (bool, np.bool_)):
        raise FormatError(f"{path}: /: attribute 'n_trials' must be an integer, got {n_trials!r}")
    if len(trials) != int(n_trials):
        raise FormatError(f"{path}: {len(trials)} trials stored, header says {n_trials}")
    objects = _read_table(f["objects"], path, "objects")
    mg = f["multilabels"]
    tasks = _names(_json_attr(mg, "tasks", path, "multilabels", list), path, "multilabels: tasks")
    multilabels = {
        task: _read_table(_child(mg, task, path, "multilabels"), path, f"multilabels/{task}") for task in tasks
    }
    object_images: dict[str, dict] = {}
    with guard(path, "object_images"):
        keys = sorted(f["object_images"])
    for key in keys:
        g = _child(f["object_images"], key, path, "object_images")
        obj = _str_attr(g, "object_id", path, f"object_images/{key}")
        ow = f"object {obj!r} images (object_images/{key})"
        if obj in object_images:
            raise FormatError(f"{path}: {ow}: a second group for object {obj!r}")
        object_images[obj] = {
            v: _array(_child(g, v, path, ow, True), "image", preload, path, f"{ow}, view {v!r}", stamp)
            for v in _names(_json_attr(g, "views", path, ow, list), path, f"{ow}: views")
        }
    provenance = _json_attr(f, "provenance", path, "/", dict)
    if not all(isinstance(v, str) for v in provenance.values()):
        raise FormatError(f"{path}: /: attribute 'provenance' must map names to strings")
    with guard(path, "TrialSet"):
        return TrialSet(
            trials, objects=objects, multilabels=multilabels, object_images=object_images, provenance=provenance
        )
