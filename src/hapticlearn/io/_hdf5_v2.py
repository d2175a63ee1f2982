"""Schema version 2: metadata in a few column datasets (no per-trial attributes), every dataset Fletcher32-checked.

Layout in ``docs/format.md``. Tables are groups of equal-length 1-D datasets, one per column; text is
stored as fixed-length UTF-8 bytes so the Fletcher32 checksum covers it too.
"""

from __future__ import annotations

import json
from typing import Any

import h5py
import numpy as np
import pandas as pd

from .._trial import Signal, Trial, _materialise
from .._trialset import TrialSet
from .._version import __version__
from ._hdf5_common import (
    FORMAT_NAME,
    FormatError,
    H5LazyArray,
    bounded_json,
    check_not_fill,
    check_stored,
    guard,
    read_checked,
)

__all__ = ["write_v2", "read_v2", "escape_column"]

CHUNK_BYTES = 8 * 2**20  # arrays up to this size are one chunk (one checksum, one read)


def escape_column(name: str) -> str:
    """A label column's dataset name: the column name itself, with ``%``, ``/`` and NUL percent-escaped."""
    if name in ("", ".", ".."):
        return "%" + name.replace(".", "%2E")
    return name.replace("%", "%25").replace("/", "%2F").replace("\x00", "%00")


# -- writing ----------------------------------------------------------------------------------
def _text(values: list[str]) -> np.ndarray:
    encoded = [v.encode("utf-8") for v in values]
    return np.array(encoded, dtype=f"S{max([len(e) for e in encoded] + [1])}")


def _put(group: h5py.Group, name: str, data: np.ndarray, compression: str | None = None) -> h5py.Dataset:
    """Write one dataset, chunked with a Fletcher32 checksum (and ``compression``) unless it is empty."""
    data = np.asarray(data)
    if data.size == 0:
        return group.create_dataset(name, data=data)
    chunks = data.shape if data.nbytes <= CHUNK_BYTES else True
    opts: dict[str, Any] = {}
    if compression is not None:
        opts = {"compression": compression, "shuffle": data.dtype.itemsize > 1}
    return group.create_dataset(name, data=data, chunks=chunks, fletcher32=True, **opts)


def _write_table(group: h5py.Group, table: pd.DataFrame, where: str) -> None:
    columns = [str(c) for c in table.columns]
    if len(set(columns)) != len(columns):
        raise ValueError(f"{where}: duplicate column names {columns}")
    _put(group, "object_id", _text([str(i) for i in table.index]))
    _put(group, "column_names", _text(columns))
    cg = group.create_group("columns")
    for col, (_, values) in zip(columns, table.items()):
        name = escape_column(col)
        if pd.api.types.is_bool_dtype(values) or pd.api.types.is_numeric_dtype(values):
            array = values.to_numpy()
            if array.dtype.kind not in "biuf":
                raise ValueError(f"{where}: column {col!r} has dtype {array.dtype}; store it as numbers or text")
            _put(cg, name, array)
        else:
            missing = values.isna().to_numpy()
            cells = ["" if m else str(v) for v, m in zip(values, missing)]
            encoding = "json" if any("\x00" in c for c in cells) else "utf-8"
            if encoding == "json":  # HDF5 strings end at a NUL; JSON escapes it
                cells = ["" if m else json.dumps(c) for c, m in zip(cells, missing)]
            ds = _put(cg, name, _text(cells))
            ds.attrs["missing"] = missing
            ds.attrs["encoding"] = encoding


def _finite(data: np.ndarray, where: str) -> None:
    if data.dtype.kind == "f" and not np.isfinite(data).all():
        bad = np.argwhere(~np.isfinite(data))[0]
        raise ValueError(f"{where} contains NaN or inf samples (first at index {tuple(int(b) for b in bad)})")


def _image(img: Any, where: str) -> np.ndarray:
    data = np.asarray(_materialise(img))
    if data.dtype.kind not in "iuf":
        raise ValueError(f"{where}: images must be real numbers (int, uint or float), got dtype {data.dtype}")
    _finite(data, where)
    return data


