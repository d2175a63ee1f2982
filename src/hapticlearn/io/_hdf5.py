"""The hapticlearn HDF5 format: ``write_trialset`` and ``read_trialset`` (layout in ``docs/format.md``)."""

from __future__ import annotations

import json
import os
import tempfile
import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pandas as pd

from .._trial import Signal, Trial, _materialise
from .._trialset import TrialSet
from .._version import __version__
from ..utils._records import publish_atomically

__all__ = ["write_trialset", "read_trialset", "FormatError", "FORMAT_NAME", "SCHEMA_VERSION"]

FORMAT_NAME = "hapticlearn.TrialSet"
SCHEMA_VERSION = 1
SUFFIXES = (".h5", ".hdf5")


class FormatError(ValueError):
    """A file that is not a valid hapticlearn HDF5 file; the message names the file, trial and field."""


# -- lazy reading -----------------------------------------------------------------------------
_HANDLES: OrderedDict[str, h5py.File] = OrderedDict()
_HANDLES_LOCK = threading.Lock()
_MAX_HANDLES = 8


def _handle(path: str) -> h5py.File:
    with _HANDLES_LOCK:
        f = _HANDLES.get(path)
        if f is None or not f.id.valid:
            f = h5py.File(path, "r")
            _HANDLES[path] = f
            while len(_HANDLES) > _MAX_HANDLES:
                _HANDLES.popitem(last=False)[1].close()
        _HANDLES.move_to_end(path)
        return f


def _close_handle(path: str) -> None:
    with _HANDLES_LOCK:
        f = _HANDLES.pop(path, None)
        if f is not None:
            f.close()


def _file_stamp(path: str) -> tuple[int, int, int]:
    """Inode, modification time and size: they change when the file is rewritten or replaced."""
    st = os.stat(path)
    return (st.st_ino, st.st_mtime_ns, st.st_size)


class H5LazyArray:
    """An array in a hapticlearn HDF5 file, read when ``load()`` is called (picklable: path + name).

    ``stamp`` (from the file when it was opened) lets :meth:`load` refuse to read from a file that
    has since been rewritten, instead of silently returning another trial's samples.
    """

    __slots__ = ("path", "name", "shape", "dtype", "where", "stamp")

    def __init__(
        self,
        path: str,
        name: str,
        shape: tuple[int, ...],
        dtype: np.dtype,
        where: str,
        stamp: tuple[int, int, int] | None = None,
    ) -> None:
        self.path, self.name, self.shape, self.dtype, self.where = path, name, tuple(shape), dtype, where
        self.stamp = stamp

    def load(self) -> np.ndarray:
        """Read the array from the file, refusing NaN/inf samples and a file changed since it was opened."""
        if self.stamp is not None:
            try:
                changed = _file_stamp(self.path) != tuple(self.stamp)
            except FileNotFoundError:
                raise FormatError(f"{self.path}: {self.where}: the file was removed after it was opened") from None
            if changed:
                raise FormatError(
                    f"{self.path}: {self.where}: the file changed after it was opened with preload=False; read it again"
                )
        data = _handle(self.path)[self.name][()]
        if data.dtype.kind == "f" and not np.isfinite(data).all():
            raise FormatError(f"{self.path}: {self.where} contains NaN or inf samples")
        return data

    def __repr__(self) -> str:
        return f"<H5LazyArray {self.path}:{self.name} {self.shape}>"


# -- writing ----------------------------------------------------------------------------------
def _check_fname(fname: str | Path, overwrite: bool) -> Path:
    path = Path(fname)
    if path.suffix.lower() not in SUFFIXES:
        raise ValueError(f"{path}: a hapticlearn file must end in {' or '.join(SUFFIXES)}")
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    return path


def _write_table(group: h5py.Group, table: pd.DataFrame) -> None:
    group.attrs["columns"] = json.dumps([str(c) for c in table.columns])
    index = [str(i) for i in table.index]
    group.create_dataset("index", data=np.array(index, dtype=object), dtype=h5py.string_dtype())
    for i, col in enumerate(table.columns):
        values = table[col]
        name = f"c{i:04d}"
        if pd.api.types.is_bool_dtype(values) or pd.api.types.is_numeric_dtype(values):
            ds = group.create_dataset(name, data=values.to_numpy())
            ds.attrs["kind"] = "numeric"
        else:
            missing = values.isna().to_numpy()
            # JSON-encoded so that any text (embedded NULs included) survives HDF5's C strings
            text = np.array(["" if m else json.dumps(str(v)) for v, m in zip(values, missing)], dtype=object)
            ds = group.create_dataset(name, data=text, dtype=h5py.string_dtype())
            ds.attrs["kind"] = "string"
            ds.attrs["missing"] = missing


