"""Import a long-format table (CSV or Parquet): one row per sample, with trial, EP and time columns."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._trialset import TrialSet
from ..utils import progress
from ._import_assemble import Piece, import_trials
from ._import_errors import Collector, ImportReport, ImportValidationError
from ._import_labels import labels_of
from ._import_mapping import ModalitySpec, check_columns, check_rates, parse_modalities
from ._import_sensors import fill_from_sensor, fill_named
from ._import_signals import signals_from_columns
from ._import_spec import ImportSpec, fill_column_defaults, resolve_spec
from ._import_text import read_csv_text
from ._import_values import meta_value, to_float

__all__ = ["import_table"]

#: The ImportSpec fields import_table reads, besides those every importer reads.
TABLE_OPTIONS = (
    "modalities",
    "trial_column",
    "ep_column",
    "ep",
    "object",
    "object_column",
    "modality_column",
    "meta_columns",
    "time",
    "time_unit",
    "sfreq",
)


def _read_parquet(
    path: Path, needed: set[str]
) -> tuple[list[str], dict[str, np.ndarray], np.ndarray, dict[int, tuple[str, str]]]:
    """The header and the ``needed`` columns of a Parquet file; a list column becomes ``(n_rows, width)``.

    Also returns the rows whose vectors are unusable, ``{row: (column, reason)}``: they fail their
    trial only.
    """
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
        table = table.drop_columns([c for c in index_columns if c in table.column_names])
    header = [str(c) for c in table.column_names]
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise ImportValidationError(path, None, dup, "duplicate column name")
    columns = {}
    bad_rows: dict[int, tuple[str, str]] = {}
    for j, name in enumerate(header):
        if name not in needed:  # unmapped columns listed under 'ignore' are not read
            continue
        col = table.column(j)
        try:
            if _is_vector(col.type):
                values = _vectors(col, path, name, bad_rows)
            else:
                values = col.to_numpy(zero_copy_only=False)
                if values.dtype.kind not in "fiub":
                    values = np.fromiter(col.to_pylist(), dtype=object, count=len(col))
        except ImportValidationError:
            raise
        except Exception as err:  # pyarrow's conversions raise ArrowInvalid, ArrowNotImplementedError, ...
            raise ImportValidationError(path, None, name, f"cannot read this column ({err})") from None
        columns[name] = values
    return header, columns, np.arange(table.num_rows, dtype=np.int64), bad_rows


def _is_vector(type_: Any) -> bool:
    import pyarrow as pa

    return pa.types.is_list(type_) or pa.types.is_large_list(type_) or pa.types.is_fixed_size_list(type_)


def _vectors(col: Any, path: Path, name: str, bad_rows: dict[int, tuple[str, str]]) -> np.ndarray:
    """A list column as ``(n_rows, width)`` floats; a null list is a row of NaN.

    The width is the most common length; rows of another length are added to ``bad_rows``.
    """
    import pyarrow as pa
    import pyarrow.compute as pc

    value_type = col.type.value_type
    if not (pa.types.is_integer(value_type) or pa.types.is_floating(value_type) or pa.types.is_boolean(value_type)):
        raise ImportValidationError(path, None, name, f"a column of vectors of {value_type}: not numbers")
    col = col.combine_chunks() if hasattr(col, "combine_chunks") else col
    lengths = pc.fill_null(pc.list_value_length(col), -1).to_numpy(zero_copy_only=False).astype(np.int64)
    present = lengths >= 0
    if not present.any():
        raise ImportValidationError(path, None, name, "every vector in this column is empty (null)")
    width = int(np.bincount(lengths[present]).argmax())
    if width == 0:
        raise ImportValidationError(path, int(np.argmax(present)), name, "empty vectors: no values")
    flat = pc.list_flatten(col).cast(pa.float64()).to_numpy(zero_copy_only=False)
    ends = np.cumsum(np.where(present, lengths, 0))
    good = present & (lengths == width)
    out = np.full((len(lengths), width), np.nan)
    if good.all():
        out[:] = flat.reshape(-1, width)
    else:
        for i in np.flatnonzero(good):
            out[i] = flat[ends[i] - width : ends[i]]
        typical = int(np.argmax(good))
        for i in np.flatnonzero(present & ~good):
            bad_rows.setdefault(int(i), (name, f"a vector of {lengths[i]} values where row {typical} has {width}"))
    return out


def _expand(
    modalities: Sequence[ModalitySpec], columns: dict[str, np.ndarray], where: str, file: str
) -> list[ModalitySpec]:
    """Modalities with every vector column split into one channel per element (``name[0]``, ``name[1]``, ...).

    Checks the counts of ``ch_names`` and ``units`` against the channels, now that the widths are known.
    """
    out = []
    for m in modalities:
        cols: list[str] = []
        for c in m.columns:
            values = columns[c]
            if values.ndim == 2:
                for j in range(values.shape[1]):
                    columns[f"{c}[{j}]"] = values[:, j]
                    cols.append(f"{c}[{j}]")
            else:
                cols.append(c)
        vector = len(cols) != len(m.columns) or any(columns[c].ndim == 2 for c in m.columns)
        ch_names = m.ch_names if m.ch_names_given else cols
        for what, values in (("ch_names", ch_names), ("units", m.units)):
            if values is not None and len(values) != len(cols):
                raise ImportValidationError(
                    where,
                    None,
                    f"modalities.{m.name}.{what}",
                    f"{len(values)} {what} for {len(cols)} channels in {file}",
                )
        m = replace(m, columns=cols, ch_names=list(ch_names))
        if vector and m.sensor:
            m = fill_from_sensor(
                m,
                file,
                n_channels=len(cols),
                names=None,
                ch_names_given=m.ch_names_given,
                has_time=True,  # the rate is filled with the other modalities' (fill_named)
                fld=m.columns[0].partition("[")[0],
            )
            m = replace(m, ch_names_given=True)
        out.append(m)
    return out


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
    spec: ImportSpec,
    modalities: Sequence[ModalitySpec],
    ep_modalities: Mapping[str, Sequence[str]] | None = None,
    bad_rows: Mapping[int, tuple[str, str]] | None = None,
) -> list[Piece]:
    """The one piece of trial ``trial_id`` (rows ``idx`` of the table): its EPs, object and metadata.

    ``ep_modalities`` (tables with a modality column) names the modalities each EP has; by default
    every EP has every modality.
    """
    r = rows[idx]
    if bad_rows:
        for row in r.tolist():
            if row in bad_rows:
                raise ImportValidationError(file, row, *bad_rows[row])
    oc = spec.object_column
    if oc is None:
        object_id = str(spec.object)
    else:
        object_id = _constant(file, columns[oc][idx], r, oc, f"trial {trial_id!r} needs one non-empty object")
    meta: dict[str, Any] = {}
    for c in spec.meta_columns or ():
        meta[c] = meta_value(
            _constant(file, columns[c][idx], r, c, f"metadata must be constant within trial {trial_id!r}")
        )
    ec = spec.ep_column
    eps = np.array([_key(v) for v in columns[ec][idx].tolist()], dtype=object) if ec else None
    mc = spec.modality_column
    mods = np.array([_key(v) for v in columns[mc][idx].tolist()], dtype=object) if mc else None
    by_name = {s.name: s for s in modalities}
    signals: dict[str, dict] = {}
    ep_names = list(dict.fromkeys(eps.tolist())) if eps is not None else [spec.ep]
    for ep in ep_names:
        sel = idx if eps is None else idx[eps == ep]
        if not ep:
            raise ImportValidationError(file, int(rows[sel[0]]), ec, "empty EP name")
        wanted = list(modalities)
        if ep_modalities is not None:
            if ep not in ep_modalities:
                raise ImportValidationError(
                    file, int(rows[sel[0]]), ec, f"EP {ep!r} is not in the table's description {sorted(ep_modalities)}"
                )
            wanted = [s for s in modalities if s.name in ep_modalities[ep]]
        if mods is None:
            groups = [(modalities, sel)]
        else:
            sub = mods[eps == ep] if eps is not None else mods
            groups = []
            for m in dict.fromkeys(sub.tolist()):
                msel = sel[sub == m]
                if m not in by_name:
                    raise ImportValidationError(
                        file, int(rows[msel[0]]), mc, f"unknown modality {m!r}; the mapping has {sorted(by_name)}"
                    )
                if by_name[m] not in wanted:
                    raise ImportValidationError(
                        file,
                        int(rows[msel[0]]),
                        mc,
                        f"modality {m!r} in EP {ep!r}, which has {[w.name for w in wanted]}",
                    )
                others = [c for s in modalities if s.name != m for c in s.columns]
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
            missing = [s.name for s in wanted if s.name not in set(sub.tolist())]
            if missing:
                raise ImportValidationError(
                    file, int(rows[sel[0]]), mc, f"trial {trial_id!r}, EP {ep!r}: no rows of modality {missing[0]!r}"
                )
        signals[ep] = {}
        for group_specs, gsel in groups:
            needed = [c for s in group_specs for c in s.columns]
            for key in (spec.time, *(s.time for s in group_specs)):
                if key is not None and key not in needed:
                    needed.append(key)
            cols = {c: columns[c][gsel] for c in needed}
            signals[ep].update(
                signals_from_columns(
                    cols,
                    rows[gsel],
                    group_specs,
                    time=spec.time,
                    time_scale=spec.time_scale,
                    file=file,
                    rtol=spec.rtol,
                )
            )
        signals[ep] = {s.name: signals[ep][s.name] for s in wanted}
    return [Piece(file, trial_id, object_id, signals, meta, int(r[0]))]


def import_table(
    path: str | Path,
    spec: ImportSpec | Mapping[str, Any] | str | os.PathLike[str] | None = None,
    *,
    verbose: bool | None = None,
    **overrides: Any,
) -> tuple[TrialSet, ImportReport]:
    """Import a long-format table: one row per sample of one trial and EP, one column per channel.

    Columns name the trial (``trial_column``), the EP (``ep_column``; with a constant ``ep``, every
    trial has that one EP) and the object (``object_column``; with a constant ``object``, every
    trial explores that object) of every row. A Parquet column of lists (``list<double>``, as in
    LeRobot tables) is a vector per row: mapped to a modality, it gives one channel per element
    (``name[0]``, ``name[1]``, ... unless ``ch_names`` or a sensor profile name them). For tables that mix
    rates, a ``modality_column`` names the modality of every row; a row fills only its modality's
    columns (the others must be empty), so every modality keeps its own rate. ``meta_columns`` must
    be constant within a trial and are kept as trial metadata.

    Parameters
    ----------
    path : path
        A ``.csv`` file or a ``.parquet`` / ``.pq`` file (read with pyarrow).
    spec : ImportSpec, dict or path, optional
        The options, or a mapping read with :meth:`ImportSpec.from_mapping`.
    verbose : bool, optional
        Show a progress bar.
    **overrides
        :class:`ImportSpec` fields that replace the spec's (``None`` leaves a field as it is).
        import_table reads ``modalities``, ``trial_column``, ``ep_column``, ``ep``, ``object``,
        ``object_column``, ``modality_column``, ``meta_columns``, ``time``, ``time_unit``, ``sfreq``
        and those every importer reads (see :func:`import_csv`).

    Returns
    -------
    trials : TrialSet
    report : ImportReport
    """
    return read_table(path, spec, overrides, verbose=verbose)


def read_table(
    path: str | Path,
    spec: ImportSpec | Mapping[str, Any] | str | os.PathLike[str] | None,
    overrides: Mapping[str, Any],
    *,
    verbose: bool | None = None,
    ep_modalities: Mapping[str, Sequence[str]] | None = None,
    importer: str = "import_table",
) -> tuple[TrialSet, ImportReport]:
    """:func:`import_table`, with the modalities of each EP given (``ep_modalities``) for tables that vary them."""
    path = Path(path)
    given = resolve_spec(spec, overrides, importer="import_table", options=TABLE_OPTIONS)
    spec = fill_column_defaults(given)
    modalities = parse_modalities(spec.modalities, spec.origin, default_sfreq=spec.sfreq, vectors=True)
    label_spec = labels_of(spec, path.parent)
    tc, oc = spec.trial_column, spec.object_column
    structural = [tc, *(c for c in (oc, spec.ep_column, spec.modality_column, spec.time) if c is not None)]
    structural += [s.time for s in modalities if s.time is not None] + list(spec.meta_columns or ())
    expected = list(dict.fromkeys([*structural, *(c for s in modalities for c in s.columns)]))

    file = str(path)
    if not path.is_file():
        raise ImportValidationError(path, None, "", "no such file")
    parquet = path.suffix.lower() in (".parquet", ".pq")
    if parquet:
        header, columns, rows, bad_rows = _read_parquet(path, set(expected))
    else:
        text = read_csv_text(path)
        header, columns, rows, bad_rows = text.header, text.columns, text.lines, {}
    for column, constant, what in (("object", "object", "object"), ("ep", "ep", "EP")):
        if getattr(given, f"{column}_column") is None and getattr(given, constant) is None and column not in header:
            raise ImportValidationError(
                file,
                None,
                column,
                f"no {column!r} column: give {constant} (the {what} of every trial) or {column}_column",
            )
    check_columns(header, expected, spec.ignore, file, row=None if parquet else 1)
    for c in structural:
        if columns[c].ndim != 1:
            raise ImportValidationError(file, None, c, "a column of vectors; expected one value per row")
    modalities = fill_named(_expand(modalities, columns, spec.origin, file), spec.origin, spec.time)
    check_rates(modalities, spec.time, spec.origin)
    collector = Collector(spec.on_error, ImportReport(file, n_files=1))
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
            _key(columns[oc][idx[0]]) if oc is not None else str(spec.object),
            partial(_trial_pieces, file, trial, idx, columns, rows, spec, modalities, ep_modalities, bad_rows),
        )
        for trial, idx in progress(groups, desc="importing trials", verbose=verbose)
    )
    return import_trials(jobs, collector, label_spec, source=file, importer=importer, keep_source=False)
