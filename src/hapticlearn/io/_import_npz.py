"""Import NumPy ``.npz`` archives described by a metadata CSV (one row per trial, or per EP of a trial)."""

from __future__ import annotations

import zipfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from .._trialset import TrialSet
from ..utils import progress
from ._import_common import (
    Collector,
    ImportReport,
    ImportValidationError,
    ModalitySpec,
    OnError,
    Piece,
    _positive,
    _str_list,
    check_columns,
    check_options,
    default_ep_column,
    import_trials,
    labels_option,
    meta_value,
    read_csv_text,
    read_options,
    signals_from_columns,
)

__all__ = ["import_npz"]

NPZ_KEYS = (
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
    "ignore",
    "labels",
    "rtol",
)


@dataclass
class _ArraySpec:
    spec: ModalitySpec
    key: str
    samples_first: bool


def _parse_npz_modalities(raw: Any, where: str, default_sfreq: Any) -> list[_ArraySpec]:
    if not isinstance(raw, Mapping) or not raw:
        raise ImportValidationError(where, None, "modalities", "give at least one modality: {name: array key}")
    allowed = {"key", "ch_names", "units", "sensor", "sfreq", "time", "samples_first"}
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
        unknown = sorted(set(body) - allowed)
        if unknown:
            raise ImportValidationError(
                where, None, f"{where_key}.{unknown[0]}", f"unknown key; allowed: {sorted(allowed)}"
            )
        key = str(body.get("key", name))
        if key in keys:
            raise ImportValidationError(
                where, None, f"{where_key}.key", f"array {key!r} is already modality {keys[key]!r}"
            )
        keys[key] = name
        sfreq = body.get("sfreq", default_sfreq)
        ch_names = _str_list(body["ch_names"], where, f"{where_key}.ch_names") if "ch_names" in body else []
        units = _str_list(body["units"], where, f"{where_key}.units") if "units" in body else None
        if units is not None and ch_names and len(units) != len(ch_names):
            raise ImportValidationError(
                where, None, f"{where_key}.units", f"{len(units)} units for {len(ch_names)} channels"
            )
        spec = ModalitySpec(
            name=name,
            columns=[],
            ch_names=ch_names,
            sfreq=None if sfreq is None else _positive(sfreq, where, f"{where_key}.sfreq"),
            units=units,
            sensor=str(body.get("sensor", "")),
            time=None if body.get("time") is None else str(body["time"]),
        )
        if spec.sfreq is None and spec.time is None:
            raise ImportValidationError(where, None, where_key, "no sampling rate: give sfreq or a time array")
        out.append(_ArraySpec(spec, key, bool(body.get("samples_first", False))))
    return out


class _Archives:
    """The open ``.npz`` file (one at a time) with its arrays cached, so stacked files are read once."""

    def __init__(self) -> None:
        self.path: str | None = None
        self.npz: Any = None
        self.arrays: dict[str, np.ndarray] = {}

    def open(self, path: Path) -> list[str]:
        if self.path != str(path):
            self.close()
            try:
                npz = np.load(path, allow_pickle=False)
            except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError, AttributeError) as err:
                raise ImportValidationError(path, None, "", f"not a readable .npz archive ({err})") from None
            if not isinstance(npz, np.lib.npyio.NpzFile):  # a plain .npy file
                raise ImportValidationError(path, None, "", "not an .npz archive (a single .npy array?)")
            self.path, self.npz = str(path), npz
        return list(self.npz.files)

    def get(self, path: Path, key: str) -> np.ndarray:
        self.open(path)
        if key not in self.arrays:
            try:
                self.arrays[key] = np.asarray(self.npz[key])
            except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError) as err:
                raise ImportValidationError(path, None, key, f"cannot read this array ({err})") from None
        return self.arrays[key]

    def close(self) -> None:
        if self.npz is not None:
            self.npz.close()
        self.path, self.npz, self.arrays = None, None, {}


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
    cfg: Mapping[str, Any],
    arrays: Sequence[_ArraySpec],
    archives: _Archives,
    meta_cols: Sequence[str],
    *,
    scale: float,
    rtol: float,
) -> list[Piece]:
    fc = cfg.get("file_column", "file")
    name = row[fc].strip()
    if not name:
        raise ImportValidationError(meta_file, line, fc, "empty file name")
    path = base / name
    file = str(path)
    if not path.is_file():
        raise ImportValidationError(meta_file, line, fc, f"no such file {file!r}")
    ic = cfg.get("index_column")
    index = None
    if ic is not None:
        try:
            index = int(row[ic].strip())
        except ValueError:
            raise ImportValidationError(meta_file, line, ic, f"not an integer index: {row[ic]!r}") from None
    names = archives.open(path)
    expected = [a.key for a in arrays] + [a.spec.time for a in arrays if a.spec.time is not None]
    check_columns(names, expected, cfg.get("ignore") or [], file, row=None)

    tc, oc, ec = cfg.get("trial_column", "trial"), cfg.get("object_column", "object"), cfg.get("ep_column")
    trial_id = row[tc].strip()
    object_id = row[oc].strip()
    ep = row[ec].strip() if ec else cfg["ep"]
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
        ch_names = a.spec.ch_names or [f"ch{j}" for j in range(n_ch)]
        if len(ch_names) != n_ch:
            raise ImportValidationError(
                where, None, a.key, f"missing channels: {n_ch} channels in the array but {len(ch_names)} ch_names"
            )
        fields = [f"{a.key}[{j}]" for j in range(n_ch)]
        columns = dict(zip(fields, data))
        spec = ModalitySpec(a.spec.name, fields, ch_names, a.spec.sfreq, a.spec.units, a.spec.sensor, None)
        if a.spec.time is not None:
            t = _array(archives, path, a.spec.time, index, 1, where, (meta_file, line))
            if t.shape != (n,):
                raise ImportValidationError(where, None, a.spec.time, f"{t.shape[-1]} timestamps for {n} samples")
            columns[a.spec.time] = t
            spec.time = a.spec.time
        signals.update(
            signals_from_columns(columns, np.arange(n), [spec], time=None, time_scale=scale, file=where, rtol=rtol)
        )
    meta = {c: meta_value(row[c].strip()) for c in meta_cols if row[c].strip()}
    return [Piece(meta_file, trial_id, object_id, {ep: signals}, meta, line)]


