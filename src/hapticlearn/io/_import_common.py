"""Shared machinery of the importers: the documented error, the skip report, parsing and validation.

Every importer turns a user's recordings into a :class:`~hapticlearn.TrialSet` and checks them on the
way: unknown columns, missing channels, non-monotonic or irregular timestamps, mixed sampling rates
inside a channel, NaN/inf runs, empty files, and labels for objects that have no trials. Each problem
is an :class:`ImportValidationError` naming the file, the row and the field. With ``on_error="raise"``
the first one is raised; with ``on_error="skip"`` the trial it belongs to is left out and the problem
is written to an :class:`ImportReport`, so nothing is dropped silently.
"""

from __future__ import annotations

import csv
import json
import os
import re
import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd

from .._trial import Signal, Trial
from .._trialset import TrialSet
from ..utils import logger
from ..utils._records import publish_atomically

__all__ = ["ImportValidationError", "ImportReport", "SkippedItem", "OnError"]

OnError = Literal["raise", "skip"]

#: Seconds per unit for ``time_unit``.
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}


# -- the documented error and the report --------------------------------------------------------
class ImportValidationError(ValueError):
    """A problem in a user's recordings or in the mapping that describes them.

    The one error the importers raise for bad input. Its message names the file, the row and the
    field; the same pieces are kept as attributes.

    Attributes
    ----------
    file : str
        The file (a data file, the labels file or the mapping file).
    row : int or None
        Where in the file: the line number for CSV files (the header is line 1), the 0-based row
        index for Parquet tables, the sample index for NPZ arrays, the message index on the topic for
        bags; ``None`` when the problem concerns the whole file.
    field : str
        The column, array, topic or mapping key concerned (``""`` when none).
    reason : str
        What is wrong.
    """

    def __init__(self, file: str | Path, row: int | None, field: str, reason: str) -> None:
        self.file = str(file)
        self.row = None if row is None else int(row)
        self.field = str(field)
        self.reason = str(reason)
        where = self.file
        if self.row is not None:
            where += f", row {self.row}"
        if self.field:
            where += f", field {self.field!r}"
        super().__init__(f"{where}: {self.reason}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.file, self.row, self.field, self.reason))


@dataclass(frozen=True)
class SkippedItem:
    """One thing an importer left out with ``on_error="skip"``, and why."""

    file: str
    row: int | None
    field: str
    reason: str
    trial_id: str = ""
    object_id: str = ""


REPORT_COLUMNS = ["file", "row", "field", "trial_id", "object_id", "reason"]


@dataclass
class ImportReport:
    """What an import read, what it kept and every item it skipped (file, row, field, reason).

    Attributes
    ----------
    source : str
        The folder, table or metadata file imported.
    n_files : int
        Data files read (for a single table, 1).
    n_trials : int
        Trials imported.
    skipped : list of SkippedItem
        One row per skipped trial part or label row. Empty with ``on_error="raise"``.
    """

    source: str
    n_files: int = 0
    n_trials: int = 0
    skipped: list[SkippedItem] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.skipped)

    @property
    def skipped_trials(self) -> list[str]:
        """Ids of the trials left out (in order of first mention)."""
        return list(dict.fromkeys(s.trial_id for s in self.skipped if s.trial_id))

    def to_frame(self) -> pd.DataFrame:
        """The skipped items as a table with columns ``file, row, field, trial_id, object_id, reason``."""
        rows = [{c: getattr(s, c) for c in REPORT_COLUMNS} for s in self.skipped]
        frame = pd.DataFrame(rows, columns=REPORT_COLUMNS)
        frame["row"] = frame["row"].astype("Int64")
        return frame

    def to_csv(self, fname: str | Path, *, overwrite: bool = False) -> Path:
        """Write the skipped items to ``fname`` atomically; refuses an existing file unless ``overwrite``."""
        path = Path(fname)
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
        try:
            self.to_frame().to_csv(tmp, index=False)
            publish_atomically(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path

    def __repr__(self) -> str:
        return (
            f"<ImportReport {self.source} | {self.n_files} files | {self.n_trials} trials imported | "
            f"{len(self.skipped_trials)} trials skipped | {len(self.skipped)} items skipped>"
        )


def check_on_error(on_error: str) -> None:
    if on_error not in ("raise", "skip"):
        raise ValueError(f"on_error must be 'raise' or 'skip', got {on_error!r}")


class Collector:
    """Raises problems (``on_error="raise"``) or records them in the report (``"skip"``)."""

    def __init__(self, on_error: str, report: ImportReport) -> None:
        check_on_error(on_error)
        self.on_error = on_error
        self.report = report

    def problem(self, err: ImportValidationError, trial_id: str = "", object_id: str = "") -> None:
        if self.on_error == "raise":
            raise err
        self.report.skipped.append(SkippedItem(err.file, err.row, err.field, err.reason, trial_id, object_id))


# -- mapping files ------------------------------------------------------------------------------
def load_mapping(mapping: str | Path | Mapping[str, Any] | None) -> tuple[dict[str, Any], str]:
    """Read a mapping (a dict, or a YAML/JSON file) and return it with the name used in errors."""
    if mapping is None:
        return {}, "<options>"
    if isinstance(mapping, Mapping):
        return dict(mapping), "<mapping>"
    path = Path(mapping)
    if not path.is_file():
        raise ImportValidationError(path, None, "", "mapping file not found")
    try:
        text = path.read_text(encoding="utf-8")
        if path.suffix.lower() == ".json":
            data = json.loads(text)
        else:
            import yaml

            data = yaml.safe_load(text)
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise ImportValidationError(path, None, "", f"cannot read the mapping: {err}") from None
    except Exception as err:  # yaml.YAMLError and its subclasses
        raise ImportValidationError(path, None, "", f"cannot parse the mapping: {err}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ImportValidationError(
            path, None, "", f"the mapping must be a key: value table, got {type(data).__name__}"
        )
    return data, str(path)


def merge_options(mapping: dict[str, Any], where: str, allowed: Iterable[str], **options: Any) -> dict[str, Any]:
    """Options given as keywords override the mapping; unknown mapping keys are an error."""
    allowed = set(allowed)
    unknown = sorted(set(mapping) - allowed)
    if unknown:
        raise ImportValidationError(where, None, unknown[0], f"unknown mapping key; allowed keys: {sorted(allowed)}")
    merged = dict(mapping)
    for key, value in options.items():
        if value is not None:
            merged[key] = value
    return merged


def read_options(
    mapping: str | Path | Mapping[str, Any] | None, allowed: Iterable[str], **options: Any
) -> tuple[dict[str, Any], str]:
    """Load ``mapping`` and let the keyword options override it; returns it with the name used in errors."""
    raw, where = load_mapping(mapping)
    for key in ("ignore", "meta_columns"):
        if options.get(key) is not None:
            options[key] = list(options[key])
    return merge_options(raw, where, allowed, **options), where


def default_ep_column(cfg: dict[str, Any], where: str) -> None:
    """Without ``ep_column`` the EP column is ``ep`` unless a constant ``ep`` is given; one of them is needed."""
    if "ep_column" not in cfg:
        cfg["ep_column"] = None if cfg.get("ep") else "ep"
    if cfg["ep_column"] is None and not cfg.get("ep"):
        raise ImportValidationError(where, None, "ep", "give ep_column or a constant ep")


def check_options(cfg: dict[str, Any], where: str, specs: Sequence[ModalitySpec] | None = None) -> tuple[float, float]:
    """Check the options the importers share and return ``(time scale, rtol)``.

    ``ignore`` and ``meta_columns`` become lists of names; with ``specs``, every modality needs a
    rate (``sfreq``, its own time column, or the shared ``time``).
    """
    for key in ("meta_columns", "ignore"):
        if cfg.get(key) is not None:
            cfg[key] = _str_list(cfg[key], where, key)
    if specs is not None and cfg.get("time") is None and any(s.sfreq is None and s.time is None for s in specs):
        missing = next(s.name for s in specs if s.sfreq is None and s.time is None)
        raise ImportValidationError(
            where, None, f"modalities.{missing}", "no sampling rate: give sfreq or a time column"
        )
    unit = cfg.get("time_unit", "s")
    if unit not in TIME_UNITS:
        raise ImportValidationError(where, None, "time_unit", f"must be one of {sorted(TIME_UNITS)}, got {unit!r}")
    rtol = cfg.get("rtol", 0.05)
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not 0 <= rtol < 1:
        raise ImportValidationError(where, None, "rtol", f"must be a number in [0, 1), got {rtol!r}")
    return TIME_UNITS[unit], float(rtol)


@dataclass
class ModalitySpec:
    """Which columns (or arrays, or message fields) make one modality, and at which rate."""

    name: str
    columns: list[str]
    ch_names: list[str]
    sfreq: float | None = None
    units: list[str] | None = None
    sensor: str = ""
    time: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def _str_list(value: Any, where: str, key: str) -> list[str]:
    if isinstance(value, str):
        return [value]
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, (str, int)) for v in value):
        raise ImportValidationError(where, None, key, f"expected a list of names, got {value!r}")
    return [str(v) for v in value]


