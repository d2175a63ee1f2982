"""Import NumPy ``.npz`` archives described by a metadata CSV (one row per trial, or per EP of a trial)."""

from __future__ import annotations

import os
import re
import zipfile
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from .._trialset import TrialSet
from ..utils import progress
from ._import_assemble import Piece, import_trials
from ._import_errors import Collector, ImportReport, ImportValidationError
from ._import_files import inside
from ._import_labels import labels_of
from ._import_mapping import ModalitySpec, check_columns, positive, str_list
from ._import_sensors import fill_from_sensor, sensor_stream
from ._import_signals import signals_from_columns
from ._import_spec import ImportSpec, fill_column_defaults, resolve_spec
from ._import_text import read_csv_text
from ._import_values import meta_value

__all__ = ["import_npz"]

#: The ImportSpec fields import_npz reads, besides those every importer reads.
NPZ_OPTIONS = (
    "modalities",
    "file_column",
    "index_column",
    "trial_column",
    "object_column",
    "ep_column",
    "ep",
    "meta_columns",
    "time_unit",
    "sfreq",
)


_INDEX = re.compile(r" *[+-]?[0-9]{1,18} *")


@dataclass
class _ArraySpec:
    """One modality of the archives: its array ``key``, stored ``(n_samples, n_channels)`` if ``samples_first``."""

    modality: ModalitySpec
    key: str
    samples_first: bool


def _parse_npz_modalities(raw: Any, where: str, default_sfreq: Any) -> list[_ArraySpec]:
    """Parse ``{modality: key}`` or ``{modality: {key, ch_names, units, sensor, sfreq, time, samples_first}}``."""
    if not isinstance(raw, Mapping) or not raw:
        raise ImportValidationError(where, None, "modalities", "give at least one modality: {name: array key}")
    allowed = {"key", "ch_names", "units", "sensor", "stream", "sfreq", "time", "samples_first"}
    out = []
    keys: dict[str, str] = {}
    for name, body in raw.items():
        where_key = f"modalities.{name}"
        if not isinstance(name, str) or not name or "/" in name:
            raise ImportValidationError(where, None, where_key, "modality names must be non-empty and contain no '/'")
        if body is None:
            body = {}
        elif isinstance(body, str):
            body = {"key": body}
        if not isinstance(body, Mapping):
            raise ImportValidationError(where, None, where_key, f"expected an array key or a table, got {body!r}")
        unknown = sorted(set(map(str, body)) - allowed)
        if unknown:
            raise ImportValidationError(
                where, None, f"{where_key}.{unknown[0]}", f"unknown key; allowed: {sorted(allowed)}"
            )
        for what, value in (("key", body.get("key", name)), ("time", body.get("time"))):
            if value is not None and (not isinstance(value, (str, int)) or isinstance(value, bool) or value == ""):
                raise ImportValidationError(
                    where, None, f"{where_key}.{what}", f"expected an array name, got {value!r}"
                )
        if not isinstance(body.get("samples_first", False), bool):
            raise ImportValidationError(
                where, None, f"{where_key}.samples_first", f"expected true or false, got {body['samples_first']!r}"
            )
        key = str(body.get("key", name))
        if key in keys:
            raise ImportValidationError(
                where, None, f"{where_key}.key", f"array {key!r} is already modality {keys[key]!r}"
            )
        keys[key] = name
        sfreq = body.get("sfreq", default_sfreq)
        ch_names = str_list(body["ch_names"], where, f"{where_key}.ch_names") if "ch_names" in body else []
        units = str_list(body["units"], where, f"{where_key}.units") if "units" in body else None
        if units is not None and ch_names and len(units) != len(ch_names):
            raise ImportValidationError(
                where, None, f"{where_key}.units", f"{len(units)} units for {len(ch_names)} channels"
            )
        modality = ModalitySpec(
            name=name,
            columns=[],
            ch_names=ch_names,
            sfreq=None if sfreq is None else positive(sfreq, where, f"{where_key}.sfreq"),
            units=units,
            sensor=str(body.get("sensor", "")),
            time=None if body.get("time") is None else str(body["time"]),
            extra={"stream": body["stream"]} if "stream" in body else {},
            ch_names_given="ch_names" in body,
        )
        stream = sensor_stream(modality, where)
        if modality.sfreq is None and modality.time is None and stream is not None and stream.sfreq > 0:
            modality.sfreq = stream.sfreq  # the sensor's rate, where neither sfreq nor a time array gives one
        if modality.sfreq is None and modality.time is None:
            raise ImportValidationError(where, None, where_key, "no sampling rate: give sfreq or a time array")
        out.append(_ArraySpec(modality, key, body.get("samples_first", False)))
    return out


