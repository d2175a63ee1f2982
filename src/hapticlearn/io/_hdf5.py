"""The hapticlearn HDF5 format: ``write_trialset`` and ``read_trialset`` (layout in ``docs/format.md``).

Writes schema version 2; reads versions 1 and 2. Every failure to read a file is a :class:`FormatError`
naming the file, the group and the field, in both preload modes.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from .._trialset import TrialSet
from ._hdf5_atomic import clean_stale_temps, new_temp, publish
from ._hdf5_common import FORMAT_NAME, SUFFIXES, FormatError, H5LazyArray, close_handle, file_stamp, guard
from ._hdf5_v1 import read_v1
from ._hdf5_v2 import read_v2, write_v2

__all__ = [
    "write_trialset",
    "read_trialset",
    "FormatError",
    "H5LazyArray",
    "FORMAT_NAME",
    "SCHEMA_VERSION",
    "READABLE_VERSIONS",
    "COMPRESSIONS",
    "DEFAULT_COMPRESSION",
]

SCHEMA_VERSION = 2
READABLE_VERSIONS = (1, 2)
COMPRESSIONS = ("gzip", "lzf", "none")
DEFAULT_COMPRESSION = "lzf"  # measured in benchmarks/bench_format.py; figures in docs/format.md


def _check_fname(fname: str | Path, overwrite: bool) -> Path:
    path = Path(fname)
    if path.suffix.lower() not in SUFFIXES:
        raise ValueError(f"{path}: a hapticlearn file must end in {' or '.join(SUFFIXES)}")
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    return path


def _check_compression(compression: str | None) -> str | None:
    if compression is None or compression == "none":
        return None
    if compression not in COMPRESSIONS:
        raise ValueError(f"compression must be one of {COMPRESSIONS} or None, got {compression!r}")
    return compression


def write_trialset(
    trials: TrialSet,
    fname: str | Path,
    *,
    overwrite: bool = False,
    compression: str | None = DEFAULT_COMPRESSION,
) -> Path:
    """Write ``trials`` to ``fname`` (schema version 2), atomically and durably.

    The file is written to a temporary file in the target folder, ``fsync``-ed, then published by an
    exclusive hard link (``overwrite=False``: ``FileExistsError`` if the target exists or appears
    meanwhile) or a rename (``overwrite=True``). Temporary files left by earlier killed saves are
    removed. NaN/inf samples are refused, naming the trial, EP and modality. ``compression`` is
    ``"lzf"`` (default), ``"gzip"`` or ``"none"``/``None``; every dataset carries a Fletcher32 checksum.
    """
    path = _check_fname(fname, overwrite)
    filt = _check_compression(compression)
    if not isinstance(trials, TrialSet):
        raise TypeError(f"write_trialset expects a TrialSet, got {type(trials).__name__}")
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_stale_temps(path)
    tmp = new_temp(path)
    try:
        with h5py.File(tmp, "w") as f:
            write_v2(f, trials, filt)
        close_handle(str(path.resolve()))
        publish(tmp, path, overwrite=overwrite)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _schema_version(f: h5py.File, path: str) -> int:
    with guard(path, "/: attributes 'format' and 'schema_version'"):
        attrs = {k: f.attrs[k] for k in ("format", "schema_version") if k in f.attrs}
    fmt = attrs.get("format")
    fmt = fmt.decode("utf-8", "replace") if isinstance(fmt, bytes) else fmt
    if fmt is None:
        raise FormatError(f"{path}: /: missing attribute 'format' (not a hapticlearn file)")
    if fmt != FORMAT_NAME:
        raise FormatError(f"{path}: /: format is {fmt!r}, expected {FORMAT_NAME!r}")
    version = attrs.get("schema_version")
    if version is None:
        raise FormatError(f"{path}: /: missing attribute 'schema_version'")
    if not isinstance(version, (int, np.integer)) or isinstance(version, (bool, np.bool_)):
        raise FormatError(f"{path}: /: attribute 'schema_version' must be an integer, got {version!r}")
    if int(version) not in READABLE_VERSIONS:
        raise FormatError(
            f"{path}: schema version {int(version)} is not supported (this hapticlearn reads {READABLE_VERSIONS})"
        )
    return int(version)


def read_trialset(fname: str | Path, *, preload: bool | None = None) -> TrialSet:
    """Read a hapticlearn HDF5 file (schema version 1 or 2), or a corpus folder of them.

    With ``preload=False`` only the tables are read; signals and images stay on disk as
    :class:`H5LazyArray` and are read (and checked) when accessed. The file is validated against
    the schema: every problem, including damaged chunks and checksum mismatches, raises
    :class:`FormatError` naming the file, the group and the field. ``preload=None`` (default) means
    ``True`` for a file and ``False`` for a folder, which is opened as one lazy TrialSet of shards
    by :func:`~hapticlearn.io.open_corpus` (``docs/corpora.md``).
    """
    path = Path(fname)
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist")
    if path.is_dir():
        from ._corpus import open_corpus

        return open_corpus(path, preload=bool(preload))
    preload = True if preload is None else preload
    spath = str(path.resolve())
    try:
        f = h5py.File(spath, "r")
    except Exception as err:
        raise FormatError(f"{path}: not an HDF5 file ({type(err).__name__}: {err})") from None
    with f:
        stamp = file_stamp(spath) if not preload else None
        version = _schema_version(f, str(path))
        reader = read_v2 if version == 2 else read_v1
        with guard(str(path), "file"):
            return reader(f, spath, preload, stamp)