def write_v2(f: h5py.File, trials: TrialSet, compression: str | None) -> None:
    """Write ``trials`` into the open, empty file ``f`` in the schema-2 layout."""
    arrays = f.create_group("arrays")
    sig_rows: dict[str, list] = {k: [] for k in ("trial", "ep", "modality", "sfreq", "sensor", "channels", "n_samples")}
    channel_sets: dict[tuple, int] = {}
    img_rows: dict[str, list] = {"trial": [], "name": [], "shape": [], "dtype": []}
    for i, trial in enumerate(trials):
        for ep, mods in trial.signals.items():
            for mod, sig in mods.items():
                where = f"trial {trial.trial_id!r}, EP {ep!r}, modality {mod!r}"
                data = np.asarray(sig.data, dtype=np.float64)
                _finite(data, where)
                _put(arrays, f"s{len(sig_rows['trial']):07d}", data, compression)
                key = (sig.ch_names, sig.units)
                sig_rows["channels"].append(channel_sets.setdefault(key, len(channel_sets)))
                for k, v in zip(
                    ("trial", "ep", "modality", "sfreq", "sensor", "n_samples"),
                    (i, ep, mod, sig.sfreq, sig.sensor, data.shape[1]),
                ):
                    sig_rows[k].append(v)
        for name in trial.images:
            data = _image(trial.images[name], f"trial {trial.trial_id!r}, image {name!r}")
            _put(arrays, f"i{len(img_rows['trial']):07d}", data, compression)
            img_rows["trial"].append(i)
            img_rows["name"].append(name)
            img_rows["shape"].append(json.dumps(list(data.shape)))
            img_rows["dtype"].append(data.dtype.str)
    obj_rows: dict[str, list] = {"object_id": [], "view": [], "shape": [], "dtype": []}
    for obj, views in trials.object_images.items():
        for view, img in views.items():
            data = _image(img, f"object {obj!r}, image {view!r}")
            _put(arrays, f"o{len(obj_rows['object_id']):07d}", data, compression)
            for k, v in zip(obj_rows, (obj, view, json.dumps(list(data.shape)), data.dtype.str)):
                obj_rows[k].append(v)

    f.attrs["format"] = FORMAT_NAME
    f.attrs["schema_version"] = 2
    f.attrs["hapticlearn_version"] = __version__
    _put(f, "provenance", _text([json.dumps(trials.provenance)]))
    tg = f.create_group("trials")
    _put(tg, "trial_id", _text([t.trial_id for t in trials]))
    _put(tg, "object_id", _text([t.object_id for t in trials]))
    _put(tg, "meta", _text([json.dumps(t.meta) for t in trials]))
    sg = f.create_group("signals")
    _put(sg, "trial", np.array(sig_rows["trial"], dtype=np.int64))
    _put(sg, "ep", _text(sig_rows["ep"]))
    _put(sg, "modality", _text(sig_rows["modality"]))
    _put(sg, "sfreq", np.array(sig_rows["sfreq"], dtype=np.float64))
    _put(sg, "sensor", _text(sig_rows["sensor"]))
    _put(sg, "channels", np.array(sig_rows["channels"], dtype=np.int64))
    _put(sg, "n_samples", np.array(sig_rows["n_samples"], dtype=np.int64))
    cg = f.create_group("channel_sets")
    _put(cg, "ch_names", _text([json.dumps(list(k[0])) for k in channel_sets]))
    _put(cg, "units", _text([json.dumps(list(k[1])) for k in channel_sets]))
    ig = f.create_group("images")
    _put(ig, "trial", np.array(img_rows["trial"], dtype=np.int64))
    for k in ("name", "shape", "dtype"):
        _put(ig, k, _text(img_rows[k]))
    og = f.create_group("object_images")
    for k in obj_rows:
        _put(og, k, _text(obj_rows[k]))
    _write_table(f.create_group("objects"), trials.objects, "objects table")
    _put(f, "multilabel_tasks", _text(list(trials.multilabels)))
    mg = f.create_group("multilabels")
    for task, table in trials.multilabels.items():
        _write_table(mg.create_group(task), table, f"multilabel task {task!r}")


