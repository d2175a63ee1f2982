"""ImportSpec: the options of every importer in one frozen object, checked when it is made."""

from __future__ import annotations

import os
from collections.abc import Collection, Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from ._import_errors import ImportValidationError, OnError
from ._import_files import compile_pattern
from ._import_labels import labels_of
from ._import_mapping import load_mapping, positive, str_list

__all__ = ["ImportSpec"]

#: Seconds per unit for ``time_unit``.
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
CLOCKS = ("header", "bag")
_CHOICES = {"time_unit": tuple(TIME_UNITS), "on_error": ("raise", "skip"), "clock": CLOCKS}
_NAMES = (
    "time",
    "ep",
    "ep_column",
    "object",
    "object_column",
    "trial_column",
    "pattern",
    "object_id_column",
    "files",
    "file_column",
    "index_column",
    "modality_column",
    "ep_topic",
)
_NAME_LISTS = ("ignore", "meta_columns", "label_columns")
_TABLES = ("modalities", "topics")
#: The fields every importer reads.
COMMON_OPTIONS = ("ignore", "labels", "label_columns", "multilabels", "object_id_column", "rtol", "on_error")


@dataclass(frozen=True, repr=False)
class ImportSpec:
    """What a user's recordings hold and how to import them: the options of every importer.

    One spec serves :func:`import_csv`, :func:`import_npz`, :func:`import_table` and
    :func:`import_rosbag`; each reads the fields it needs (listed in its docstring) and refuses a
    spec that sets any other. Build one directly, or from a mapping file with :meth:`from_mapping`;
    :meth:`override` (or keywords to an importer) changes fields. Values are checked when the spec is
    made: a bad one raises :class:`ImportValidationError` naming the field. The modalities (or
    topics) are checked by the importer, since each reads them in its own way.

    Parameters
    ----------
    modalities : dict, optional
        CSV and table: ``{modality: [columns]}`` or ``{modality: {columns, ch_names, units, sensor,
        stream, sfreq, time}}``. NPZ: ``{modality: key}`` or ``{modality: {key, ch_names, units,
        sensor, stream, sfreq, time, samples_first}}``, ``key`` the array name (default: the modality
        name). A registered ``sensor`` fills the channel names, units and rate left out.
    sfreq : float, optional
        Sampling rate in Hz of every modality without its own ``sfreq``.
    time : str, optional
        Column of timestamps shared by all modalities. The rate comes from it, or is checked
        against ``sfreq`` when both exist.
    time_unit : {"s", "ms", "us", "ns"}, default="s"
        Unit of the timestamps.
    rtol : float, default=0.05
        Tolerance on the intervals between timestamps, relative to the median interval.
    ep : str, optional
        The EP of every file (CSV, bag) or row (NPZ, table).
    ep_column : str, optional
        CSV: a column whose contiguous runs of one value are the EPs. NPZ and table: the column
        naming each row's EP, ``"ep"`` unless ``ep`` is given.
    object : str, optional
        The object of every file (CSV, bag) or row (table).
    object_column : str, optional
        CSV: a column holding the object (one value per file). NPZ and table: the column naming
        each row's object, default ``"object"``.
    trial_column : str, default="trial"
        NPZ and table: the column naming each row's trial.
    meta_columns : tuple of str, optional
        NPZ and table: columns kept as trial metadata (NPZ default: every other column).
    pattern : str, optional
        CSV and bags: a regular expression matched against each file name. Named groups ``trial``,
        ``object`` and ``ep`` set those; other named groups become trial metadata.
    files_table : path, optional
        CSV and bags: a CSV with a ``file`` column and any of ``trial``, ``object``, ``ep`` and
        metadata columns; it lists the files to read.
    ignore : tuple of str, default=()
        Columns (arrays, topics) that may be present and are not imported; any other unmapped
        one is an error.
    labels : path or dict, optional
        A labels CSV keyed by object, or ``{file, object_column, columns, multilabels}``.
    label_columns : tuple of str, optional
        Its single-label columns (default: all others but the multi-label ones).
    multilabels : dict, optional
        ``{task: [0/1 columns]}`` or ``{task: {column, sep}}``, a column of separated label names.
    object_id_column : str, optional
        The labels CSV's object column (default ``object_id``).
    on_error : {"raise", "skip"}, default="raise"
        ``"raise"`` stops at the first problem. ``"skip"`` leaves out every trial with a problem
        (and label rows of objects left without trials) and lists each in the report.
    files : str, default="*.csv"
        :func:`import_csv` only: glob of the files to read.
    file_column : str, default="file"
        :func:`import_npz` only: the metadata column naming each row's archive.
    index_column : str, optional
        :func:`import_npz` only: the metadata column indexing arrays stacked over rows.
    modality_column : str, optional
        :func:`import_table` only: a column naming each row's modality, for tables that mix rates.
    topics : dict, optional
        :func:`import_rosbag` only: ``{topic: {modality, fields, ch_names, units, sensor, sfreq, clock}}``.
    ep_topic : str, optional
        :func:`import_rosbag` only: a ``std_msgs/String`` topic whose messages name the EPs.
    clock : {"header", "bag"}, default="header"
        :func:`import_rosbag` only: the clock of every topic without its own.
    origin : str, default="<options>"
        Where the options come from, named in error messages (the mapping file, ``"<mapping>"``
        for a dict). Not compared.

    Examples
    --------
    >>> spec = ImportSpec(modalities={"ft": ["fx", "fz"]}, time="time", ep="slide", on_error="skip")
    >>> spec.override(rtol=0.1, ep=None)
    ImportSpec(modalities={'ft': ['fx', 'fz']}, time='time', rtol=0.1, ep='slide', on_error='skip')
    >>> ImportSpec.from_mapping(spec.to_mapping()) == spec
    True
    """

    modalities: Mapping[str, Any] | None = None
    sfreq: float | None = None
    time: str | None = None
    time_unit: str = "s"
    rtol: float = 0.05
    ep: str | None = None
    ep_column: str | None = None
    object: str | None = None
    object_column: str | None = None
    trial_column: str = "trial"
    meta_columns: tuple[str, ...] | None = None
    pattern: str | None = None
    files_table: str | Path | None = None
    ignore: tuple[str, ...] = ()
    labels: str | Path | Mapping[str, Any] | None = None
    label_columns: tuple[str, ...] | None = None
    multilabels: Mapping[str, Any] | None = None
    object_id_column: str | None = None
    on_error: OnError = "raise"
    files: str = "*.csv"
    file_column: str = "file"
    index_column: str | None = None
    modality_column: str | None = None
    topics: Mapping[str, Any] | None = None
    ep_topic: str | None = None
    clock: str = "header"
    origin: str = field(default="<options>", compare=False, repr=False)

    def __post_init__(self) -> None:
        """Check every field (an error names it) and keep plain, normalised values."""
        where = self.origin
        set_ = object.__setattr__  # the spec is frozen; these are the checked, normalised values
        _check_types(self, where)
        for name in _NAMES:
            set_(self, name, _name(getattr(self, name), where, name, optional=_DEFAULTS[name] is None))
        for name, choices in _CHOICES.items():
            value = getattr(self, name)
            if value not in choices:
                raise ImportValidationError(where, None, name, f"must be one of {list(choices)}, got {value!r}")
        rtol = self.rtol
        if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not 0 <= rtol < 1:
            raise ImportValidationError(where, None, "rtol", f"must be a number in [0, 1), got {rtol!r}")
        set_(self, "rtol", float(rtol))
        if self.sfreq is not None:
            set_(self, "sfreq", positive(self.sfreq, where, "sfreq"))
        for name in _NAME_LISTS:
            value = getattr(self, name)
            if value is not None:
                set_(self, name, tuple(str_list(value, where, name)))
        for name in _TABLES:
            value = getattr(self, name)
            if value is not None and not isinstance(value, Mapping):
                raise ImportValidationError(where, None, name, f"expected a table {{name: ...}}, got {value!r}")
            set_(self, name, _plain(value))
        for name in ("files_table", "labels", "multilabels"):
            set_(self, name, _plain(getattr(self, name)))
        compile_pattern(self.pattern, where)
        labels_of(self)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any] | str | os.PathLike[str] | None) -> ImportSpec:
        """A spec from a dict or a YAML/JSON mapping file whose keys are field names.

        A key set to ``None`` (``null``) is left at its default; an unknown key, or a file that
        cannot be read, raises :class:`ImportValidationError`. ``None`` gives the defaults.
        """
        data, where = load_mapping(mapping)
        unknown = [key for key in data if key not in OPTIONS]
        if unknown:
            raise ImportValidationError(
                where, None, str(unknown[0]), f"unknown mapping key; allowed keys: {sorted(OPTIONS)}"
            )
        return cls(**{key: value for key, value in data.items() if value is not None}, origin=where)

    def override(self, **options: Any) -> ImportSpec:
        """A copy with ``options`` (field names) replacing fields; a ``None`` option leaves its field as it is.

        An unknown name raises ``TypeError`` listing the fields.
        """
        unknown = [key for key in options if key not in OPTIONS]
        if unknown:
            raise TypeError(f"{unknown[0]!r} is not a field of ImportSpec; the fields are: {', '.join(OPTIONS)}")
        given = {key: value for key, value in options.items() if value is not None}
        return replace(self, **given) if given else self

    def to_mapping(self) -> dict[str, Any]:
        """The fields that differ from their defaults, as plain data (dicts, lists, text) ready for YAML."""
        return {name: _plain(value) for name, value in self._changed().items()}

    def _changed(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in OPTIONS if getattr(self, name) != _DEFAULTS[name]}

    def __repr__(self) -> str:
        """Only the fields that differ from their defaults, as scikit-learn prints estimators."""
        return f"ImportSpec({', '.join(f'{name}={value!r}' for name, value in self._changed().items())})"

    @property
    def time_scale(self) -> float:
        """Seconds per unit of ``time_unit``."""
        return TIME_UNITS[self.time_unit]


