"""From cells to checked values: numbers, finite channels, regular timestamps and their rate, metadata."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any

import numpy as np

from ._import_errors import ImportValidationError

if TYPE_CHECKING:
    from ._import_mapping import ModalitySpec


#: The numbers a cell may hold: ASCII digits with an optional sign, decimal point and exponent
#: (``-1.5``, ``2e-3``, ``.5``), or ``nan`` / ``inf`` / ``infinity`` in any case (refused later as
#: non-finite, with their row); optional ASCII spaces around. Not accepted, although Python's ``float()``
#: takes them: ``1_000``, non-ASCII digits (Arabic-Indic, full-width), non-breaking or other Unicode
#: spaces, tabs and newlines.
NUMBER = re.compile(r" *[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)? *| *[+-]?(?i:nan|inf|infinity) *")
_INT = re.compile(r" *[+-]?[0-9]{1,15} *")
#: Characters Python's ``float()`` reads that :data:`NUMBER` refuses (besides non-ASCII ones).
_LAX = ("_", "\t", "\n", "\r", "\x0b", "\x0c")
#: The highest sampling rate accepted, declared or read from timestamps (Hz).
MAX_SFREQ = 1e9


def parse_number(text: str) -> float | None:
    """``text`` as a float if it is a number by :data:`NUMBER` (ASCII only), else ``None``."""
    if NUMBER.fullmatch(text) is None:
        return None
    return float(text)


def _strict_text(cells: list) -> bool:
    """Whether every cell is text with nothing Python's ``float()`` accepts beyond :data:`NUMBER`."""
    if not all(type(c) is str for c in cells):
        return False
    joined = "\x00".join(cells)
    return joined.isascii() and not any(c in joined for c in _LAX)


def to_float(values: np.ndarray, file: str, rows: np.ndarray, fld: str) -> np.ndarray:
    """Numbers from a column of text or numbers; empty cells become NaN, other text is an error.

    Text must be a number as :data:`NUMBER` defines it (ASCII digits only); a vector (a list in a
    cell) is an error naming its row.
    """
    values = np.asarray(values)
    if values.ndim != 1:
        raise ImportValidationError(file, None, fld, f"expected one number per row, got values of shape {values.shape}")
    if values.dtype.kind in "fiub":
        return values.astype(np.float64)
    if values.dtype.kind not in "OUS":
        raise ImportValidationError(file, None, fld, f"values of type {values.dtype} are not numbers")
    cells = values.tolist()
    if values.dtype.kind == "O" and _strict_text(cells):
        try:  # fast path: every cell is plain ASCII text that float() reads exactly
            return values.astype(np.float64)
        except (TypeError, ValueError, OverflowError):
            pass  # find and name the bad cell below
    out = np.empty(len(values), dtype=np.float64)
    for i, v in enumerate(cells):
        if isinstance(v, bytes):
            v = v.decode("ascii", errors="replace")
        if v is None or (isinstance(v, str) and not v.strip(" ")):
            out[i] = np.nan
            continue
        if isinstance(v, str):
            number = parse_number(v)
            if number is None:
                raise ImportValidationError(file, rows[i], fld, f"not a number: {v[:40]!r}")
            out[i] = number
            continue
        if not isinstance(v, (int, float, np.number, np.bool_)) or isinstance(v, np.complexfloating):
            raise ImportValidationError(file, rows[i], fld, f"not a number: {str(v)[:40]!r}")
        try:
            out[i] = float(v)
        except (TypeError, ValueError, OverflowError):
            raise ImportValidationError(file, rows[i], fld, f"not a number: {str(v)[:40]!r}") from None
    return out


def _num(x: float) -> str:
    """A timestamp in a message: a plain number (``0.03``), not a NumPy repr."""
    return repr(float(x))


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
        if d[i - 1] == 0:
            return _raise(
                file,
                rows[i],
                fld,
                f"repeated timestamp: {_num(t[i])} again (as in row {rows[i - 1]}); need one per sample",
            )
        return _raise(file, rows[i], fld, f"non-monotonic timestamps: {_num(t[i])} follows {_num(t[i - 1])}")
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
    if not np.isfinite(sfreq) or sfreq <= 0 or sfreq > MAX_SFREQ:
        return _raise(
            file, rows[0], fld, f"timestamps {m:g} s apart give no usable sampling rate (at most {MAX_SFREQ:g} Hz)"
        )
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
    """A metadata value from text: an int or a float when it reads as one (:data:`NUMBER`), else the text."""
    if not isinstance(text, str):
        if isinstance(text, (np.generic,)):
            text = text.item()
        if isinstance(text, float) and not np.isfinite(text):
            return str(text)
        return text
    if _INT.fullmatch(text) and text.strip(" ") == text:
        return int(text)
    value = parse_number(text) if text.strip(" ") == text else None
    return value if value is not None and np.isfinite(value) else text
