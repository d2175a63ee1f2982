"""The one error the importers raise for bad input, and the report of what they skipped.

Every problem an importer finds is an :class:`ImportValidationError` naming the file, the row and the
field. With ``on_error="raise"`` the first one is raised; with ``on_error="skip"`` the trial it belongs
to is left out and the problem is written to an :class:`ImportReport`, so nothing is dropped silently.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import pandas as pd

from ..utils._records import publish_atomically

__all__ = ["ImportValidationError", "ImportReport", "SkippedItem", "OnError"]

OnError = Literal["raise", "skip"]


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


class Collector:
    """Raises problems (``on_error="raise"``) or records them in the report (``"skip"``).

    ``on_error`` is not checked here: it comes from an :class:`~hapticlearn.io.ImportSpec`, which has.
    """

    def __init__(self, on_error: OnError, report: ImportReport) -> None:
        self.on_error = on_error
        self.report = report

    def problem(self, err: ImportValidationError, trial_id: str = "", object_id: str = "") -> None:
        """Raise ``err``, or record it against ``trial_id`` / ``object_id`` and carry on."""
        if self.on_error == "raise":
            raise err
        self.report.skipped.append(SkippedItem(err.file, err.row, err.field, err.reason, trial_id, object_id))