#: What each field may hold, checked before anything else so that a value of the wrong type is one
#: error naming the key and the type expected (never a TypeError from deeper down).
_TEXT = (str,)
_NAME = (str, int)
_NAMES_OR_LIST = (str, int, list, tuple)
_PATH = (str, os.PathLike)
SCHEMA: dict[str, tuple[str, tuple[type, ...]]] = {
    **{name: ("a name", _NAME) for name in _NAMES},
    "modalities": ("a table {modality: columns or {columns, ...}}", (Mapping,)),
    "sfreq": ("a number of Hz", (int, float, str)),
    "time_unit": ("one of 's', 'ms', 'us', 'ns'", _TEXT),
    "rtol": ("a number in [0, 1)", (int, float)),
    "meta_columns": ("a list of names", _NAMES_OR_LIST),
    "files_table": ("a path to a CSV file", _PATH),
    "ignore": ("a list of names", _NAMES_OR_LIST),
    "labels": ("a path to a labels CSV or a table {file, object_column, columns, multilabels}", (*_PATH, Mapping)),
    "label_columns": ("a list of names", _NAMES_OR_LIST),
    "multilabels": ("a table {task: [columns]} or {task: {column, sep}}", (Mapping,)),
    "on_error": ("'raise' or 'skip'", _TEXT),
    "files": ("a glob pattern such as '*.csv'", _TEXT),
    "pattern": ("a regular expression", _TEXT),
    "topics": ("a table {topic: {modality, fields, ...}}", (Mapping,)),
    "clock": ("'header' or 'bag'", _TEXT),
}


