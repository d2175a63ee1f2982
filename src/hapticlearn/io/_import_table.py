"""Import a long-format table (CSV or Parquet): one row per sample, with trial, EP and time columns."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._trialset import TrialSet
from ..utils import progress
from ._import_common import (
    Collector,
    ImportReport,
    ImportValidationError,
    ModalitySpec,
    OnError,
    Piece,
    check_columns,
    check_options,
    default_ep_column,
    import_trials,
    labels_option,
    meta_value,
    parse_modalities,
    read_csv_text,
    read_options,
    signals_from_columns,
    to_float,
)

__all__ = ["import_table"]

TABLE_KEYS = (
    "modalities",
    "trial_column",
    "ep_column",
    "ep",
    "object_column",
    "modality_column",
    "meta_columns",
    "time",
    "time_unit",
    "sfreq",
    "ignore",
    "labels",
    "rtol",
)


def _read_parquet(path: Path) -> tuple[list[str], dict[str, np.ndarray], np.ndarray]:
    try:
        import pyarrow.parquet as pq
    except ImportError as err:  # pragma: no cover - pyarrow is in the 'tables' extra
        raise ImportError("reading Parquet needs pyarrow: pip install 'hapticlearn[tables]'") from err
    try:
        table = pq.read_table(path)
    except Exception as err:  # pyarrow raises ArrowInvalid, OSError, ... for broken files
        raise ImportValidationError(path, None, "", f"not a readable Parquet file ({err})") from None
    pandas_meta = table.schema.pandas_metadata or {}
    index_columns = [c for c in pandas_meta.get("index_columns", []) if isinstance(c, str)]
    if index_columns:  # a pandas index written by DataFrame.to_parquet is not data
        table = table.drop_columns(index_columns)
    header = [str(c) for c in table.column_names]
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise ImportValidationError(path, None, dup, "duplicate column name")
    columns = {}
    for name in header:
        col = table.column(name)
        try:
            values = col.to_numpy(zero_copy_only=False)
        except Exception as err:
            raise ImportValidationError(path, None, name, f"cannot read this column ({err})") from None
        if values.dtype.kind not in "fiub":
            values = np.array([None if v is None else v for v in col.to_pylist()], dtype=object)
        columns[name] = values
    return header, columns, np.arange(table.num_rows, dtype=np.int64)


def _key(value: Any) -> str:
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return ""
    if isinstance(value, (float, np.floating)) and float(value).is_integer():
        return str(int(value))
    return str(value).strip()


def _constant(file: str, values: np.ndarray, rows: np.ndarray, fld: str, reason: str) -> str:
    """The one value of a column within a trial; the first row that differs (or is empty) is an error."""
    keys = [_key(v) for v in values.tolist()]
    for k, key in enumerate(keys):
        if key != keys[0] or not key:
            got = "an empty value" if not key else f"{key!r} after {keys[0]!r}"
            raise ImportValidationError(file, int(rows[k]), fld, f"{reason}, got {got}")
    return keys[0]


def _trial_pieces(
    file: str,
    trial_id: str,
    idx: np.ndarray,
    columns: Mapping[str, np.ndarray],
    rows: np.ndarray,
    cfg: Mapping[str, Any],
    specs: Sequence[ModalitySpec],
    *,
    scale: float,
    rtol: float,
) -> list[Piece]:
    r = rows[idx]
    oc = cfg["object_column"]
    object_id = _constant(file, columns[oc][idx], r, oc, f"trial {trial_id!r} needs one non-empty object")
    meta: dict[str, Any] = {}
    for c in cfg.get("meta_columns") or []:
        meta[c] = meta_value(
            _constant(file, columns[c][idx], r, c, f"metadata must be constant within trial {trial_id!r}")
        )
    ec = cfg.get("ep_column")
    eps = np.array([_key(v) for v in columns[ec][idx].tolist()], dtype=object) if ec else None
    mc = cfg.get("modality_column")
    mods = np.array([_key(v) for v in columns[mc][idx].tolist()], dtype=object) if mc else None
    by_name = {s.name: s for s in specs}
    signals: dict[str, dict] = {}
    ep_names = list(dict.fromkeys(eps.tolist())) if eps is not None else [cfg["ep"]]
    for ep in ep_names:
        sel = idx if eps is None else idx[eps == ep]
        if not ep:
            raise ImportValidationError(file, int(rows[sel[0]]), ec, "empty EP name")
        if mods is None:
            groups = [(specs, sel)]
        else:
            sub = mods[eps == ep] if eps is not None else mods
            groups = []
            for m in dict.fromkeys(sub.tolist()):
                msel = sel[sub == m]
                if m not in by_name:
                    raise ImportValidationError(
                        file, int(rows[msel[0]]), mc, f"unknown modality {m!r}; the mapping has {sorted(by_name)}"
                    )
                others = [c for s in specs if s.name != m for c in s.columns]
                for c in others:
                    vals = to_float(columns[c][msel], file, rows[msel], c)
                    if (~np.isnan(vals)).any():
                        k = int(np.argmax(~np.isnan(vals)))
                        raise ImportValidationError(
                            file,
                            int(rows[msel[k]]),
                            c,
                            f"a value in a row of modality {m!r}: channel of another modality",
                        )
                groups.append(([by_name[m]], msel))
            missing = [s.name for s in specs if s.name not in set(sub.tolist())]
            if missing:
                raise ImportValidationError(
                    file, int(rows[sel[0]]), mc, f"trial {trial_id!r}, EP {ep!r}: no rows of modality {missing[0]!r}"
                )
        signals[ep] = {}
        for group_specs, gsel in groups:
            needed = [c for s in group_specs for c in s.columns]
            for key in (cfg.get("time"), *(s.time for s in group_specs)):
                if key is not None and key not in needed:
                    needed.append(key)
            cols = {c: columns[c][gsel] for c in needed}
            signals[ep].update(
                signals_from_columns(
                    cols, rows[gsel], group_specs, time=cfg.get("time"), time_scale=scale, file=file, rtol=rtol
                )
            )
        signals[ep] = {s.name: signals[ep][s.name] for s in specs}
    return [Piece(file, trial_id, object_id, signals, meta, int(r[0]))]


def import_table(
    path: str | Path,
    mapping: str | Path | Mapping[str, Any] | None = None,
    *,
    modalities: Mapping[str, Any] | None = None,
    trial_column: str | None = None,
    ep_column: str | None = None,
    ep: str | None = None,
    object_column: str | None = None,
    modality_column: str | None = None,
    meta_columns: Sequence[str] | None = None,
    time: str | None = None,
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
    """Import a long-format table: one row per sample of one trial and EP, one column per channel.

    Parameters
    ----------
    path : path
        A ``.csv`` file or a ``.parquet`` / ``.pq`` file (read with pyarrow).
    mapping : path or dict, optional
        YAML/JSON file or dict with any of the keyword options as keys; keywords override it.
    modalities : dict
        ``{modality: [columns]}`` or ``{modality: {columns, ch_names, units, sensor, sfreq, time}}``.
    trial_column, ep_column, object_column : str, default="trial", "ep", "object"
        Columns naming the trial, the EP and the object of every row. With ``ep_column=None``
        every trial has the one EP ``ep``.
    modality_column : str, optional
        For tables that mix rates: a column naming the modality of every row; a row fills only its
        modality's columns (the others must be empty), so every modality keeps its own rate.
    meta_columns : list of str, optional
        Columns constant within a trial, kept as trial metadata.
    time, time_unit, sfreq, ignore, labels, label_columns, multilabels, object_id_column, rtol, on_error
        As in :func:`import_csv`.

    Returns
    -------
    trials : TrialSet
    report : ImportReport
    """
    path = Path(path)
    cfg, where = read_options(
        mapping,
        TABLE_KEYS,
        modalities=modalities,
        trial_column=trial_column,
        ep_column=ep_column,
        ep=ep,
        object_column=object_column,
        modality_column=modality_column,
        meta_columns=meta_columns,
        time=time,
        time_unit=time_unit,
        sfreq=sfreq,
        ignore=ignore,
        rtol=rtol,
    )
    cfg.setdefault("trial_column", "trial")
    cfg.setdefault("object_column", "object")
    default_ep_column(cfg, where)
    specs = parse_modalities(cfg.get("modalities"), where, default_sfreq=cfg.get("sfreq"))
    scale, tol = check_options(cfg, where, specs)
    label_spec = labels_option(cfg, where, labels, label_columns, multilabels, object_id_column, path.parent)

    file = str(path)
    if not path.is_file():
        raise ImportValidationError(path, None, "", "no such file")
    parquet = path.suffix.lower() in (".parquet", ".pq")
    if parquet:
        header, columns, rows = _read_parquet(path)
    else:
        text = read_csv_text(path)
        header, columns, rows = text.header, text.columns, text.lines
    collector = Collector(on_error, ImportReport(file, n_files=1))
    tc, oc = cfg["trial_column"], cfg["object_column"]
    structural = [tc, oc, *(cfg[k] for k in ("ep_column", "modality_column", "time") if cfg.get(k) is not None)]
    structural += [s.time for s in specs if s.time is not None] + (cfg.get("meta_columns") or [])
    expected = list(dict.fromkeys([*structural, *(c for s in specs for c in s.columns)]))
    check_columns(header, expected, cfg.get("ignore") or [], file, row=None if parquet else 1)
    if len(rows) == 0:
        raise ImportValidationError(file, None, "", "empty table: no rows")

    ids = np.array([_key(v) for v in columns[tc].tolist()], dtype=object)
    empty = np.flatnonzero(ids == "")
    if empty.size:
        collector.problem(
            ImportValidationError(file, int(rows[empty[0]]), tc, f"{empty.size} rows with an empty trial id")
        )
    codes, order = pd.factorize(ids)
    by_code = np.argsort(codes, kind="stable")
    bounds = np.searchsorted(codes[by_code], np.arange(len(order) + 1))
    groups = [(str(t), by_code[bounds[k] : bounds[k + 1]]) for k, t in enumerate(order) if t]
    jobs = (
        (
            file,
            trial,
            _key(columns[oc][idx[0]]),
            partial(_trial_pieces, file, trial, idx, columns, rows, cfg, specs, scale=scale, rtol=tol),
        )
        for trial, idx in progress(groups, desc="importing trials", verbose=verbose)
    )
    return import_trials(jobs, collector, label_spec, source=file, importer="import_table", keep_source=False)