# -- reading ----------------------------------------------------------------------------------
class _Reader:
    """Reads and checks one schema-2 file; every problem is a FormatError naming the file, group and field."""

    def __init__(self, f: h5py.File, path: str, preload: bool, stamp: Any) -> None:
        self.f, self.path, self.preload, self.stamp = f, path, preload, stamp

    def fail(self, where: str, problem: str) -> FormatError:
        return FormatError(f"{self.path}: {where}: {problem}")

    def node(self, name: str, kind: type) -> Any:
        with guard(self.path, name):
            try:
                node = self.f[name]
            except KeyError:  # absent, or a link to nowhere
                raise self.fail(name, f"missing {'group' if kind is h5py.Group else 'dataset'}") from None
        if not isinstance(node, kind):
            raise self.fail(name, f"is a {type(node).__name__}, expected a {kind.__name__}")
        return node

    def column(self, name: str, kinds: str, n: int | None = None) -> np.ndarray:
        """A 1-D column dataset of dtype kind in ``kinds`` (and length ``n``), read and checksum-verified."""
        ds = self.node(name, h5py.Dataset)
        with guard(self.path, name):
            check_stored(ds, self.path, name)
            values = ds[()]
            if isinstance(values, np.ndarray):
                check_not_fill(ds, values, self.path, name)
        if not isinstance(values, np.ndarray) or values.ndim != 1:
            raise self.fail(name, f"must be a 1-D column, got shape {np.shape(values)}")
        if values.dtype.kind not in kinds:
            raise self.fail(name, f"dtype {values.dtype} is not allowed here")
        if n is not None and len(values) != n:
            raise self.fail(name, f"{len(values)} rows, expected {n}")
        return values

    def text(self, name: str, n: int | None = None) -> list[str]:
        values = self.column(name, "S", n)
        with guard(self.path, f"{name} (UTF-8 text)"):
            return [v.decode("utf-8") for v in values.tolist()]

    def ids(self, name: str, n: int | None = None, unique: bool = False) -> list[str]:
        values = self.text(name, n)
        for i, v in enumerate(values):
            if not v:
                raise self.fail(name, f"row {i} is empty")
        if unique and len(set(values)) != len(values):
            dup = sorted({v for v in values if values.count(v) > 1})[:10]
            raise self.fail(name, f"duplicate values {dup}")
        return values

    def json_rows(self, name: str, depth: int, kind: type, n: int | None = None) -> list:
        rows = self.text(name, n)
        parsed = bounded_json("[" + ",".join(rows) + "]", depth + 1, self.path, name) if rows else []
        if len(parsed) != len(rows) or not all(isinstance(r, kind) for r in parsed):
            raise self.fail(name, f"every row must be one JSON {kind.__name__}")
        return parsed

    def index(self, name: str, n: int, size: int) -> np.ndarray:
        values = self.column(name, "iu", n).astype(np.int64)
        if len(values) and (values.min() < 0 or values.max() >= size):
            raise self.fail(name, f"row numbers must lie in [0, {size})")
        return values

    def shapes(self, group: str, n: int) -> tuple[list[tuple[int, ...]], list[np.dtype]]:
        shapes = []
        for i, s in enumerate(self.json_rows(f"{group}/shape", 1, list, n)):
            if not all(isinstance(d, int) and not isinstance(d, bool) and d >= 0 for d in s) or len(s) not in (2, 3):
                raise self.fail(f"{group}/shape", f"row {i}: {s!r} is not an image shape")
            shapes.append(tuple(s))
        dtypes = []
        for i, d in enumerate(self.text(f"{group}/dtype", n)):
            try:
                dtype = np.dtype(d) if len(d) <= 8 else None
            except TypeError:
                dtype = None
            if dtype is None or dtype.kind not in "iuf":
                raise self.fail(f"{group}/dtype", f"row {i}: {d!r} is not an int, uint or float dtype")
            dtypes.append(dtype)
        return shapes, dtypes

    def array(self, name: str, role: str, shape: tuple[int, ...], dtype: np.dtype, where: str) -> Any:
        full = f"arrays/{name}"
        if not self.preload:  # not opened now (that would cost most of a read): checked when loaded
            return H5LazyArray(self.path, f"/{full}", shape, dtype, where, self.stamp, role, checksummed=True)
        label = f"{where} [{full}]"
        with guard(self.path, label):
            try:
                ds = self.arrays[name]
            except KeyError:
                raise self.fail(label, "missing dataset") from None
            return read_checked(ds, shape, dtype, role, self.path, label, checksummed=True)

    def table(self, group: str) -> pd.DataFrame:
        self.node(group, h5py.Group)
        index = self.ids(f"{group}/object_id", unique=True)
        columns = self.text(f"{group}/column_names")
        if len(set(columns)) != len(columns):
            raise self.fail(f"{group}/column_names", f"a column is listed twice: {columns}")
        cg = self.node(f"{group}/columns", h5py.Group)
        with guard(self.path, f"{group}/columns"):
            n_stored = len(cg)
        if n_stored != len(columns):
            raise self.fail(f"{group}/columns", f"{n_stored} datasets for {len(columns)} column names")
        data = {}
        for col in columns:
            name = f"{group}/columns/{escape_column(col)}"
            values = self.column(name, "biufS", len(index))
            if values.dtype.kind != "S":
                data[col] = values
                continue
            with guard(self.path, f"{name}: attributes"):
                missing = np.asarray(self.f[name].attrs["missing"])
                encoding = self.f[name].attrs["encoding"]
                encoding = encoding.decode("utf-8") if isinstance(encoding, bytes) else encoding
            if missing.dtype != bool or missing.shape != values.shape:
                raise self.fail(name, f"attribute 'missing' must be {len(index)} bools")
            if encoding not in ("utf-8", "json"):
                raise self.fail(name, f"attribute 'encoding' is {encoding!r}, expected 'utf-8' or 'json'")
            with guard(self.path, f"{name} (UTF-8 text)"):
                cells = [v.decode("utf-8") for v in values.tolist()]
            if encoding == "json":
                cells = ["" if m else bounded_json(c, 0, self.path, name) for c, m in zip(cells, missing)]
                if not all(isinstance(c, str) for c in cells):
                    raise self.fail(name, "every cell must be a JSON string")
            data[col] = np.array([None if m else c for c, m in zip(cells, missing)], dtype=object)
        return pd.DataFrame(data, index=pd.Index(index, name="object_id"), columns=columns)

    def read(self) -> TrialSet:
        path = self.path
        provenance = self.json_rows("provenance", 1, dict, 1)[0]
        if not all(isinstance(v, str) for v in provenance.values()):
            raise self.fail("provenance", "must map names to strings")
        trial_ids = self.ids("trials/trial_id", unique=True)
        n_trials = len(trial_ids)
        object_ids = self.ids("trials/object_id", n_trials)
        metas = self.json_rows("trials/meta", 1, dict, n_trials)

        n_sig = len(self.column("signals/trial", "iu"))
        sig_trial = self.index("signals/trial", n_sig, n_trials)
        if np.any(np.diff(sig_trial) < 0):
            raise self.fail("signals/trial", "rows must be in trial order")
        eps = self.ids("signals/ep", n_sig)
        mods = self.ids("signals/modality", n_sig)
        sfreqs = self.column("signals/sfreq", "f", n_sig)
        sensors = self.text("signals/sensor", n_sig)
        n_samples = self.column("signals/n_samples", "iu", n_sig).astype(np.int64)
        if np.any(n_samples < 0):
            raise self.fail("signals/n_samples", "negative sample count")
        ch_sets = self.json_rows("channel_sets/ch_names", 1, list)
        units = self.json_rows("channel_sets/units", 1, list, len(ch_sets))
        for j, (names, us) in enumerate(zip(ch_sets, units)):
            if not all(isinstance(c, str) for c in names) or len(set(names)) != len(names):
                raise self.fail("channel_sets/ch_names", f"row {j}: channel names must be unique strings: {names!r}")
            if not all(isinstance(u, str) for u in us) or len(us) != len(names):
                raise self.fail("channel_sets/units", f"row {j}: {len(names)} channels need as many unit strings")
        channels = self.index("signals/channels", n_sig, len(ch_sets))

        n_img = len(self.column("images/trial", "iu"))
        img_trial = self.index("images/trial", n_img, n_trials)
        img_names = self.ids("images/name", n_img)
        img_shapes, img_dtypes = self.shapes("images", n_img)
        n_oimg = len(self.column("object_images/object_id", "S"))
        oimg_objects = self.ids("object_images/object_id", n_oimg)
        oimg_views = self.ids("object_images/view", n_oimg)
        oimg_shapes, oimg_dtypes = self.shapes("object_images", n_oimg)
        arrays = self.arrays = self.node("arrays", h5py.Group)
        with guard(path, "arrays"):
            n_arrays = len(arrays)
        if n_arrays != n_sig + n_img + n_oimg:
            raise self.fail("arrays", f"{n_arrays} datasets, the tables list {n_sig + n_img + n_oimg}")

        signals: list[dict[str, dict[str, Signal]]] = [{} for _ in range(n_trials)]
        for s in range(n_sig):
            t = int(sig_trial[s])
            where = f"trial {trial_ids[t]!r}, EP {eps[s]!r}, modality {mods[s]!r}"
            per_ep = signals[t].setdefault(eps[s], {})
            if mods[s] in per_ep:
                raise self.fail(f"signals (row {s})", f"{where} is listed twice")
            names = ch_sets[channels[s]]
            data = self.array(f"s{s:07d}", "signal", (len(names), int(n_samples[s])), np.dtype(np.float64), where)
            with guard(path, f"signals (row {s}), {where}"):
                per_ep[mods[s]] = Signal(data, float(sfreqs[s]), names, units[channels[s]], sensors[s])
        images: list[dict[str, Any]] = [{} for _ in range(n_trials)]
        for k in range(n_img):
            t = int(img_trial[k])
            where = f"trial {trial_ids[t]!r}, image {img_names[k]!r}"
            if img_names[k] in images[t]:
                raise self.fail(f"images (row {k})", f"{where} is listed twice")
            images[t][img_names[k]] = self.array(f"i{k:07d}", "image", img_shapes[k], img_dtypes[k], where)
        trials = []
        for t in range(n_trials):
            with guard(path, f"trials (row {t}), trial {trial_ids[t]!r}"):
                trials.append(
                    Trial(signals[t], trial_id=trial_ids[t], object_id=object_ids[t], images=images[t], meta=metas[t])
                )
        object_images: dict[str, dict[str, Any]] = {}
        for k in range(n_oimg):
            where = f"object {oimg_objects[k]!r}, image {oimg_views[k]!r}"
            views = object_images.setdefault(oimg_objects[k], {})
            if oimg_views[k] in views:
                raise self.fail(f"object_images (row {k})", f"{where} is listed twice")
            views[oimg_views[k]] = self.array(f"o{k:07d}", "image", oimg_shapes[k], oimg_dtypes[k], where)
        objects = self.table("objects")
        present = set(object_ids)
        if set(objects.index) != present:
            extra, lost = sorted(set(objects.index) - present)[:5], sorted(present - set(objects.index))[:5]
            raise self.fail("objects/object_id", f"one row per explored object expected (extra {extra}, lost {lost})")
        tasks = self.ids("multilabel_tasks", unique=True)
        mg = self.node("multilabels", h5py.Group)
        with guard(path, "multilabels"):
            n_tables = len(mg)
        if n_tables != len(tasks):
            raise self.fail("multilabels", f"{n_tables} tables for {len(tasks)} tasks")
        multilabels = {task: self.table(f"multilabels/{task}") for task in tasks}
        with guard(path, "TrialSet"):
            return TrialSet(
                trials, objects=objects, multilabels=multilabels, object_images=object_images, provenance=provenance
            )


def read_v2(f: h5py.File, path: str, preload: bool, stamp: Any) -> TrialSet:
    """Read an open schema-2 file, checking it against the schema (every failure is a :class:`FormatError`)."""
    return _Reader(f, path, preload, stamp).read()
