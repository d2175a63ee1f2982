"""Signals from the columns of one table: EP segments, one checked :class:`~hapticlearn.Signal` per modality."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .._trial import Signal
from ._import_errors import ImportValidationError
from ._import_mapping import ModalitySpec
from ._import_values import check_finite, check_timestamps, resolve_sfreq, to_float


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
