"""What every version of the HDF5 format shares: ``FormatError``, lazy arrays, bounded JSON, error mapping."""

from __future__ import annotations

import json
import os
import re
import threading
from collections import OrderedDict
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import h5py
import numpy as np
from h5py import h5d, h5s, h5z

__all__ = [
    "FormatError",
    "FORMAT_NAME",
    "SUFFIXES",
    "H5LazyArray",
    "guard",
    "bounded_json",
    "check_array",
    "check_stored",
]

FORMAT_NAME = "hapticlearn.TrialSet"
SUFFIXES = (".h5", ".hdf5")
MAX_JSON_CHARS = 64 * 2**20  # one metadata column; a corpus of 100,000 trials needs a few MB
_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)


class FormatError(ValueError):
    """A file that is not a valid hapticlearn HDF5 file; the message names the file, the group and the field."""


@contextmanager
def guard(path: str, where: str) -> Iterator[None]:
    """Turn any h5py/numpy/JSON/Unicode failure inside the block into a :class:`FormatError` naming ``where``."""
    try:
        yield
    except FormatError:
        raise
    except Exception as err:  # h5py raises OSError/KeyError/RuntimeError/TypeError… on damage
        detail = str(err).splitlines()[0][:300] if str(err) else ""
        if isinstance(err, OSError) and "filter returned failure" in detail:
            detail += ": the Fletcher32 checksum does not match or a compressed chunk is damaged"
        raise FormatError(f"{path}: {where}: {type(err).__name__}: {detail}") from None


def bounded_json(text: str, max_depth: int, path: str, where: str) -> Any:
    """Parse untrusted JSON refusing more than ``max_depth`` levels of nesting or ``MAX_JSON_CHARS`` characters.

    The depth is counted on the text with string literals blanked, before ``json.loads`` recurses.
    """
    if len(text) > MAX_JSON_CHARS:
        raise FormatError(f"{path}: {where}: {len(text)} characters of JSON, more than the {MAX_JSON_CHARS} allowed")
    bare = _JSON_STRING.sub('""', text)
    if bare:
        codes = np.frombuffer(bare.encode("utf-8", "surrogatepass"), dtype=np.uint8)
        steps = np.isin(codes, (91, 123)).astype(np.int64) - np.isin(codes, (93, 125)).astype(np.int64)
        depth = int(np.cumsum(steps).max(initial=0))
        if depth > max_depth:
            raise FormatError(f"{path}: {where}: JSON nested {depth} deep, at most {max_depth} allowed")
    try:
        return json.loads(text)
    except (ValueError, RecursionError) as err:
        raise FormatError(f"{path}: {where}: not valid JSON ({err})") from None


