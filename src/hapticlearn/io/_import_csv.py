"""Import a folder of CSV files, one per trial (or one per EP of a trial), described by a small mapping."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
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
    OnError,
    Piece,
    check_columns,
    check_options,
    compile_pattern,
    import_trials,
    info_from_name,
    labels_option,
    meta_value,
    parse_modalities,
    read_csv_text,
    read_options,
    segments,
    signals_from_columns,
)

__all__ = ["import_csv"]

CSV_KEYS = (
    "modalities",
    "time",
    "time_unit",
    "sfreq",
    "ep",
    "ep_column",
    "object",
    "object_column",
    "pattern",
    "files",
    "files_table",
    "ignore",
    "labels",
    "rtol",
)


def _file_infos(
    folder: Path,
    cfg: Mapping[str, Any],
    where: str,
    collector: Collector,
    discover: Callable[[Path], list[Path]] | None = None,
    what: str = "files",
) -> list[tuple[Path, dict]]:
    """The files to read, each with what its name or the files table says (trial, object, ep, meta)."""
    pattern = compile_pattern(cfg.get("pattern"), where)
    out: list[tuple[Path, dict]] = []
    if cfg.get("files_table") is not None:
        table_path = Path(cfg["files_table"])
        if not table_path.is_absolute() and not table_path.exists():
            table_path = folder / table_path
        table = read_csv_text(table_path, what="files table")
        if "file" not in table.columns:
            raise ImportValidationError(
                table.file, 1, "file", f"the files table needs a 'file' column; it has {table.header}"
            )
        for i, name in enumerate(table.columns["file"].tolist()):
            info = {c: str(table.columns[c][i]).strip() for c in table.header if c != "file"}
            info = {k: v for k, v in info.items() if v}
            path = folder / str(name).strip()
            if not path.exists():
                collector.problem(
                    ImportValidationError(table.file, int(table.lines[i]), "file", f"no such file {str(path)!r}"),
                    info.get("trial", ""),
                    info.get("object", ""),
                )
                continue
            if pattern is not None:
                try:
                    info = {**info_from_name(path.name, pattern, str(path)), **info}
                except ImportValidationError as err:
                    collector.problem(err)
                    continue
            out.append((path, info))
        return out
    if discover is None:
        glob = cfg.get("files", "*.csv")
        paths = sorted(p for p in folder.glob(glob) if p.is_file())
    else:
        glob, paths = "", discover(folder)
    if not paths:
        raise ImportValidationError(folder, None, "files", f"no {what} found" + (f" matching {glob!r}" if glob else ""))
    for path in paths:
        try:
            out.append((path, info_from_name(path.name, pattern, str(path))))
        except ImportValidationError as err:
            collector.problem(err)
    return out


def _default_trial_id(path: Path, folder: Path) -> str:
    """The file's path below ``folder`` without its suffix (the stem for files directly inside)."""
    try:
        return path.relative_to(folder).with_suffix("").as_posix()
    except ValueError:
        return path.stem


def _read_one(
    path: Path,
    folder: Path,
    info: Mapping[str, str],
    cfg: Mapping[str, Any],
    specs: Sequence,
    *,
    scale: float,
    rtol: float,
) -> list[Piece]:
    file = str(path)
    table = read_csv_text(path)
    if len(table) == 0:
        raise ImportValidationError(file, None, "", "empty file: a header but no rows")
    time = cfg.get("time")
    expected = [c for s in specs for c in s.columns]
    extra = [*(cfg.get("ignore") or [])]
    for key in ("time", "ep_column", "object_column"):
        if cfg.get(key) is not None:
            expected.append(cfg[key])
    for s in specs:
        if s.time is not None and s.time not in expected:
            expected.append(s.time)
    check_columns(table.header, expected, extra, file)

    trial_id = info.get("trial") or _default_trial_id(path, folder)
    object_id = info.get("object") or cfg.get("object")
    oc = cfg.get("object_column")
    if oc is not None:
        values = {str(v).strip() for v in table.columns[oc].tolist()}
        if len(values) != 1 or "" in values:
            raise ImportValidationError(
                file,
                int(table.lines[0]),
                oc,
                f"the object must be one non-empty value per file, got {sorted(values)[:5]}",
            )
        object_id = values.pop()
    if not object_id:
        raise ImportValidationError(
            file, None, "object", "no object: give a pattern with (?P<object>...), object, or object_column"
        )
    meta = {k: meta_value(v) for k, v in info.items() if k not in ("trial", "object", "ep")}

    ec = cfg.get("ep_column")
    if ec is not None:
        parts = segments(table.columns[ec], table.lines, file, ec)
    else:
        ep = info.get("ep") or cfg.get("ep")
        if not ep:
            raise ImportValidationError(file, None, "ep", "no EP: give a pattern with (?P<ep>...), ep, or ep_column")
        parts = [(str(ep), np.arange(len(table)))]
    signals = {}
    for ep, idx in parts:
        cols = {c: table.columns[c][idx] for c in expected}
        signals[ep] = signals_from_columns(
            cols, table.lines[idx], specs, time=time, time_scale=scale, file=file, rtol=rtol
        )
    return [Piece(file, str(trial_id), str(object_id), signals, meta)]