#: The largest ``.npy`` header read (bytes), as NumPy's own default.
MAX_HEADER_BYTES = 10_000
#: The largest array read from an archive (bytes, 8 GiB): a header declaring more is refused before
#: anything is allocated.
MAX_ARRAY_BYTES = 2**33
_ZIP_ERRORS = (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, OSError, EOFError, ValueError)
_ZIP_ERRORS += (NotImplementedError, RuntimeError)  # an unknown compression method; an encrypted member


def _read_npy(fp: Any, size: int, path: Path, key: str) -> np.ndarray:
    """One ``.npy`` member: header parsed with a bounded size, declared size checked before allocating."""
    try:
        version = np.lib.format.read_magic(fp)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(fp, max_header_size=MAX_HEADER_BYTES)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(fp, max_header_size=MAX_HEADER_BYTES)
        else:
            raise ValueError(f"unknown .npy format version {version}")
    except Exception as err:  # NumPy's header parser raises ValueError, SyntaxError, TokenError, ... on junk
        raise ImportValidationError(
            path, None, key, f"not a readable .npy array ({type(err).__name__}: {err})"
        ) from None
    if dtype.hasobject:
        raise ImportValidationError(path, None, key, "array of Python objects: not read (allow_pickle=False)")
    if dtype.kind not in "fiub":
        raise ImportValidationError(path, None, key, f"array of type {dtype} holds no numbers")
    count = 1
    for n in shape:
        count *= int(n)
    nbytes = count * dtype.itemsize
    if nbytes > MAX_ARRAY_BYTES:
        raise ImportValidationError(
            path, None, key, f"header declares shape {shape} ({nbytes} bytes), over the {MAX_ARRAY_BYTES} bytes read"
        )
    header_end = fp.tell()
    if size - header_end != nbytes:
        raise ImportValidationError(
            path, None, key, f"header declares shape {shape} ({nbytes} bytes) but the array holds {size - header_end}"
        )
    raw = fp.read(nbytes)
    if len(raw) != nbytes:
        raise ImportValidationError(path, None, key, f"truncated: {len(raw)} of {nbytes} bytes")
    return np.frombuffer(raw, dtype=dtype).reshape(shape, order="F" if fortran else "C")


class _Archives:
    """The open ``.npz`` file (one at a time) with its arrays cached, so stacked files are read once.

    Read with :mod:`zipfile` and NumPy's bounded header parser, so a corrupt or hostile archive is
    an :class:`ImportValidationError` naming it, never a MemoryError or a parser's exception.
    """

    def __init__(self) -> None:
        self.path: str | None = None
        self.zip: zipfile.ZipFile | None = None
        self.members: dict[str, zipfile.ZipInfo] = {}
        self.arrays: dict[str, np.ndarray] = {}

    def open(self, path: Path) -> list[str]:
        if self.path != str(path):
            self.close()
            try:
                with open(path, "rb") as f:
                    magic = f.read(6)
                if magic == b"\x93NUMPY":
                    raise ImportValidationError(path, None, "", "not an .npz archive (a single .npy array?)")
                zf = zipfile.ZipFile(path)
            except _ZIP_ERRORS as err:
                raise ImportValidationError(path, None, "", f"not a readable .npz archive ({err})") from None
            self.members = {}
            for info in zf.infolist():
                key = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
                self.members[key] = info
            self.path, self.zip = str(path), zf
        return list(self.members)

    def get(self, path: Path, key: str) -> np.ndarray:
        self.open(path)
        if key not in self.arrays:
            info = self.members.get(key)
            if info is None:
                raise ImportValidationError(path, None, key, "missing channel: no such array in the archive")
            try:
                with self.zip.open(info) as fp:
                    self.arrays[key] = _read_npy(fp, info.file_size, path, key)
            except _ZIP_ERRORS as err:
                raise ImportValidationError(path, None, key, f"cannot read this array ({err})") from None
        return self.arrays[key]

    def close(self) -> None:
        if self.zip is not None:
            self.zip.close()
        self.path, self.zip, self.members, self.arrays = None, None, {}, {}


