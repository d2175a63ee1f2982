"""CSV files read exactly as text, so every cell keeps its line number for the error messages."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._import_errors import ImportValidationError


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