def import_csv(
    folder: str | Path,
    mapping: str | Path | Mapping[str, Any] | None = None,
    *,
    modalities: Mapping[str, Any] | None = None,
    time: str | None = None,
    time_unit: str | None = None,
    sfreq: float | None = None,
    ep: str | None = None,
    ep_column: str | None = None,
    object: str | None = None,
    object_column: str | None = None,
    pattern: str | None = None,
    files: str | None = None,
    files_table: str | Path | None = None,
    ignore: Sequence[str] | None = None,
    labels: str | Path | Mapping[str, Any] | None = None,
    label_columns: Sequence[str] | None = None,
    multilabels: Mapping[str, Any] | None = None,
    object_id_column: str | None = None,
    rtol: float | None = None,
    on_error: OnError = "raise",
    verbose: bool | None = None,
) -> tuple[TrialSet, ImportReport]:
    """Import a folder of CSV recordings into a :class:`~hapticlearn.TrialSet`.

    Each file holds one trial, or one EP of a trial (files that share a trial id are merged). A
    mapping (a dict, or a YAML/JSON file with the same keys as the keyword options below) says
    which columns are which channels; keywords override it.

    Parameters
    ----------
    folder : path
        The folder of CSV files.
    mapping : path or dict, optional
        YAML/JSON file or dict with any of the keys below (``labels`` may be a sub-table with
        ``file``, ``object_column``, ``columns``, ``multilabels``). Relative paths in it are
        taken relative to ``folder``.
    modalities : dict
        ``{modality: [columns]}`` or ``{modality: {columns, ch_names, units, sensor, sfreq, time}}``.
    time : str, optional
        Column of timestamps shared by all modalities (in ``time_unit``: ``s``, ``ms``, ``us``,
        ``ns``). The sampling rate comes from it, or is checked against ``sfreq`` when both exist.
    sfreq : float, optional
        Sampling rate in Hz of every modality without its own ``sfreq``.
    ep, ep_column : str, optional
        The EP of every file, or a column whose contiguous runs of one value are the EPs.
        Otherwise the ``ep`` group of ``pattern`` (or the ``ep`` column of ``files_table``).
    object, object_column : str, optional
        The object of every file, or a column holding it (one value per file). Otherwise the
        ``object`` group of ``pattern`` or the ``object`` column of ``files_table``.
    pattern : str, optional
        Regular expression matched against each file name. Named groups ``trial``, ``object`` and
        ``ep`` set those; other named groups become trial metadata. Without a ``trial`` group the
        file stem is the trial id.
    files : str, default="*.csv"
        Glob of the files to read.
    files_table : path, optional
        CSV with a ``file`` column (names relative to ``folder``) and any of ``trial``,
        ``object``, ``ep`` and metadata columns; replaces ``files``.
    ignore : list of str, optional
        Columns that may be present and are not imported. Any other unmapped column is an error.
    labels : path or dict, optional
        A labels CSV keyed by object (column ``object_id`` unless ``object_id_column``).
        ``label_columns`` are its single-label columns (default: all others but the multi-label
        ones); ``multilabels`` maps a task to a list of 0/1 columns or to ``{column, sep}``, a
        column of separated label names.
    rtol : float, default=0.05
        Relative tolerance on the intervals between timestamps.
    on_error : {"raise", "skip"}, default="raise"
        ``"raise"`` stops at the first problem. ``"skip"`` leaves out every trial with a problem
        (and label rows of objects left without trials) and lists each in the report.

    Returns
    -------
    trials : TrialSet
    report : ImportReport
        Files read, trials imported, and every skipped item (file, row, field, reason).

    Raises
    ------
    ImportValidationError
        Bad mapping (always), or bad data with ``on_error="raise"``.

    Examples
    --------
    >>> trials, report = import_csv("recordings/", "mapping.yaml", on_error="skip")  # doctest: +SKIP
    >>> report.to_csv("skipped.csv")  # doctest: +SKIP
    """
    folder = Path(folder)
    cfg, where = read_options(
        mapping,
        CSV_KEYS,
        modalities=modalities,
        time=time,
        time_unit=time_unit,
        sfreq=sfreq,
        ep=ep,
        ep_column=ep_column,
        object=object,
        object_column=object_column,
        pattern=pattern,
        files=files,
        files_table=files_table,
        ignore=ignore,
        rtol=rtol,
    )
    if not folder.is_dir():
        raise ImportValidationError(folder, None, "", "not a folder")
    specs = parse_modalities(cfg.get("modalities"), where, default_sfreq=cfg.get("sfreq"))
    scale, tol = check_options(cfg, where, specs)
    label_spec = labels_option(cfg, where, labels, label_columns, multilabels, object_id_column, folder)

    collector = Collector(on_error, ImportReport(str(folder)))
    infos = _file_infos(folder, cfg, where, collector)
    collector.report.n_files = len(infos)
    jobs = (
        (
            str(path),
            info.get("trial") or _default_trial_id(path, folder),
            info.get("object") or cfg.get("object") or "",
            partial(_read_one, path, folder, info, cfg, specs, scale=scale, rtol=tol),
        )
        for path, info in progress(infos, desc="importing CSV files", verbose=verbose)
    )
    return import_trials(jobs, collector, label_spec, source=str(folder), importer="import_csv")
