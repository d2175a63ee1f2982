"""The mapping: reading it, and checking its modalities and column names against what a file holds."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._import_errors import ImportValidationError
from ._import_values import MAX_SFREQ, parse_number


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
            from ..utils._yaml import ConfigError, load_yaml

            try:
                data = load_yaml(path, text=text)  # plain data only, alias budget, one-line errors
            except ConfigError as err:
                raise ImportValidationError(path, None, "", f"cannot parse the mapping: {err}") from None
    except ImportValidationError:
        raise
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
    ch_names_given: bool = False


def str_list(value: Any, where: str, key: str) -> list[str]:
    """A list of names from a name or a list of names (numbers read as text); anything else is an error."""
    if isinstance(value, str):
        return [value]
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, (str, int)) for v in value):
        raise ImportValidationError(where, None, key, f"expected a list of names, got {value!r}")
    return [str(v) for v in value]


def positive(value: Any, where: str, key: str) -> float:
    """A sampling rate in Hz: a finite number in (0, :data:`MAX_SFREQ`] (an int, a float or a number as text)."""
    number = float("nan")
    if isinstance(value, str):
        number = parse_number(value) or float("nan")
    elif isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_)):
        try:
            number = float(value)
        except OverflowError:  # an int of hundreds of digits
            number = float("inf")
    if not np.isfinite(number) or not 0 < number <= MAX_SFREQ:
        shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:37] + "..."
        raise ImportValidationError(
            where, None, key, f"must be a positive number of Hz (at most {MAX_SFREQ:g}), got {shown}"
        )
    return number


def parse_modalities(
    raw: Any,
    where: str,
    *,
    default_sfreq: Any = None,
    column_key: str = "columns",
    extra_keys: Sequence[str] = (),
    vectors: bool = False,
) -> list[ModalitySpec]:
    """Parse ``{modality: [columns]}`` or ``{modality: {columns: [...], sfreq: ..., ...}}``.

    With ``vectors`` (tables, whose columns may hold a vector per row) the counts of ``ch_names``
    and ``units`` are checked later, once the columns' widths are known.
    """
    if not isinstance(raw, Mapping) or not raw:
        raise ImportValidationError(where, None, "modalities", "give at least one modality: {name: [columns]}")
    allowed = {column_key, "ch_names", "sfreq", "units", "sensor", "stream", "time", *extra_keys}
    specs: list[ModalitySpec] = []
    seen_columns: dict[str, str] = {}
    for name, body in raw.items():
        key = f"modalities.{name}"
        if not isinstance(name, str) or not name or "/" in name:
            raise ImportValidationError(where, None, key, "modality names must be non-empty and contain no '/'")
        if not isinstance(body, Mapping):
            body = {column_key: body}
        unknown = sorted(set(map(str, body)) - allowed)
        if unknown:
            raise ImportValidationError(where, None, f"{key}.{unknown[0]}", f"unknown key; allowed: {sorted(allowed)}")
        if column_key not in body:
            raise ImportValidationError(where, None, key, f"missing {column_key!r}")
        columns = str_list(body[column_key], where, f"{key}.{column_key}")
        if not columns or len(set(columns)) != len(columns):
            raise ImportValidationError(where, None, f"{key}.{column_key}", "needs distinct, non-empty names")
        for c in columns:
            if c in seen_columns:
                raise ImportValidationError(
                    where, None, f"{key}.{column_key}", f"{c!r} is already a channel of {seen_columns[c]!r}"
                )
            seen_columns[c] = name
        ch_names = str_list(body.get("ch_names", columns), where, f"{key}.ch_names")
        units = str_list(body["units"], where, f"{key}.units") if "units" in body else None
        for what, values in (("ch_names", ch_names), ("units", units)):
            if values is not None and len(values) != len(columns) and not vectors:
                raise ImportValidationError(
                    where, None, f"{key}.{what}", f"{len(values)} {what} for {len(columns)} {column_key}"
                )
        sfreq = body.get("sfreq", default_sfreq)
        sfreq = None if sfreq is None else positive(sfreq, where, f"{key}.sfreq")
        time = body.get("time")
        if time is not None and not isinstance(time, str):
            raise ImportValidationError(where, None, f"{key}.time", f"expected a column name, got {time!r}")
        for what in ("sensor", "stream"):
            if what in body and (not isinstance(body[what], str) or not body[what]):
                raise ImportValidationError(where, None, f"{key}.{what}", f"expected a name, got {body[what]!r}")
        extra = {k: body[k] for k in extra_keys if k in body}
        if "stream" in body:
            extra["stream"] = body["stream"]
        specs.append(
            ModalitySpec(
                name=name,
                columns=columns,
                ch_names=ch_names,
                sfreq=sfreq,
                units=units,
                sensor=str(body.get("sensor", "")),
                time=time,
                extra=extra,
                ch_names_given="ch_names" in body,
            )
        )
    return specs


def check_rates(specs: Sequence[ModalitySpec], time: str | None, where: str) -> None:
    """Every modality needs a rate: its ``sfreq``, its own time column, or the shared ``time`` column."""
    if time is None and any(s.sfreq is None and s.time is None for s in specs):
        missing = next(s.name for s in specs if s.sfreq is None and s.time is None)
        raise ImportValidationError(
            where, None, f"modalities.{missing}", "no sampling rate: give sfreq or a time column"
        )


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