def _type_name(value: Any) -> str:
    names = {dict: "a table", list: "a list", tuple: "a list", str: "text", bool: "true/false", type(None): "null"}
    return names.get(type(value), type(value).__name__)


def _check_types(spec: ImportSpec, where: str) -> None:
    """Every field holds a value of its :data:`SCHEMA` type (``None`` for unset); else one error naming it."""
    for name, (what, types) in SCHEMA.items():
        value = getattr(spec, name)
        if value is None:
            continue
        ok = isinstance(value, types) and not (isinstance(value, bool) and bool not in types)
        if ok and isinstance(value, (list, tuple)):
            ok = all(isinstance(v, (str, int)) and not isinstance(v, bool) for v in value)
        if not ok:
            shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:37] + "..."
            raise ImportValidationError(where, None, name, f"expected {what}, got {_type_name(value)}: {shown}")
    if isinstance(spec.files, str) and not spec.files:
        raise ImportValidationError(where, None, "files", "expected a glob pattern such as '*.csv', got ''")


OPTIONS = tuple(f.name for f in fields(ImportSpec) if f.compare)
_DEFAULTS = {f.name: f.default for f in fields(ImportSpec)}


def _name(value: Any, where: str, key: str, *, optional: bool) -> str | None:
    """A column, EP or object name: text (whole numbers read as text, as a YAML ``ep: 1`` would be)."""
    if isinstance(value, str) or (value is None and optional):
        return value
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    raise ImportValidationError(where, None, key, f"expected a name, got {value!r}")


def _plain(value: Any) -> Any:
    """``value`` as plain data, copied: dicts, lists, and text for paths."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return value


def resolve_spec(
    spec: ImportSpec | Mapping[str, Any] | str | os.PathLike[str] | None,
    overrides: Mapping[str, Any],
    *,
    importer: str,
    options: Collection[str],
) -> ImportSpec:
    """The spec an importer runs with: ``spec`` (or the mapping it is read from) with ``overrides``.

    A field that the importer does not read (not in ``options`` nor :data:`COMMON_OPTIONS`) must
    keep its default, so an option given to the wrong importer is an error, not ignored.
    """
    if not isinstance(spec, ImportSpec):
        spec = ImportSpec.from_mapping(spec)
    spec = spec.override(**overrides)
    read = {*options, *COMMON_OPTIONS}
    for name in spec._changed():
        if name not in read:
            raise ImportValidationError(
                spec.origin, None, name, f"{importer} does not read this option; it reads {sorted(read)}"
            )
    return spec


def fill_column_defaults(spec: ImportSpec) -> ImportSpec:
    """NPZ and table: the object column is ``object`` and the EP column ``ep``, unless a constant is given."""
    ep_column = spec.ep_column if spec.ep_column is not None else (None if spec.ep else "ep")
    object_column = spec.object_column if spec.object_column is not None else (None if spec.object else "object")
    return replace(spec, object_column=object_column, ep_column=ep_column)