def _array(
    archives: _Archives, path: Path, key: str, index: int | None, ndim: int, file: str, meta_where: tuple[str, int]
) -> np.ndarray:
    """Array ``key`` of ``path`` (row ``index`` of a stacked array), checked for type and shape."""
    arr = archives.get(path, key)
    if arr.dtype.kind not in "fiub":
        raise ImportValidationError(file, None, key, f"array of type {arr.dtype} holds no numbers")
    if index is not None:
        if arr.ndim < 1 or not -arr.shape[0] <= index < arr.shape[0]:
            raise ImportValidationError(
                meta_where[0], meta_where[1], "index", f"index {index} out of range for {key!r} of shape {arr.shape}"
            )
        arr = arr[index]
    if arr.ndim > ndim or arr.ndim == 0:
        raise ImportValidationError(file, None, key, f"expected {ndim}-D data, got shape {arr.shape}")
    return arr


def _row_pieces(
    line: int,
    meta_file: str,
    row: Mapping[str, str],
    base: Path,
    spec: ImportSpec,
    arrays: Sequence[_ArraySpec],
    archives: _Archives,
    meta_cols: Sequence[str],
) -> list[Piece]:
    """The piece of a trial that one metadata row names: one EP, read from its archive."""
    fc = spec.file_column
    name = row[fc].strip()
    if not name:
        raise ImportValidationError(meta_file, line, fc, "empty file name")
    path = inside(base, name, meta_file, line, fc)
    file = str(path)
    if not path.is_file():
        raise ImportValidationError(meta_file, line, fc, f"no such file {file!r}")
    ic = spec.index_column
    index = None
    if ic is not None:
        if _INDEX.fullmatch(row[ic]) is None:
            raise ImportValidationError(meta_file, line, ic, f"not an integer index: {row[ic]!r}")
        index = int(row[ic])
    names = archives.open(path)
    expected = [a.key for a in arrays] + [a.modality.time for a in arrays if a.modality.time is not None]
    check_columns(names, expected, spec.ignore, file, row=None)

    tc, oc, ec = spec.trial_column, spec.object_column, spec.ep_column
    trial_id = row[tc].strip()
    object_id = row[oc].strip()
    ep = row[ec].strip() if ec else spec.ep
    for what, col, value in (("trial id", tc, trial_id), ("object", oc, object_id), ("EP", ec, ep)):
        if not value:
            raise ImportValidationError(meta_file, line, col or "ep", f"empty {what}")
    where = file if index is None else f"{file}[{index}]"
    signals = {}
    for a in arrays:
        data = _array(archives, path, a.key, index, 2, where, (meta_file, line))
        if data.ndim == 1:
            data = data[np.newaxis, :]
        elif a.samples_first:
            data = data.T
        n_ch, n = data.shape
        if n == 0:
            raise ImportValidationError(where, None, a.key, "empty: no samples")
        base_spec = a.modality
        if base_spec.sensor:
            base_spec = fill_from_sensor(
                base_spec,
                where,
                n_channels=n_ch,
                names=None,
                ch_names_given=base_spec.ch_names_given,
                has_time=True,  # the rate was settled when the mapping was read
                fld=a.key,
            )
        ch_names = base_spec.ch_names or [f"ch{j}" for j in range(n_ch)]
        if len(ch_names) != n_ch:
            raise ImportValidationError(
                where, None, a.key, f"missing channels: {n_ch} channels in the array but {len(ch_names)} ch_names"
            )
        if base_spec.units is not None and len(base_spec.units) != n_ch:
            raise ImportValidationError(
                where, None, a.key, f"{n_ch} channels in the array but {len(base_spec.units)} units"
            )
        fields = [f"{a.key}[{j}]" for j in range(n_ch)]
        columns = dict(zip(fields, data))
        modality = ModalitySpec(
            a.modality.name, fields, ch_names, a.modality.sfreq, base_spec.units, a.modality.sensor, None
        )
        if a.modality.time is not None:
            t = _array(archives, path, a.modality.time, index, 1, where, (meta_file, line))
            if t.shape != (n,):
                raise ImportValidationError(where, None, a.modality.time, f"{t.shape[-1]} timestamps for {n} samples")
            columns[a.modality.time] = t
            modality.time = a.modality.time
        signals.update(
            signals_from_columns(
                columns, np.arange(n), [modality], time=None, time_scale=spec.time_scale, file=where, rtol=spec.rtol
            )
        )
    meta = {c: meta_value(row[c].strip()) for c in meta_cols if row[c].strip()}
    return [Piece(meta_file, trial_id, object_id, {ep: signals}, meta, line)]