def _positive(value: Any, where: str, key: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = float("nan")
    if isinstance(value, bool) or not np.isfinite(number) or number <= 0:
        raise ImportValidationError(where, None, key, f"must be a positive number of Hz, got {value!r}")
    return number


def parse_modalities(
    raw: Any,
    where: str,
    *,
    default_sfreq: Any = None,
    column_key: str = "columns",
    extra_keys: Sequence[str] = (),
) -> list[ModalitySpec]:
    """Parse ``{modality: [columns]}`` or ``{modality: {columns: [...], sfreq: ..., ...}}``."""
    if not isinstance(raw, Mapping) or not raw:
        raise ImportValidationError(where, None, "modalities", "give at least one modality: {name: [columns]}")
    allowed = {column_key, "ch_names", "sfreq", "units", "sensor", "time", *extra_keys}
    specs: list[ModalitySpec] = []
    seen_columns: dict[str, str] = {}
    for name, body in raw.items():
        key = f"modalities.{name}"
        if not isinstance(name, str) or not name or "/" in name:
            raise ImportValidationError(where, None, key, "modality names must be non-empty and contain no '/'")
        if not isinstance(body, Mapping):
            body = {column_key: body}
        unknown = sorted(set(body) - allowed)
        if unknown:
            raise ImportValidationError(where, None, f"{key}.{unknown[0]}", f"unknown key; allowed: {sorted(allowed)}")
        if column_key not in body:
            raise ImportValidationError(where, None, key, f"missing {column_key!r}")
        columns = _str_list(body[column_key], where, f"{key}.{column_key}")
        if not columns or len(set(columns)) != len(columns):
            raise ImportValidationError(where, None, f"{key}.{column_key}", "needs distinct, non-empty names")
        for c in columns:
            if c in seen_columns:
                raise ImportValidationError(
                    where, None, f"{key}.{column_key}", f"{c!r} is already a channel of {seen_columns[c]!r}"
                )
            seen_columns[c] = name
        ch_names = _str_list(body.get("ch_names", columns), where, f"{key}.ch_names")
        units = _str_list(body["units"], where, f"{key}.units") if "units" in body else None
        for what, values in (("ch_names", ch_names), ("units", units)):
            if values is not None and len(values) != len(columns):
                raise ImportValidationError(
                    where, None, f"{key}.{what}", f"{len(values)} {what} for {len(columns)} {column_key}"
                )
        sfreq = body.get("sfreq", default_sfreq)
        sfreq = None if sfreq is None else _positive(sfreq, where, f"{key}.sfreq")
        time = body.get("time")
        if time is not None and not isinstance(time, str):
            raise ImportValidationError(where, None, f"{key}.time", f"expected a column name, got {time!r}")
        specs.append(
            ModalitySpec(
                name=name,
                columns=columns,
                ch_names=ch_names,
                sfreq=sfreq,
                units=units,
                sensor=str(body.get("sensor", "")),
                time=time,
                extra={k: body[k] for k in extra_keys if k in body},
            )
        )
    return specs


# -- values -------------------------------------------------------------------------------------
def to_float(values: np.ndarray, file: str, rows: np.ndarray, fld: str) -> np.ndarray:
    """Numbers from a column of text or numbers; empty cells become NaN, other text is an error."""
    values = np.asarray(values)
    if values.dtype.kind in "fiub":
        return values.astype(np.float64)
    if values.dtype.kind not in "OUS":
        raise ImportValidationError(file, None, fld, f"values of type {values.dtype} are not numbers")
    if values.dtype.kind == "O":
        try:  # fast path: every cell is a number (Python's float(), so exact)
            return values.astype(np.float64)
        except (TypeError, ValueError, OverflowError):
            pass  # find and name the bad cell below
    out = np.empty(len(values), dtype=np.float64)
    for i, v in enumerate(values.tolist()):
        if v is None or (isinstance(v, str) and not v.strip()):
            out[i] = np.nan
            continue
        if not isinstance(v, (str, int, float, np.number, np.bool_)):
            raise ImportValidationError(file, rows[i], fld, f"not a number: {v!r}")
        try:
            out[i] = float(v)
        except (TypeError, ValueError, OverflowError):
            raise ImportValidationError(file, rows[i], fld, f"not a number: {str(v)[:40]!r}") from None
    return out


def check_finite(values: np.ndarray, file: str, rows: np.ndarray, fld: str) -> None:
    """Refuse NaN, inf and empty cells, naming the first run of them."""
    bad = ~np.isfinite(values)
    if not bad.any():
        return
    start = int(np.argmax(bad))
    end = start
    while end + 1 < len(bad) and bad[end + 1]:
        end += 1
    what = "NaN, inf or empty value" if end == start else f"run of {end - start + 1} NaN, inf or empty values"
    tail = f" through row {rows[end]}" if end > start else ""
    raise ImportValidationError(file, rows[start], fld, f"{what}{tail} ({int(bad.sum())} in this channel)")


def _runs(d: np.ndarray, rtol: float, max_runs: int = 5) -> list[tuple[int, int]]:
    """Split intervals into runs of (nearly) equal length: ``[(start, stop), ...]``.

    Stops early once there are more than ``max_runs`` runs (the caller then calls it irregular).
    """
    runs = []
    start = 0
    ref = d[0]
    for k in np.flatnonzero(np.abs(np.diff(d)) > 0) + 1:  # only where the interval changes at all
        if abs(d[k] - ref) > rtol * ref:
            runs.append((start, int(k)))
            if len(runs) > max_runs:
                return runs
            start, ref = int(k), d[k]
    runs.append((start, len(d)))
    return runs


def check_timestamps(t: np.ndarray, file: str, rows: np.ndarray, fld: str, rtol: float) -> float | None:
    """Check that ``t`` (seconds) is strictly increasing and regular; return its rate in Hz.

    Intervals may differ from the median by ``rtol`` (relative). A series made of a few long runs
    at different rates is reported as mixed sampling rates; anything else as irregular. Returns
    ``None`` for fewer than two samples.
    """
    check_finite(t, file, rows, fld)
    if len(t) < 2:
        return None
    d = np.diff(t)
    back = np.flatnonzero(d <= 0)
    if back.size:
        i = int(back[0]) + 1
        return _raise(file, rows[i], fld, f"non-monotonic timestamps: {t[i]!r} follows {t[i - 1]!r}")
    m = float(np.median(d))
    off = np.abs(d - m) > rtol * m
    if off.any():
        runs = _runs(d, rtol)
        if 2 <= len(runs) <= 5 and all(b - a >= 3 for a, b in runs):
            parts = ", ".join(f"{1.0 / float(np.median(d[a:b])):.6g} Hz (rows {rows[a]}-{rows[b]})" for a, b in runs)
            return _raise(file, rows[runs[1][0]], fld, f"mixed sampling rates inside one channel: {parts}")
        k = int(np.argmax(off))
        return _raise(
            file,
            rows[k + 1],
            fld,
            f"irregular timestamps: interval of {d[k]:.6g} s where the median is {m:.6g} s (tolerance {rtol:g})",
        )
    sfreq = float(f"{1.0 / m:.9g}")
    if not np.isfinite(sfreq) or sfreq <= 0:
        return _raise(file, rows[0], fld, f"timestamps {m:g} s apart give no usable sampling rate")
    return sfreq


def _raise(file: str, row: int, fld: str, reason: str) -> Any:
    raise ImportValidationError(file, row, fld, reason)


def resolve_sfreq(
    spec: ModalitySpec, t_sfreq: float | None, file: str, row: int | None, fld: str, rtol: float
) -> float:
    """The rate of a signal: the mapping's, checked against the timestamps when both exist."""
    if spec.sfreq is not None:
        if t_sfreq is not None and abs(t_sfreq - spec.sfreq) > rtol * spec.sfreq:
            raise ImportValidationError(
                file,
                row,
                fld,
                f"mixed sampling rates: timestamps say {t_sfreq:g} Hz but modality {spec.name!r} is "
                f"declared at {spec.sfreq:g} Hz",
            )
        return spec.sfreq
    if t_sfreq is None:
        raise ImportValidationError(
            file, row, fld, f"modality {spec.name!r}: one sample cannot give a sampling rate; declare sfreq"
        )
    return t_sfreq


def meta_value(text: Any) -> Any:
    """A metadata value from text: an int or a float when it reads as one, else the text."""
    if not isinstance(text, str):
        if isinstance(text, (np.generic,)):
            text = text.item()
        if isinstance(text, float) and not np.isfinite(text):
            return str(text)
        return text
    if re.fullmatch(r"[+-]?\d{1,15}", text.strip()):
        return int(text)
    try:
        value = float(text)
    except ValueError:
        return text
    return value if np.isfinite(value) and text.strip() == text else text


# -- CSV text -----------------------------------------------------------------------------------
@dataclass
class TextTable:
    """A CSV file read as text: header, one string array per column, and the line of every row."""

    file: str
    header: list[str]
    columns: dict[str, np.ndarray]
    lines: np.ndarray

    def __len__(self) -> int:
        return len(self.lines)


def read_csv_text(path: str | Path, *, what: str = "file") -> TextTable:
    """Read a CSV file exactly as text; ragged rows, bad encodings and empty files are errors."""
    path = Path(path)
    file = str(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f)
            try:
                header = next(reader)
            except StopIteration:
                raise ImportValidationError(file, None, "", f"empty {what}: no header line") from None
            header = [h.strip() for h in header]
            if not any(header):
                raise ImportValidationError(file, 1, "", "empty header line")
            for i, h in enumerate(header):
                if not h:
                    raise ImportValidationError(file, 1, f"column {i + 1}", "a column has no name")
            dup = [h for h in header if header.count(h) > 1]
            if dup:
                raise ImportValidationError(file, 1, dup[0], "duplicate column name")
            rows: list[list[str]] = []
            lines: list[int] = []
            for row in reader:
                if not row:  # blank line
                    continue
                if len(row) != len(header):
                    raise ImportValidationError(
                        file, reader.line_num, "", f"{len(row)} fields where the header has {len(header)}"
                    )
                rows.append(row)
                lines.append(reader.line_num)
    except (UnicodeDecodeError, csv.Error) as err:
        raise ImportValidationError(file, None, "", f"not a readable UTF-8 CSV file ({err})") from None
    except OSError as err:
        raise ImportValidationError(file, None, "", f"cannot read the file ({err})") from None
    if rows:
        matrix = np.array(rows, dtype=object)
        columns = {h: matrix[:, j] for j, h in enumerate(header)}
    else:
        columns = {h: np.array([], dtype=object) for h in header}
    return TextTable(file, header, columns, np.asarray(lines, dtype=np.int64))


# -- building signals ---------------------------------------------------------------------------
def check_columns(
    present: Iterable[str], expected: Iterable[str], allowed_extra: Iterable[str], file: str, row: int | None = 1
) -> None:
    """Missing mapped columns and unmapped columns (not listed in ``ignore``) are errors."""
    present = list(present)
    for c in expected:
        if c not in present:
            raise ImportValidationError(file, row, c, "missing channel: this column is in the mapping but not the file")
    known = set(expected) | set(allowed_extra)
    for c in present:
        if c not in known:
            raise ImportValidationError(file, row, c, "unknown column: map it to a modality or list it under 'ignore'")


def signals_from_columns(
    columns: Mapping[str, np.ndarray],
    rows: np.ndarray,
    specs: Sequence[ModalitySpec],
    *,
    time: str | None,
    time_scale: float,
    file: str,
    rtol: float,
) -> dict[str, Signal]:
    """One Signal per modality from columns of one EP segment (all columns share ``rows``)."""
    if len(rows) == 0:
        raise ImportValidationError(file, None, "", "empty: no samples")
    shared_sfreq = None
    if time is not None:
        t = to_float(columns[time], file, rows, time) * time_scale
        shared_sfreq = check_timestamps(t, file, rows, time, rtol)
    out: dict[str, Signal] = {}
    for spec in specs:
        t_sfreq = shared_sfreq
        tcol = spec.time or time
        if spec.time is not None and spec.time != time:
            t = to_float(columns[spec.time], file, rows, spec.time) * time_scale
            t_sfreq = check_timestamps(t, file, rows, spec.time, rtol)
        data = np.empty((len(spec.columns), len(rows)))
        for j, c in enumerate(spec.columns):
            data[j] = to_float(columns[c], file, rows, c)
            check_finite(data[j], file, rows, c)
        sfreq = resolve_sfreq(spec, t_sfreq, file, int(rows[0]), tcol or "sfreq", rtol)
        try:
            out[spec.name] = Signal(data, sfreq, spec.ch_names, spec.units, spec.sensor)
        except ValueError as err:
            raise ImportValidationError(file, None, spec.name, str(err)) from None
    return out


def segments(values: np.ndarray, rows: np.ndarray, file: str, fld: str) -> list[tuple[str, np.ndarray]]:
    """Split rows into contiguous runs of one EP name; an EP that comes back later is an error."""
    out: list[tuple[str, np.ndarray]] = []
    where: dict[str, int] = {}
    start = 0
    names = [str(v).strip() for v in values.tolist()]
    for i in range(1, len(names) + 1):
        if i < len(names) and names[i] == names[start]:
            continue
        name = names[start]
        if not name:
            raise ImportValidationError(file, rows[start], fld, "empty EP name")
        if name in where:
            raise ImportValidationError(
                file, rows[start], fld, f"EP {name!r} comes back after another EP (first seen at row {where[name]})"
            )
        where[name] = int(rows[start])
        out.append((name, np.arange(start, i)))
        start = i
    return out


# -- trials from pieces -------------------------------------------------------------------------
@dataclass
class Piece:
    """Part of a trial read from one source: some EPs of one trial, plus its object and metadata."""

    file: str
    trial_id: str
    object_id: str
    signals: dict[str, dict[str, Signal]]
    meta: dict[str, Any]
    row: int | None = None


def assemble(pieces: Sequence[Piece], failed: Mapping[str, str], collector: Collector) -> list[Trial]:
    """Merge pieces into trials (by trial id) and check that they agree.

    ``failed`` maps trial ids whose other pieces already failed to the file that failed; the pieces
    of those trials are skipped too and reported, so no part of a trial disappears unseen.
    """
    by_trial: dict[str, list[Piece]] = {}
    for p in pieces:
        by_trial.setdefault(p.trial_id, []).append(p)
    trials: list[Trial] = []
    for trial_id, parts in by_trial.items():
        if trial_id in failed:
            for p in parts:
                collector.problem(
                    ImportValidationError(p.file, p.row, "", f"skipped with trial {trial_id!r}: {failed[trial_id]}"),
                    trial_id,
                    p.object_id,
                )
            continue
        try:
            trials.append(_merge(trial_id, parts))
        except ImportValidationError as err:
            collector.problem(err, trial_id, parts[0].object_id)
            for p in parts:
                if (p.file, p.row) != (err.file, err.row):
                    collector.problem(
                        ImportValidationError(p.file, p.row, "", f"skipped with trial {trial_id!r}: {err}"),
                        trial_id,
                        p.object_id,
                    )
    return trials


def _merge(trial_id: str, parts: Sequence[Piece]) -> Trial:
    first = parts[0]
    signals: dict[str, dict[str, Signal]] = {}
    meta = dict(first.meta)
    sources = []
    for p in parts:
        if p.object_id != first.object_id:
            raise ImportValidationError(
                p.file, p.row, "object", f"trial {trial_id!r} is of object {first.object_id!r} in {first.file}"
            )
        for key, value in p.meta.items():
            if key in meta and meta[key] != value:
                raise ImportValidationError(
                    p.file, p.row, key, f"trial {trial_id!r} has {key}={meta[key]!r} in {first.file}, {value!r} here"
                )
            meta[key] = value
        for ep, mods in p.signals.items():
            if ep in signals:
                raise ImportValidationError(p.file, p.row, "ep", f"trial {trial_id!r} has EP {ep!r} twice")
            signals[ep] = mods
        if p.file not in sources:
            sources.append(p.file)
    meta.setdefault("source", ";".join(Path(s).name for s in sources))
    try:
        return Trial(signals, trial_id=trial_id, object_id=first.object_id, meta=meta)
    except (ValueError, TypeError) as err:
        raise ImportValidationError(first.file, first.row, "", str(err)) from None


def run_piece(
    collector: Collector,
    failed: dict[str, str],
    file: str,
    build: Callable[[], list[Piece]],
    trial_id: str = "",
    object_id: str = "",
) -> list[Piece]:
    """Call ``build``; in skip mode a failure is recorded and its trial marked failed."""
    try:
        return build()
    except ImportValidationError as err:
        collector.problem(err, trial_id, object_id)
        if trial_id:
            failed[trial_id] = str(err)
        return []


def import_trials(
    jobs: Iterable[tuple[str, str, str, Callable[[], list[Piece]]]],
    collector: Collector,
    label_spec: LabelSpec | None,
    *,
    source: str,
    importer: str,
    keep_source: bool = True,
) -> tuple[TrialSet, ImportReport]:
    """Run every job ``(file, trial id, object id, read)``, merge the pieces into trials, join the labels.

    Without ``keep_source`` the trials get no ``source`` metadata (for importers of one table).
    """
    pieces: list[Piece] = []
    failed: dict[str, str] = {}
    for file, trial_id, object_id, read in jobs:
        pieces.extend(run_piece(collector, failed, file, read, trial_id, object_id))
    trials = assemble(pieces, failed, collector)
    if not keep_source:
        for t in trials:
            t.meta.pop("source", None)
    provenance = {"source": source, "importer": importer}
    return finish(trials, label_spec, collector, provenance=provenance), collector.report


# -- labels -------------------------------------------------------------------------------------
@dataclass
class LabelSpec:
    """Where the object labels are: a CSV keyed by object, its single- and multi-label columns."""

    file: str
    object_column: str = "object_id"
    columns: list[str] | None = None
    multilabels: dict[str, Any] = field(default_factory=dict)


def parse_label_spec(
    labels: str | Path | Mapping[str, Any] | None,
    where: str,
    *,
    object_column: str | None = None,
    columns: Sequence[str] | None = None,
    multilabels: Mapping[str, Any] | None = None,
    base: Path | None = None,
) -> LabelSpec | None:
    """``labels`` is a path or ``{file, object_column, columns, multilabels}`` (a mapping's ``labels:``)."""
    if labels is None:
        if columns is not None or multilabels is not None:
            raise ImportValidationError(where, None, "labels", "label columns given but no labels file")
        return None
    body: dict[str, Any] = {"file": labels} if isinstance(labels, (str, Path)) else dict(labels)
    allowed = {"file", "object_column", "columns", "multilabels"}
    unknown = sorted(set(body) - allowed)
    if unknown:
        raise ImportValidationError(where, None, f"labels.{unknown[0]}", f"unknown key; allowed: {sorted(allowed)}")
    if "file" not in body:
        raise ImportValidationError(where, None, "labels.file", "missing: the labels CSV")
    file = Path(body["file"])
    if base is not None and not file.is_absolute() and not file.exists():
        file = base / file
    spec = LabelSpec(str(file), str(object_column or body.get("object_column", "object_id")))
    cols = columns if columns is not None else body.get("columns")
    spec.columns = None if cols is None else _str_list(cols, where, "labels.columns")
    multi = multilabels if multilabels is not None else body.get("multilabels", {})
    if not isinstance(multi, Mapping):
        raise ImportValidationError(where, None, "labels.multilabels", "expected {task: [columns]} or {task: column}")
    for task, value in multi.items():
        if isinstance(value, Mapping):
            if set(value) - {"column", "sep"} or "column" not in value:
                raise ImportValidationError(
                    where, None, f"labels.multilabels.{task}", "expected {column: NAME, sep: ';'}"
                )
            spec.multilabels[str(task)] = {"column": str(value["column"]), "sep": str(value.get("sep", ";"))}
        else:
            spec.multilabels[str(task)] = _str_list(value, where, f"labels.multilabels.{task}")
    return spec


def labels_option(
    cfg: Mapping[str, Any],
    where: str,
    labels: str | Path | Mapping[str, Any] | None,
    label_columns: Sequence[str] | None,
    multilabels: Mapping[str, Any] | None,
    object_id_column: str | None,
    base: Path,
) -> LabelSpec | None:
    """The labels of the importers' keywords, else the mapping's ``labels``; relative paths are below ``base``."""
    return parse_label_spec(
        labels if labels is not None else cfg.get("labels"),
        where,
        object_column=object_id_column,
        columns=label_columns,
        multilabels=multilabels,
        base=base,
    )


def _label_values(values: np.ndarray) -> pd.Series:
    """A label column: numbers if every non-empty cell reads as one, else text; empty = missing."""
    cells = [None if not str(v).strip() else str(v).strip() for v in values.tolist()]
    numbers = [meta_value(c) if c is not None else None for c in cells]
    if all(c is None or isinstance(n, (int, float)) for c, n in zip(cells, numbers)):
        if all(n is None or isinstance(n, int) for n in numbers) and any(n is not None for n in numbers):
            if all(n is not None for n in numbers):
                return pd.Series(numbers, dtype=np.int64)
            return pd.Series([np.nan if n is None else float(n) for n in numbers], dtype=float)
        if any(n is not None for n in numbers):
            return pd.Series([np.nan if n is None else float(n) for n in numbers], dtype=float)
    return pd.Series(cells, dtype=object)


def read_labels(spec: LabelSpec, collector: Collector) -> tuple[pd.DataFrame, dict[str, pd.DataFrame], np.ndarray]:
    """Read the labels CSV: the objects table, the multi-label tables, and the line of each object."""
    table = read_csv_text(spec.file, what="labels file")
    file = table.file
    if spec.object_column not in table.columns:
        raise ImportValidationError(file, 1, spec.object_column, f"no object column; columns are {table.header}")
    multi_cols: list[str] = []
    for value in spec.multilabels.values():
        multi_cols.extend(value if isinstance(value, list) else [value["column"]])
    single = spec.columns
    if single is None:
        single = [c for c in table.header if c != spec.object_column and c not in multi_cols]
    for c in [*single, *multi_cols]:
        if c not in table.columns:
            raise ImportValidationError(
                file, 1, c, f"label column missing from the labels file; columns are {table.header}"
            )
    check_columns(table.header, [spec.object_column, *single, *multi_cols], [], file)

    ids = [str(v).strip() for v in table.columns[spec.object_column].tolist()]
    keep = np.ones(len(ids), dtype=bool)
    seen: dict[str, int] = {}
    for i, oid in enumerate(ids):
        line = int(table.lines[i])
        if not oid:
            keep[i] = False
            collector.problem(ImportValidationError(file, line, spec.object_column, "empty object id"))
        elif oid in seen:
            keep[i] = False
            collector.problem(
                ImportValidationError(
                    file, line, spec.object_column, f"duplicate object id (first at row {seen[oid]})"
                ),
                object_id=oid,
            )
        else:
            seen[oid] = line
    label_names: dict[str, list[str]] = {}
    parsed: dict[str, np.ndarray] = {}
    for task, value in spec.multilabels.items():
        if isinstance(value, list):
            mat = np.zeros((len(ids), len(value)), dtype=np.int8)
            for j, c in enumerate(value):
                for i, cell in enumerate(table.columns[c].tolist()):
                    text = str(cell).strip()
                    if text in ("0", "1", "0.0", "1.0"):
                        mat[i, j] = int(float(text))
                    elif keep[i]:
                        keep[i] = False
                        collector.problem(
                            ImportValidationError(
                                file, int(table.lines[i]), c, f"multi-label values must be 0 or 1, got {text!r}"
                            ),
                            object_id=ids[i],
                        )
            parsed[task] = mat
            names = value
        else:
            sets = [
                [s.strip() for s in str(cell).split(value["sep"]) if s.strip()]
                for cell in table.columns[value["column"]].tolist()
            ]
            names = sorted({s for row in sets for s in row})
            mat = np.zeros((len(ids), len(names)), dtype=np.int8)
            for i, row in enumerate(sets):
                for s in row:
                    mat[i, names.index(s)] = 1
            parsed[task] = mat
        label_names[task] = names
    index = pd.Index([ids[i] for i in np.flatnonzero(keep)], name="object_id")
    objects = pd.DataFrame({c: _label_values(table.columns[c][keep]).to_numpy() for c in single}, index=index)
    multi = {task: pd.DataFrame(mat[keep], index=index, columns=label_names[task]) for task, mat in parsed.items()}
    return objects, multi, table.lines[keep]


def finish(
    trials: list[Trial],
    label_spec: LabelSpec | None,
    collector: Collector,
    *,
    provenance: Mapping[str, str],
) -> TrialSet:
    """Join labels to the trials (labels for objects without trials are a problem) and build the set."""
    objects = None
    multi: dict[str, pd.DataFrame] = {}
    if label_spec is not None:
        objects, multi, lines = read_labels(label_spec, collector)
        present = {t.object_id for t in trials}
        failed_objects = {s.object_id for s in collector.report.skipped if s.object_id and s.trial_id}
        orphan = [o for o in objects.index if o not in present]
        for o in orphan:
            line = int(lines[list(objects.index).index(o)])
            reason = "labels for an object that has no trials"
            if o in failed_objects:
                reason += " (all its trials were skipped)"
            collector.problem(ImportValidationError(label_spec.file, line, label_spec.object_column, reason), "", o)
        if orphan:
            objects = objects.drop(index=orphan)
            multi = {k: v.drop(index=[o for o in orphan if o in v.index]) for k, v in multi.items()}
    trialset = TrialSet(trials, objects=objects, multilabels=multi, provenance=provenance)
    collector.report.n_trials = len(trialset)
    if collector.report.skipped:
        logger.warning(
            "import of %s: %d trials imported, %d trials and %d items skipped (see the import report)",
            collector.report.source,
            len(trialset),
            len(collector.report.skipped_trials),
            len(collector.report.skipped),
        )
    return trialset


# -- file names ---------------------------------------------------------------------------------
def compile_pattern(pattern: str | None, where: str) -> re.Pattern[str] | None:
    if pattern is None:
        return None
    try:
        return re.compile(pattern)
    except re.error as err:
        raise ImportValidationError(where, None, "pattern", f"not a regular expression: {err}") from None


def info_from_name(name: str, pattern: re.Pattern[str] | None, file: str) -> dict[str, str]:
    """Named groups of ``pattern`` matched against a file name (``trial``, ``object``, ``ep``, meta)."""
    if pattern is None:
        return {}
    m = pattern.fullmatch(name)
    if m is None:
        raise ImportValidationError(file, None, "pattern", f"file name {name!r} does not match {pattern.pattern!r}")
    return {k: v for k, v in m.groupdict().items() if v is not None}