def _read_table(group: h5py.Group, where: str) -> pd.DataFrame:
    try:
        columns = json.loads(group.attrs["columns"])
        index = [s.decode() for s in group["index"][()]]
        data = {}
        for i, col in enumerate(columns):
            ds = group[f"c{i:04d}"]
            if ds.attrs["kind"] == "numeric":
                data[col] = ds[()]
            else:
                missing = ds.attrs["missing"]
                data[col] = pd.Series(
                    [None if m else json.loads(s.decode()) for s, m in zip(ds[()], missing)], dtype=object
                )
    except KeyError as err:
        raise FormatError(f"{where}: missing field {err}") from None
    frame = pd.DataFrame(
        {c: np.asarray(v) if not isinstance(v, pd.Series) else v.to_numpy() for c, v in data.items()},
        index=pd.Index(index, name="object_id"),
        columns=columns,
    )
    return frame


def _check_finite(data: np.ndarray, where: str) -> None:
    if data.dtype.kind in "fc" and not np.isfinite(data).all():
        bad = np.argwhere(~np.isfinite(data))[0]
        raise ValueError(f"{where} contains NaN or inf samples (first at index {tuple(int(b) for b in bad)})")


def write_trialset(
    trials: TrialSet, fname: str | Path, *, overwrite: bool = False, compression: str | None = None
) -> Path:
    """Write ``trials`` to ``fname`` atomically (a temporary file, then a rename).

    Refuses an existing file unless ``overwrite=True``, and refuses NaN/inf samples, naming the
    trial, EP and modality. ``compression`` is passed to h5py (``"gzip"``, ``"lzf"``).
    """
    path = _check_fname(fname, overwrite)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT_NAME
            f.attrs["schema_version"] = SCHEMA_VERSION
            f.attrs["hapticlearn_version"] = __version__
            f.attrs["provenance"] = json.dumps(trials.provenance)
            f.attrs["n_trials"] = len(trials)
            group = f.create_group("trials")
            for i, trial in enumerate(trials):
                g = group.create_group(f"t{i:07d}")
                g.attrs["trial_id"] = trial.trial_id
                g.attrs["object_id"] = trial.object_id
                g.attrs["meta"] = json.dumps(trial.meta)
                g.attrs["eps"] = json.dumps(trial.eps)
                sg = g.create_group("signals")
                for ep, mods in trial.signals.items():
                    eg = sg.create_group(ep)
                    eg.attrs["modalities"] = json.dumps(list(mods))
                    for mod, sig in mods.items():
                        where = f"trial {trial.trial_id!r}, EP {ep!r}, modality {mod!r}"
                        data = sig.data
                        _check_finite(data, where)
                        ds = eg.create_dataset(mod, data=data, compression=compression)
                        ds.attrs["sfreq"] = sig.sfreq
                        ds.attrs["ch_names"] = json.dumps(list(sig.ch_names))
                        ds.attrs["units"] = json.dumps(list(sig.units))
                        ds.attrs["sensor"] = sig.sensor
                ig = g.create_group("images")
                ig.attrs["names"] = json.dumps(list(trial.images))
                for name in trial.images:
                    img = trial.image(name)
                    _check_finite(img, f"trial {trial.trial_id!r}, image {name!r}")
                    ig.create_dataset(name, data=img, compression=compression)
            _write_table(f.create_group("objects"), trials.objects)
            mg = f.create_group("multilabels")
            mg.attrs["tasks"] = json.dumps(list(trials.multilabels))
            for task, table in trials.multilabels.items():
                _write_table(mg.create_group(task), table)
            og = f.create_group("object_images")
            for j, (obj, views) in enumerate(trials.object_images.items()):
                g = og.create_group(f"o{j:07d}")
                g.attrs["object_id"] = obj
                g.attrs["views"] = json.dumps(list(views))
                for view, img in views.items():
                    data = _materialise(img)
                    _check_finite(data, f"object {obj!r}, image {view!r}")
                    g.create_dataset(view, data=data, compression=compression)
        _close_handle(str(path.resolve()))
        publish_atomically(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


# -- reading ----------------------------------------------------------------------------------
def _attr(node: h5py.HLObject, key: str, where: str) -> Any:
    if key not in node.attrs:
        raise FormatError(f"{where}: missing attribute {key!r}")
    value = node.attrs[key]
    return value.decode() if isinstance(value, bytes) else value


def _json_attr(node: h5py.HLObject, key: str, where: str) -> Any:
    """A JSON-encoded attribute, decoded; bad JSON is a :class:`FormatError` naming the field."""
    try:
        return json.loads(_attr(node, key, where))
    except (TypeError, ValueError) as err:
        raise FormatError(f"{where}: attribute {key!r} is not valid JSON ({err})") from None


def _child(group: h5py.Group, name: str, where: str) -> Any:
    """``group[name]``, or a :class:`FormatError` naming the missing field."""
    if name not in group:
        raise FormatError(f"{where}: missing {name!r}")
    return group[name]


def _array(
    ds: h5py.Dataset, preload: bool, path: str, where: str, stamp: tuple[int, int, int] | None = None
) -> np.ndarray | H5LazyArray:
    if not preload:
        return H5LazyArray(path, ds.name, ds.shape, ds.dtype, where, stamp)
    data = ds[()]
    if data.dtype.kind == "f" and not np.isfinite(data).all():
        raise FormatError(f"{path}: {where} contains NaN or inf samples")
    return data


def read_trialset(fname: str | Path, *, preload: bool = True) -> TrialSet:
    """Read a hapticlearn HDF5 file.

    With ``preload=False`` signals and images stay on disk and are read when accessed, so a file
    of several GB need not fit in memory. Every structural problem raises :class:`FormatError`
    naming the file, trial and field.
    """
    path = Path(fname)
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist")
    spath = str(path.resolve())
    try:
        f = h5py.File(spath, "r")
    except OSError as err:
        raise FormatError(f"{path}: not an HDF5 file ({err})") from None
    with f:
        where = str(path)
        stamp = _file_stamp(spath) if not preload else None
        if _attr(f, "format", where) != FORMAT_NAME:
            raise FormatError(f"{path}: format is {f.attrs['format']!r}, expected {FORMAT_NAME!r}")
        version = int(_attr(f, "schema_version", where))
        if version != SCHEMA_VERSION:
            raise FormatError(
                f"{path}: schema version {version} is not supported (this hapticlearn reads {SCHEMA_VERSION})"
            )
        for group in ("trials", "objects", "multilabels", "object_images"):
            if group not in f:
                raise FormatError(f"{path}: missing group {group!r}")
        trials = []
        for key in sorted(f["trials"]):
            g = f["trials"][key]
            tw = f"{path}: trials/{key}"
            trial_id = _attr(g, "trial_id", tw)
            tw = f"{path}: trial {trial_id!r}"
            object_id = _attr(g, "object_id", tw)
            meta = _json_attr(g, "meta", tw)
            signals: dict[str, dict[str, Signal]] = {}
            sg = _child(g, "signals", tw)
            for ep in _json_attr(g, "eps", tw):
                if ep not in sg:
                    raise FormatError(f"{tw}: EP {ep!r} listed but missing")
                eg = sg[ep]
                signals[ep] = {}
                for mod in _json_attr(eg, "modalities", f"{tw}, EP {ep!r}"):
                    sw = f"{tw}, EP {ep!r}, modality {mod!r}"
                    if mod not in eg:
                        raise FormatError(f"{sw}: listed but missing")
                    ds = eg[mod]
                    ch_names = _json_attr(ds, "ch_names", sw)
                    units = _json_attr(ds, "units", sw)
                    if ds.ndim != 2 or ds.shape[0] != len(ch_names) or len(units) != len(ch_names):
                        raise FormatError(
                            f"{sw}: data shape {ds.shape} does not match {len(ch_names)} channel names "
                            f"and {len(units)} units"
                        )
                    signals[ep][mod] = Signal(
                        _array(ds, preload, spath, sw.split(": ", 1)[1], stamp),
                        float(_attr(ds, "sfreq", sw)),
                        ch_names,
                        units,
                        _attr(ds, "sensor", sw),
                    )
            images = {}
            if "images" in g:
                for name in _json_attr(g["images"], "names", tw):
                    iw = f"trial {trial_id!r}, image {name!r}"
                    images[name] = _array(_child(g["images"], name, f"{tw}, images"), preload, spath, iw, stamp)
            try:
                trials.append(Trial(signals, trial_id=trial_id, object_id=object_id, images=images, meta=meta))
            except (ValueError, TypeError) as err:
                raise FormatError(f"{tw}: {err}") from None
        if len(trials) != int(_attr(f, "n_trials", where)):
            raise FormatError(f"{path}: {len(trials)} trials stored, header says {f.attrs['n_trials']}")
        objects = _read_table(f["objects"], f"{path}: objects")
        multilabels = {
            task: _read_table(_child(f["multilabels"], task, f"{path}: multilabels"), f"{path}: multilabels/{task}")
            for task in _json_attr(f["multilabels"], "tasks", f"{path}: multilabels")
        }
        object_images: dict[str, dict] = {}
        for key in sorted(f["object_images"]):
            g = f["object_images"][key]
            obj = _attr(g, "object_id", f"{path}: object_images/{key}")
            ow = f"{path}: object {obj!r} images"
            object_images[obj] = {
                v: _array(_child(g, v, ow), preload, spath, f"object {obj!r}, image {v!r}", stamp)
                for v in _json_attr(g, "views", ow)
            }
        provenance = _json_attr(f, "provenance", where)
    try:
        return TrialSet(
            trials, objects=objects, multilabels=multilabels, object_images=object_images, provenance=provenance
        )
    except (ValueError, TypeError) as err:
        raise FormatError(f"{path}: {err}") from None
