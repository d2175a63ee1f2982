"""Object labels: where they are (a CSV keyed by object), their single- and multi-label columns, reading them."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from ._import_errors import Collector, ImportValidationError
from ._import_mapping import check_columns, str_list
from ._import_text import read_csv_text
from ._import_values import meta_value

if TYPE_CHECKING:
    from ._import_spec import ImportSpec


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
    if isinstance(labels, (str, os.PathLike)):
        body: dict[str, Any] = {"file": labels}
    elif isinstance(labels, Mapping):
        body = dict(labels)
    else:
        raise ImportValidationError(where, None, "labels", f"expected a path or a table {{file, ...}}, got {labels!r}")
    allowed = {"file", "object_column", "columns", "multilabels"}
    unknown = sorted(set(map(str, body)) - allowed)
    if unknown:
        raise ImportValidationError(where, None, f"labels.{unknown[0]}", f"unknown key; allowed: {sorted(allowed)}")
    if "file" not in body:
        raise ImportValidationError(where, None, "labels.file", "missing: the labels CSV")
    if not isinstance(body["file"], (str, os.PathLike)) or not str(body["file"]):
        raise ImportValidationError(where, None, "labels.file", f"expected a path, got {body['file']!r}")
    file = Path(body["file"])
    if base is not None and not file.is_absolute() and not file.exists():
        file = base / file
    column = object_column or body.get("object_column", "object_id")
    if not isinstance(column, (str, int)) or isinstance(column, bool) or not str(column):
        raise ImportValidationError(where, None, "labels.object_column", f"expected a column name, got {column!r}")
    spec = LabelSpec(str(file), str(column))
    cols = columns if columns is not None else body.get("columns")
    spec.columns = None if cols is None else str_list(cols, where, "labels.columns")
    multi = multilabels if multilabels is not None else body.get("multilabels", {})
    if not isinstance(multi, Mapping):
        raise ImportValidationError(where, None, "labels.multilabels", "expected {task: [columns]} or {task: column}")
    for task, value in multi.items():
        if isinstance(value, Mapping):
            column_ok = isinstance(value.get("column"), (str, int)) and not isinstance(value.get("column"), bool)
            sep = value.get("sep", ";")
            if set(value) - {"column", "sep"} or not column_ok or not isinstance(sep, str) or not sep:
                raise ImportValidationError(
                    where, None, f"labels.multilabels.{task}", "expected {column: NAME, sep: ';'} (sep non-empty text)"
                )
            spec.multilabels[str(task)] = {"column": str(value["column"]), "sep": sep}
        else:
            spec.multilabels[str(task)] = str_list(value, where, f"labels.multilabels.{task}")
    return spec


def labels_of(spec: ImportSpec, base: Path | None = None) -> LabelSpec | None:
    """The labels ``spec`` asks for; a relative labels path that does not exist as given is below ``base``."""
    return parse_label_spec(
        spec.labels,
        spec.origin,
        object_column=spec.object_id_column,
        columns=spec.label_columns,
        multilabels=spec.multilabels,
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
