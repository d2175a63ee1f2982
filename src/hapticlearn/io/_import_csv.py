"""Import a folder of CSV files, one per trial (or one per EP of a trial), described by an ImportSpec."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from .._trialset import TrialSet
from ..utils import progress
from ._import_assemble import Piece, import_trials
from ._import_errors import Collector, ImportReport, ImportValidationError
from ._import_files import compile_pattern, file_infos
from ._import_labels import labels_of
from ._import_mapping import ModalitySpec, check_columns, check_rates, parse_modalities
from ._import_sensors import fill_named
from ._import_signals import segments, signals_from_columns
from ._import_spec import ImportSpec, resolve_spec
from ._import_text import read_csv_text
from ._import_values import meta_value

__all__ = ["import_csv"]

#: The ImportSpec fields import_csv reads, besides those every importer reads.
CSV_OPTIONS = (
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
)


def _default_trial_id(path: Path, folder: Path) -> str:
    """The file's path below ``folder`` without its suffix (the stem for files directly inside)."""
    try:
        return path.relative_to(folder).with_suffix("").as_posix()
    except ValueError:
        return path.stem


def _read_one(
    path: Path, folder: Path, info: Mapping[str, str], spec: ImportSpec, modalities: Sequence[ModalitySpec]
) -> list[Piece]:
    """The one piece of a trial that a CSV file holds: its EPs, object and metadata."""
    file = str(path)
    table = read_csv_text(path)
    if len(table) == 0:
        raise ImportValidationError(file, None, "", "empty file: a header but no rows")
    expected = [c for m in modalities for c in m.columns]
    expected += [c for c in (spec.time, spec.ep_column, spec.object_column) if c is not None]
    for m in modalities:
        if m.time is not None and m.time not in expected:
            expected.append(m.time)
    check_columns(table.header, expected, spec.ignore, file)

    trial_id = info.get("trial") or _default_trial_id(path, folder)
    object_id = info.get("object") or spec.object
    oc = spec.object_column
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

    ec = spec.ep_column
    if ec is not None:
        parts = segments(table.columns[ec], table.lines, file, ec)
    else:
        ep = info.get("ep") or spec.ep
        if not ep:
            raise ImportValidationError(file, None, "ep", "no EP: give a pattern with (?P<ep>...), ep, or ep_column")
        parts = [(str(ep), np.arange(len(table)))]
    signals = {}
    for ep, idx in parts:
        cols = {c: table.columns[c][idx] for c in expected}
        signals[ep] = signals_from_columns(
            cols, table.lines[idx], modalities, time=spec.time, time_scale=spec.time_scale, file=file, rtol=spec.rtol
        )
    return [Piece(file, str(trial_id), str(object_id), signals, meta)]


def import_csv(
    folder: str | Path,
    spec: ImportSpec | Mapping[str, Any] | str | os.PathLike[str] | None = None,
    *,
    verbose: bool | None = None,
    **overrides: Any,
) -> tuple[TrialSet, ImportReport]:
    """Import a folder of CSV recordings into a :class:`~hapticlearn.TrialSet`.

    Each file holds one trial, or one EP of a trial (files that share a trial id are merged). The
    spec says which columns are which channels, where the EP and the object come from, and where
    the labels are.

    Parameters
    ----------
    folder : path
        The folder of CSV files.
    spec : ImportSpec, dict or path, optional
        The options, or a mapping (a dict, or a YAML/JSON file) read with
        :meth:`ImportSpec.from_mapping`. Relative ``labels`` and ``files_table`` paths are taken
        relative to ``folder``.
    verbose : bool, optional
        Show a progress bar.
    **overrides
        :class:`ImportSpec` fields that replace the spec's (``None`` leaves a field as it is).
        import_csv reads ``modalities``, ``time``, ``time_unit``, ``sfreq``, ``ep``, ``ep_column``,
        ``object``, ``object_column``, ``pattern``, ``files``, ``files_table`` and those every
        importer reads: ``ignore``, ``labels``, ``label_columns``, ``multilabels``,
        ``object_id_column``, ``rtol``, ``on_error``. A spec that sets any other field is refused.

    Returns
    -------
    trials : TrialSet
    report : ImportReport
        Files read, trials imported, and every skipped item (file, row, field, reason).

    Raises
    ------
    ImportValidationError
        Bad options (always), or bad data with ``on_error="raise"``.

    Notes
    -----
    The EP of a file is ``ep``, or each contiguous run of one value in ``ep_column``, or the ``ep``
    group of ``pattern`` (or the ``ep`` column of ``files_table``); the object likewise comes from
    ``object``, ``object_column`` (one value per file), ``pattern`` or ``files_table``. Without a
    ``trial`` group in ``pattern`` the file's path below ``folder``, without its suffix, is the trial id.

    Examples
    --------
    >>> trials, report = import_csv("recordings/", "mapping.yaml", on_error="skip")  # doctest: +SKIP
    >>> report.to_csv("skipped.csv")  # doctest: +SKIP
    """
    folder = Path(folder)
    spec = resolve_spec(spec, overrides, importer="import_csv", options=CSV_OPTIONS)
    if not folder.is_dir():
        raise ImportValidationError(folder, None, "", "not a folder")
    modalities = parse_modalities(spec.modalities, spec.origin, default_sfreq=spec.sfreq)
    modalities = fill_named(modalities, spec.origin, spec.time)
    check_rates(modalities, spec.time, spec.origin)
    label_spec = labels_of(spec, folder)

    collector = Collector(spec.on_error, ImportReport(str(folder)))
    pattern = compile_pattern(spec.pattern, spec.origin)
    infos = file_infos(folder, collector, pattern=pattern, files_table=spec.files_table, glob=spec.files)
    collector.report.n_files = len(infos)
    jobs = (
        (
            str(path),
            info.get("trial") or _default_trial_id(path, folder),
            info.get("object") or spec.object or "",
            partial(_read_one, path, folder, info, spec, modalities),
        )
        for path, info in progress(infos, desc="importing CSV files", verbose=verbose)
    )
    return import_trials(jobs, collector, label_spec, source=str(folder), importer="import_csv")
