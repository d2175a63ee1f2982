"""Which files to read, and what their names (or a files table) say about each: trial, object, EP, metadata."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

from ._import_errors import Collector, ImportValidationError
from ._import_text import read_csv_text


def compile_pattern(pattern: str | None, where: str) -> re.Pattern[str] | None:
    """The compiled file-name pattern (``None`` for none); a broken regular expression names ``pattern``."""
    if pattern is None:
        return None
    try:
        return re.compile(pattern)
    except re.error as err:
        raise ImportValidationError(where, None, "pattern", f"not a regular expression: {err}") from None


def inside(base: Path, name: str, file: str, row: int | None, fld: str) -> Path:
    """``base / name``, which must resolve inside ``base`` (no ``../``, no absolute path or link leading out)."""
    path = base / name
    try:
        path.resolve().relative_to(base.resolve())
    except (ValueError, OSError, RuntimeError):
        raise ImportValidationError(
            file, row, fld, f"{name!r} leads outside the folder {str(base)!r}; files must be inside it"
        ) from None
    return path


def info_from_name(name: str, pattern: re.Pattern[str] | None, file: str) -> dict[str, str]:
    """Named groups of ``pattern`` matched against a file name (``trial``, ``object``, ``ep``, meta)."""
    if pattern is None:
        return {}
    m = pattern.fullmatch(name)
    if m is None:
        raise ImportValidationError(file, None, "pattern", f"file name {name!r} does not match {pattern.pattern!r}")
    return {k: v for k, v in m.groupdict().items() if v is not None}


def file_infos(
    folder: Path,
    collector: Collector,
    *,
    pattern: re.Pattern[str] | None,
    files_table: str | Path | None = None,
    glob: str = "*.csv",
    discover: Callable[[Path], list[Path]] | None = None,
    what: str = "files",
) -> list[tuple[Path, dict[str, str]]]:
    """The files to read, each with what its name or the files table says (trial, object, ep, meta).

    The files are the rows of ``files_table`` if given, else those ``discover`` finds in ``folder``,
    else those matching ``glob``. A file the table names but that does not exist, or whose name does
    not match ``pattern``, is a problem for ``collector``.
    """
    out: list[tuple[Path, dict[str, str]]] = []
    if files_table is not None:
        table_path = Path(files_table)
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
            try:
                path = inside(folder, str(name).strip(), table.file, int(table.lines[i]), "file")
            except ImportValidationError as err:
                collector.problem(err, info.get("trial", ""), info.get("object", ""))
                continue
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
        if Path(glob).is_absolute() or ".." in Path(glob).parts:
            raise ImportValidationError(folder, None, "files", f"the glob {glob!r} must stay inside the folder")
        paths = sorted(p for p in folder.glob(glob) if p.is_file())
    else:
        glob, paths = "", discover(folder)
    if not paths:
        raise ImportValidationError(folder, None, "files", f"no {what} found" + (f" matching {glob!r}" if glob else ""))
    for path in paths:
        try:
            inside(
                folder, str(path.relative_to(folder)) if path.is_relative_to(folder) else str(path), str(path), None, ""
            )
            out.append((path, info_from_name(path.name, pattern, str(path))))
        except ImportValidationError as err:
            collector.problem(err)
    return out