def check_stored(ds: h5py.Dataset, path: str, where: str, checksummed: bool = True) -> None:
    """Refuse a dataset whose chunks are not all stored in their place with the Fletcher32 check applied.

    HDF5 silently reads fill values (zeros) where a chunk is missing, and skips the Fletcher32 check of a
    chunk whose filter mask says so; every non-empty dataset the schema-2 writer makes is chunked with
    Fletcher32 (the last filter) and has all its chunks, each at its place in the chunk grid, so anything
    else means a damaged chunk index or filter pipeline. (``checksummed=False``: schema-1 datasets.)
    """
    dsid = ds.id
    shape = dsid.shape
    if not all(shape):
        return
    plist = dsid.get_create_plist()
    if plist.get_layout() != h5d.CHUNKED:
        if checksummed:
            raise FormatError(f"{path}: {where}: not chunked, so it has no Fletcher32 checksum (damaged layout)")
        return
    chunks = plist.get_chunk()
    n_filters = plist.get_nfilters()
    filters = [plist.get_filter(i) for i in range(n_filters)]
    codes = [f[0] for f in filters]
    for code, _, values, _ in filters:
        if code == h5z.FILTER_SHUFFLE and tuple(values[:1]) != (ds.dtype.itemsize,):
            raise FormatError(f"{path}: {where}: shuffle filter for {values[:1]}-byte items, the data has "
                              f"{ds.dtype.itemsize} (damaged filter pipeline)")  # fmt: skip
    # only a compression filter may be skipped for a chunk (HDF5 does so when it would not shrink it)
    must_apply = sum(1 << i for i, code in enumerate(codes) if code in (h5z.FILTER_FLETCHER32, h5z.FILTER_SHUFFLE))
    if not (codes and codes[-1] == h5z.FILTER_FLETCHER32) and checksummed:
        raise FormatError(f"{path}: {where}: has no Fletcher32 checksum filter (damaged filter pipeline)")
    grid = [-(-n // c) for n, c in zip(shape, chunks)]
    expected = int(np.prod(grid))
    stored = dsid.get_num_chunks()
    if stored != expected:
        raise FormatError(f"{path}: {where}: {stored} of {expected} chunks stored (damaged chunk index)")
    seen = set()
    for i in range(stored):
        info = dsid.get_chunk_info(i)
        place = tuple(o // c for o, c in zip(info.chunk_offset, chunks))
        aligned = all(o % c == 0 for o, c in zip(info.chunk_offset, chunks))
        if info.filter_mask & must_apply or not aligned or not all(p < g for p, g in zip(place, grid)) or place in seen:
            raise FormatError(
                f"{path}: {where}: chunk {i} at {info.chunk_offset} (filter mask {info.filter_mask}) does not fit "
                f"the dataset's chunk grid or skips its checksum (damaged chunk index)"
            )
        seen.add(place)


def check_not_fill(ds: h5py.Dataset, data: np.ndarray, path: str, where: str) -> None:
    """If ``data`` is all fill value (zeros, empty strings), make sure each chunk is really stored.

    Some damaged chunk indexes list a chunk that HDF5's read path cannot find; it then returns fill values
    without an error. Reading each chunk's raw bytes finds out (done only for all-fill data: cheap).
    """
    if not data.size or ds.chunks is None or not bool((data == np.zeros((), data.dtype)).all()):
        return
    grid = [-(-n // c) for n, c in zip(ds.shape, ds.chunks)]
    for place in np.ndindex(*grid):
        coord = tuple(p * c for p, c in zip(place, ds.chunks))
        try:
            ds.id.read_direct_chunk(coord)
        except Exception as err:
            raise FormatError(
                f"{path}: {where}: chunk at {coord} cannot be read ({err}; damaged chunk index)"
            ) from None


def read_checked(
    ds: h5py.Dataset, shape: tuple, dtype: np.dtype, role: str, path: str, where: str, checksummed: bool
) -> np.ndarray:
    """Read a signal or image dataset that must have ``shape`` and ``dtype``, checking its storage and samples."""
    if not isinstance(ds, h5py.Dataset):
        raise FormatError(f"{path}: {where}: is a {type(ds).__name__}, not a dataset")
    dsid = ds.id
    if dsid.shape != tuple(shape) or dsid.dtype != dtype:
        raise FormatError(f"{path}: {where}: stored {dsid.dtype} {dsid.shape}, the tables say {dtype} {tuple(shape)}")
    if dtype.kind not in "iuf":
        raise FormatError(f"{path}: {where}: dtype {dtype} is not a real number type (int, uint or float)")
    check_stored(ds, path, where, checksummed)
    out = np.empty(shape, dtype=dtype)
    if out.size:
        dsid.read(h5s.ALL, h5s.ALL, out)
        check_not_fill(ds, out, path, where)
    return check_array(out, role, path, where)


def check_array(data: np.ndarray, role: str, path: str, where: str) -> np.ndarray:
    """Check samples read from a file: real numbers only (no bool/complex/text), finite; signals as float64."""
    if data.dtype.kind not in "iuf":
        raise FormatError(f"{path}: {where}: dtype {data.dtype} is not a real number type (int, uint or float)")
    if role == "signal":
        if data.ndim != 2:
            raise FormatError(f"{path}: {where}: signal data must be 2-D, got shape {data.shape}")
        data = data.astype(np.float64, copy=False)
    elif data.ndim not in (2, 3):
        raise FormatError(f"{path}: {where}: an image must be (height, width[, channels]), got shape {data.shape}")
    if data.dtype.kind == "f" and not np.isfinite(data).all():
        raise FormatError(f"{path}: {where} contains NaN or inf samples")
    return data


# -- lazy reading -----------------------------------------------------------------------------
_HANDLES: OrderedDict[str, tuple[h5py.File, tuple | None]] = OrderedDict()
_HANDLES_LOCK = threading.Lock()
_MAX_HANDLES = 8


def handle(path: str, stamp: tuple | None = None) -> h5py.File:
    """An open read-only handle on ``path``, shared by lazy arrays (at most ``_MAX_HANDLES`` kept open).

    A cached handle opened on another version of the file (a different ``stamp``: the path was
    replaced since) is closed and the file opened again, so no read goes to a deleted file.
    """
    with _HANDLES_LOCK:
        f, opened = _HANDLES.get(path, (None, None))
        if f is not None and (not f.id.valid or (stamp is not None and opened != stamp)):
            _HANDLES.pop(path)
            if f.id.valid:
                f.close()
            f = None
        if f is None:
            f = h5py.File(path, "r")
            _HANDLES[path] = (f, stamp)
            while len(_HANDLES) > _MAX_HANDLES:
                old = _HANDLES.popitem(last=False)[1][0]
                if old.id.valid:
                    old.close()
        _HANDLES.move_to_end(path)
        return f


def close_handle(path: str) -> None:
    """Close the shared handle on ``path`` (before the file is replaced)."""
    with _HANDLES_LOCK:
        f = _HANDLES.pop(path, (None, None))[0]
        if f is not None and f.id.valid:
            f.close()


def file_stamp(path: str) -> tuple[int, int, int]:
    """Inode, modification time and size: they change when the file is rewritten or replaced."""
    st = os.stat(path)
    return (st.st_ino, st.st_mtime_ns, st.st_size)


class H5LazyArray:
    """An array in a hapticlearn HDF5 file, read when ``load()`` is called (picklable: path + name).

    ``stamp`` (from the file when it was opened) lets :meth:`load` refuse to read from a file that
    has since been rewritten. ``dtype`` is the stored type; ``role`` is ``"signal"`` (returned as float64)
    or ``"image"``; ``checksummed``: a schema-2 dataset, which must carry its Fletcher32 checksum. Every
    failure at access time (damaged chunk, checksum mismatch, wrong shape or dtype, NaN) is a
    :class:`FormatError` naming the file, the dataset and the trial.
    """

    __slots__ = ("path", "name", "shape", "dtype", "where", "stamp", "role", "checksummed")

    def __init__(
        self,
        path: str,
        name: str,
        shape: tuple[int, ...],
        dtype: np.dtype,
        where: str,
        stamp: tuple[int, int, int] | None = None,
        role: str = "signal",
        checksummed: bool = False,
    ) -> None:
        self.path, self.name, self.shape, self.where = path, name, tuple(int(s) for s in shape), where
        self.dtype = np.dtype(dtype)
        self.stamp, self.role, self.checksummed = stamp, role, checksummed

    def load(self) -> np.ndarray:
        """Read the array, refusing damaged data, NaN/inf samples and a file changed since it was opened."""
        if self.stamp is not None:
            try:
                changed = file_stamp(self.path) != tuple(self.stamp)
            except FileNotFoundError:
                raise FormatError(f"{self.path}: {self.where}: the file was removed after it was opened") from None
            if changed:
                raise FormatError(
                    f"{self.path}: {self.where}: the file changed after it was opened with preload=False; read it again"
                )
        where = f"{self.where} [{self.name}]"
        with guard(self.path, where):
            ds = handle(self.path, self.stamp)[self.name]
            return read_checked(ds, self.shape, self.dtype, self.role, self.path, where, self.checksummed)

    def __repr__(self) -> str:
        return f"<H5LazyArray {self.path}:{self.name} {self.shape}>"