def import_npz(
    metadata: str | Path,
    mapping: str | Path | Mapping[str, Any] | None = None,
    *,
    modalities: Mapping[str, Any] | None = None,
    file_column: str | None = None,
    index_column: str | None = None,
    trial_column: str | None = None,
    object_column: str | None = None,
    ep_column: str | None = None,
    ep: str | None = None,
    meta_columns: Sequence[str] | None = None,
    time_unit: str | None = None,
    sfreq: float | None = None,
    ignore: Sequence[str] | None = None,
    labels: str | Path | Mapping[str, Any] | None = None,
    label_columns: Sequence[str] | None = None,
    multilabels: Mapping[str, Any] | None = None,
    object_id_column: str | None = None,
    rtol: float | None = None,
    on_error: OnError = "raise",
    verbose: bool | None = None,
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
    mapping : path or dict, optional
        YAML/JSON file or dict with any of the keyword options as keys; keywords override it.
    modalities : dict
        ``{modality: key}`` or ``{modality: {key, ch_names, units, sensor, sfreq, time,
        samples_first}}``: ``key`` is the array name (default: the modality name), ``time`` an
        array of timestamps, ``samples_first`` says the array is ``(n_samples, n_channels)``.
    file_column, index_column, trial_column, object_column, ep_column : str
        Metadata columns (defaults ``file``, none, ``trial``, ``object``, ``ep``); with
        ``ep_column=None`` every row has the EP ``ep``.
    meta_columns : list of str, optional
        Metadata columns kept as trial metadata (default: every other column).
    ignore : list of str, optional
        Arrays that may be in the archives and are not imported; any other unmapped array is an error.
    time_unit, sfreq, labels, label_columns, multilabels, object_id_column, rtol, on_error
        As in :func:`import_csv`.

    Returns
    -------
    trials : TrialSet
    report : ImportReport
    """
    metadata = Path(metadata)
    cfg, where = read_options(
        mapping,
        NPZ_KEYS,
        modalities=modalities,
        file_column=file_column,
        index_column=index_column,
        trial_column=trial_column,
        object_column=object_column,
        ep_column=ep_column,
        ep=ep,
        meta_columns=meta_columns,
        time_unit=time_unit,
        sfreq=sfreq,
        ignore=ignore,
        rtol=rtol,
    )
    default_ep_column(cfg, where)
    arrays = _parse_npz_modalities(cfg.get("modalities"), where, cfg.get("sfreq"))
    scale, tol = check_options(cfg, where)
    label_spec = labels_option(cfg, where, labels, label_columns, multilabels, object_id_column, metadata.parent)

    table = read_csv_text(metadata, what="metadata file")
    fc, tc, oc = cfg.get("file_column", "file"), cfg.get("trial_column", "trial"), cfg.get("object_column", "object")
    structural = [fc, tc, oc, *(c for c in (cfg.get("ep_column"), cfg.get("index_column")) if c)]
    meta_cols = cfg.get("meta_columns")
    if meta_cols is None:
        meta_cols = [c for c in table.header if c not in structural and c not in (cfg.get("ignore") or [])]
    check_columns(table.header, [*structural, *meta_cols], cfg.get("ignore") or [], table.file)
    if len(table) == 0:
        raise ImportValidationError(table.file, None, "", "empty metadata file: a header but no rows")

    collector = Collector(on_error, ImportReport(table.file))
    archives = _Archives()
    base = metadata.parent
    files: set[str] = set()

    def jobs() -> Iterator[tuple[str, str, str, Callable[[], list[Piece]]]]:
        for i in progress(range(len(table)), desc="importing npz", verbose=verbose):
            row = {c: str(table.columns[c][i]) for c in table.header}
            line = int(table.lines[i])
            files.add(row[fc].strip())
            read = partial(
                _row_pieces, line, table.file, row, base, cfg, arrays, archives, meta_cols, scale=scale, rtol=tol
            )
            yield table.file, row[tc].strip(), row.get(oc, "").strip(), read

    try:
        ts, report = import_trials(
            jobs(), collector, label_spec, source=table.file, importer="import_npz", keep_source=False
        )
    finally:
        archives.close()
    report.n_files = len(files)
    return ts, report