def import_npz(
    metadata: str | Path,
    spec: ImportSpec | Mapping[str, Any] | str | os.PathLike[str] | None = None,
    *,
    verbose: bool | None = None,
    **overrides: Any,
) -> tuple[TrialSet, ImportReport]:
    """Import ``.npz`` archives listed in a metadata CSV.

    Each metadata row names an archive (``file_column``, relative to the CSV's folder), the trial,
    the object and the EP. The archive holds one array per modality, ``(n_channels, n_samples)``
    (or ``(n_samples,)`` for one channel); with ``index_column`` the arrays are stacked over
    trials, ``(n_rows, n_channels, n_samples)``, and the row's index picks one. Rows that share a
    trial id are merged (one EP each).

    Parameters
    ----------
    metadata : path
        The metadata CSV.
    spec : ImportSpec, dict or path, optional
        The options, or a mapping read with :meth:`ImportSpec.from_mapping`. Its ``modalities`` are
        ``{modality: key}`` or ``{modality: {key, ch_names, units, sensor, sfreq, time,
        samples_first}}``: ``key`` is the array name (default: the modality name), ``time`` an
        array of timestamps, ``samples_first`` says the array is ``(n_samples, n_channels)``.
    verbose : bool, optional
        Show a progress bar.
    **overrides
        :class:`ImportSpec` fields that replace the spec's (``None`` leaves a field as it is).
        import_npz reads ``modalities``, ``file_column``, ``index_column``, ``trial_column``,
        ``object_column``, ``ep_column``, ``ep``, ``meta_columns``, ``time_unit``, ``sfreq`` and
        those every importer reads (see :func:`import_csv`); ``ignore`` lists arrays, and
        ``meta_columns`` defaults to every metadata column that is not one of the others.

    Returns
    -------
    trials : TrialSet
    report : ImportReport
    """
    metadata = Path(metadata)
    spec = fill_column_defaults(resolve_spec(spec, overrides, importer="import_npz", options=NPZ_OPTIONS))
    arrays = _parse_npz_modalities(spec.modalities, spec.origin, spec.sfreq)
    label_spec = labels_of(spec, metadata.parent)

    table = read_csv_text(metadata, what="metadata file")
    fc, tc, oc = spec.file_column, spec.trial_column, spec.object_column
    structural = [fc, tc, oc, *(c for c in (spec.ep_column, spec.index_column) if c)]
    meta_cols = spec.meta_columns
    if meta_cols is None:
        meta_cols = [c for c in table.header if c not in structural and c not in spec.ignore]
    check_columns(table.header, [*structural, *meta_cols], spec.ignore, table.file)
    if len(table) == 0:
        raise ImportValidationError(table.file, None, "", "empty metadata file: a header but no rows")

    collector = Collector(spec.on_error, ImportReport(table.file))
    archives = _Archives()
    base = metadata.parent
    files: set[str] = set()

    def jobs() -> Iterator[tuple[str, str, str, Callable[[], list[Piece]]]]:
        for i in progress(range(len(table)), desc="importing npz", verbose=verbose):
            row = {c: str(table.columns[c][i]) for c in table.header}
            line = int(table.lines[i])
            files.add(row[fc].strip())
            read = partial(_row_pieces, line, table.file, row, base, spec, arrays, archives, meta_cols)
            yield table.file, row[tc].strip(), row.get(oc, "").strip(), read

    try:
        ts, report = import_trials(
            jobs(), collector, label_spec, source=table.file, importer="import_npz", keep_source=False
        )
    finally:
        archives.close()
    report.n_files = len(files)
    return ts, report
