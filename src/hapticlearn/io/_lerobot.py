"""A bridge to LeRobot / Hugging Face-style Parquet tables: one row per frame, one vector column per observation.

:func:`export_lerobot` writes a :class:`~hapticlearn.TrialSet` as such a table and
:func:`import_lerobot` reads one back (ours exactly, or a LeRobot episode file) through
:func:`~hapticlearn.io.import_table`, so every check of the table importer applies.

The table has the LeRobot bookkeeping columns ``episode_index``, ``frame_index``, ``timestamp``
(seconds from the episode start) and ``index`` (the row), one ``observation.<modality>`` column of
``list<double>`` per modality, and the columns ``trial``, ``object`` and ``ep``; an episode is one EP
of one trial. When the modalities of an EP differ in rate or length, a ``modality`` column names
each row's modality and the row fills only that modality's column. Channel names, units, sensors,
rates and trial metadata are kept in the file's schema metadata (key ``hapticlearn``), as LeRobot
keeps its ``features`` in ``meta/info.json``.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from .._trial import Trial
from .._trialset import TrialSet
from ..utils import progress
from ..utils._records import publish_atomically
from ._import_assemble import finish
from ._import_errors import Collector, ImportReport, ImportValidationError
from ._import_labels import labels_of
from ._import_spec import ImportSpec
from ._import_table import read_table

__all__ = ["export_lerobot", "import_lerobot"]

#: Schema-metadata key of the description :func:`export_lerobot` writes.
META_KEY = b"hapticlearn"
#: LeRobot bookkeeping columns that :func:`import_lerobot` does not import unless mapped.
BOOKKEEPING = ("frame_index", "index", "task_index", "action", "next.done", "next.reward", "next.success")
OBSERVATION = "observation."


def _layout(trials: TrialSet) -> tuple[dict[str, dict[str, Any]], dict[str, list[str]], bool]:
    """Per modality its channel names, units, sensor and rate; the modalities of each EP; whether the table is wide.

    Wide (one row per frame, every observation column filled): every EP has the same modalities,
    all at one rate and length.
    """
    features: dict[str, dict[str, Any]] = {}
    ep_modalities: dict[str, list[str]] = {}
    wide = True
    for t in trials:
        for ep, mods in t.signals.items():
            if ep_modalities.setdefault(ep, list(mods)) != list(mods):
                raise ValueError(
                    f"trial {t.trial_id!r}, EP {ep!r} has modalities {list(mods)}, other trials "
                    f"{ep_modalities[ep]}: a table needs the same modalities in each EP"
                )
            wide = wide and len({(s.sfreq, s.n_samples) for s in mods.values()}) == 1
            for name, s in mods.items():
                desc = {"names": list(s.ch_names), "units": list(s.units), "sensor": s.sensor, "fps": s.sfreq}
                if features.setdefault(name, desc) != desc:
                    raise ValueError(
                        f"modality {name!r} differs between trials (trial {t.trial_id!r}, EP {ep!r}): "
                        "a table has one set of channel names, units, sensor and rate per modality"
                    )
    if not features:
        raise ValueError("an empty TrialSet: nothing to export")
    wide = wide and all(m == list(features) for m in ep_modalities.values())
    return features, ep_modalities, wide


def export_lerobot(trials: TrialSet, fname: str | Path, *, overwrite: bool = False) -> Path:
    """Write ``trials`` as a LeRobot-style Parquet table (atomically; an existing file only with ``overwrite``).

    Raises ``ValueError`` when the trials cannot be one table: EPs with different modalities, or a
    modality whose channels, units, sensor or rate differ between trials. Object labels are not
    written (pass the labels CSV to :func:`import_lerobot`).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(fname)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    features, ep_modalities, wide = _layout(trials)
    columns: dict[str, list[Any]] = {k: [] for k in ("episode_index", "frame_index", "timestamp", "trial", "object")}
    columns["ep"] = []
    if not wide:
        columns["modality"] = []
    vectors: dict[str, list[Any]] = {m: [] for m in features}
    episode = 0
    for t in trials:
        for ep, mods in t.signals.items():
            groups = [list(mods)] if wide else [[m] for m in mods]  # one modality per row if not wide
            for group in groups:
                s0 = mods[group[0]]
                n = s0.n_samples
                columns["episode_index"].extend([episode] * n)
                columns["frame_index"].extend(range(n))
                columns["timestamp"].extend((np.arange(n) / s0.sfreq).tolist())
                columns["trial"].extend([t.trial_id] * n)
                columns["object"].extend([t.object_id] * n)
                columns["ep"].extend([ep] * n)
                if not wide:
                    columns["modality"].extend([group[0]] * n)
                for m in features:  # (n_samples, n_channels) blocks, or n rows without this modality
                    vectors[m].append(mods[m].data.T if m in group else n)
            episode += 1
    arrays = {k: pa.array(v) for k, v in columns.items()}
    for m, blocks in vectors.items():
        arrays[OBSERVATION + m] = _list_column(blocks, len(features[m]["names"]))
    arrays["index"] = pa.array(np.arange(len(columns["trial"]), dtype=np.int64))
    meta = {
        "features": {
            OBSERVATION + m: {**d, "dtype": "float64", "shape": [len(d["names"])]} for m, d in features.items()
        },
        "trials": {t.trial_id: dict(t.meta) for t in trials},
        "eps": ep_modalities,
    }
    table = pa.table(arrays).replace_schema_metadata({META_KEY: json.dumps(meta, default=_plain).encode()})
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        pq.write_table(table, tmp)
        publish_atomically(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _list_column(blocks: list[Any], width: int) -> Any:
    """A ``list<double>`` column from ``(n, width)`` blocks of rows and counts of null rows."""
    import pyarrow as pa

    present = np.concatenate(
        [np.ones(len(b), bool) if isinstance(b, np.ndarray) else np.zeros(b, bool) for b in blocks]
    )
    values = [b.ravel() for b in blocks if isinstance(b, np.ndarray)]
    flat = np.concatenate(values) if values else np.empty(0)
    offsets = np.concatenate([[0], np.cumsum(present * width)]).astype(np.int32)
    mask = None if present.all() else pa.array(~present)
    return pa.ListArray.from_arrays(pa.array(offsets), pa.array(flat, type=pa.float64()), mask=mask)


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"metadata value {value!r} cannot be written")


def _description(path: Path) -> tuple[list[str], dict[str, Any]]:
    """The column names of a Parquet file and the description in its schema metadata (``{}`` if none)."""
    import pyarrow.parquet as pq

    try:
        schema = pq.read_schema(path)
    except Exception as err:  # pyarrow raises ArrowInvalid, OSError, ... for broken files
        raise ImportValidationError(path, None, "", f"not a readable Parquet file ({err})") from None
    raw = (schema.metadata or {}).get(META_KEY)
    if raw is None:
        return list(schema.names), {}
    try:
        meta = json.loads(raw)
    except ValueError as err:
        raise ImportValidationError(path, None, "hapticlearn", f"unreadable table description ({err})") from None
    if not isinstance(meta, dict) or not isinstance(meta.get("features", {}), dict):
        raise ImportValidationError(path, None, "hapticlearn", "the table description is not a {features: ...} table")
    return list(schema.names), meta


def _info_features(path: Path) -> tuple[dict[str, Any], float | None]:
    """Channel names per column and the rate from a LeRobot dataset's ``meta/info.json`` (up to 3 folders above)."""
    for folder in list(path.parents)[:3]:
        info_path = folder / "meta" / "info.json"
        if not info_path.is_file():
            continue
        try:
            info = json.loads(info_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as err:
            raise ImportValidationError(info_path, None, "", f"not a readable info.json ({err})") from None
        if not isinstance(info, dict) or not isinstance(info.get("features", {}), dict):
            raise ImportValidationError(info_path, None, "features", "expected {features: {column: {...}}}")
        fps = info.get("fps")
        if fps is not None and (isinstance(fps, bool) or not isinstance(fps, (int, float))):
            raise ImportValidationError(info_path, None, "fps", f"expected a number of frames per second, got {fps!r}")
        out: dict[str, Any] = {}
        for column, desc in info.get("features", {}).items():
            if not isinstance(desc, dict):
                continue
            names = desc.get("names")
            if isinstance(names, dict) and len(names) == 1:  # LeRobot's {"motors": [...]}
                names = next(iter(names.values()))
            if isinstance(names, list) and all(isinstance(n, str) for n in names):
                out[column] = {"names": names}
        return out, fps
    return {}, None


def _file_spec(path: Path, user: ImportSpec) -> tuple[ImportSpec, dict[str, list[str]] | None, dict[str, Any]]:
    """The :func:`import_table` spec for one LeRobot-style file, the modalities of each EP, its description."""
    names, meta = _description(path)
    features, fps = meta.get("features"), None
    if not features:
        features, fps = _info_features(path)
    modalities: dict[str, Any] = {}
    for column in names:
        if not column.startswith(OBSERVATION):
            continue
        body: dict[str, Any] = {"columns": [column]}
        desc = features.get(column, {})
        if isinstance(desc, Mapping):
            for key, target in (("names", "ch_names"), ("units", "units"), ("sensor", "sensor"), ("fps", "sfreq")):
                if desc.get(key):
                    body[target] = desc[key]
        if fps is not None:
            body.setdefault("sfreq", fps)
        modalities[column[len(OBSERVATION) :].replace(".", "_")] = body
    given = set(user._changed())
    trial_column = user.trial_column if "trial_column" in given else ("trial" if "trial" in names else "episode_index")
    ignore = {c for c in (*BOOKKEEPING, "episode_index") if c in names}
    defaults: dict[str, Any] = {
        "modalities": modalities or None,
        "trial_column": trial_column,
        "time": "timestamp" if "timestamp" in names else None,
    }
    if user.ep is None and user.ep_column is None:
        if "ep" in names:
            defaults["ep_column"] = "ep"
        else:
            defaults["ep"] = "episode"
    elif "ep" in names and user.ep_column != "ep":
        ignore.add("ep")  # the EP the user gives replaces the table's
    if "modality" in names:
        defaults["modality_column"] = "modality"
    if "object" not in names and user.object is None and user.object_column is None:
        raise ImportValidationError(
            path, None, "object", "the table has no 'object' column: give object (the object of every episode)"
        )
    if "object" in names and user.object is not None:
        ignore.add("object")
    merged = {**{k: v for k, v in defaults.items() if k not in given and v is not None}, **user.to_mapping()}
    merged["ignore"] = sorted((ignore | set(user.ignore)) - {trial_column})
    eps = meta.get("eps")
    ep_modalities = None
    if isinstance(eps, Mapping) and "modality" in names and "modality_column" not in given:
        ep_modalities = {str(ep): [str(m).replace(".", "_") for m in mods] for ep, mods in eps.items()}
    return ImportSpec(**merged, origin=user.origin), ep_modalities, meta


def _restore_meta(trials: TrialSet, meta: Mapping[str, Any]) -> None:
    """Trial metadata as :func:`export_lerobot` kept it in the file's description."""
    kept = meta.get("trials", {})
    if isinstance(kept, Mapping):
        for t in trials:
            if isinstance(kept.get(t.trial_id), Mapping):
                t.meta.clear()
                t.meta.update(kept[t.trial_id])


def import_lerobot(
    path: str | Path,
    spec: ImportSpec | Mapping[str, Any] | str | os.PathLike[str] | None = None,
    *,
    verbose: bool | None = None,
    **overrides: Any,
) -> tuple[TrialSet, ImportReport]:
    """Import a LeRobot-style Parquet table (from :func:`export_lerobot`, or a LeRobot episode file).

    ``path`` is one file, or a folder whose ``*.parquet`` files (at any depth, as in a LeRobot
    dataset's ``data/chunk-*/episode_*.parquet``) are imported in name order and merged; with
    ``on_error="skip"`` a file that cannot be read is a report entry like any other problem.

    Every ``observation.<name>`` column becomes modality ``<name>`` (dots read as ``_``); the
    episode is the trial (``episode_index``, or ``trial`` when present), ``timestamp`` the time
    column, and the LeRobot bookkeeping columns (``frame_index``, ``index``, ``task_index``,
    ``next.*``) and ``action`` are not imported. Channel names and the rate come from the
    description :func:`export_lerobot` writes or, for a LeRobot dataset, from its ``meta/info.json``
    (``features.<column>.names``, ``fps``); else from the timestamps. A file written by
    :func:`export_lerobot` comes back exactly: values, channel names, units, sensors, rates, EPs
    and trial metadata. The spec and keywords are those of :func:`import_table` and replace these
    defaults; a LeRobot file has no object column, so give ``object`` (one object for every
    episode) or ``object_column``, and ``ep`` names the EP (default ``"episode"``).

    Returns
    -------
    trials : TrialSet
    report : ImportReport
    """
    path = Path(path)
    user = spec if isinstance(spec, ImportSpec) else ImportSpec.from_mapping(spec)
    user = user.override(**overrides)
    if path.is_file():
        file_spec, ep_modalities, meta = _file_spec(path, user)
        trials, report = read_table(
            path, file_spec, {}, verbose=verbose, ep_modalities=ep_modalities, importer="import_lerobot"
        )
        _restore_meta(trials, meta)
        return trials, report
    if not path.is_dir():
        raise ImportValidationError(path, None, "", "no such file or folder")
    files = sorted(p for p in path.rglob("*.parquet") if p.is_file())
    if not files:
        raise ImportValidationError(path, None, "files", "no Parquet files found")
    label_spec = labels_of(user, path)
    unlabelled = replace(user, labels=None, label_columns=None, multilabels=None, object_id_column=None)
    collector = Collector(user.on_error, ImportReport(str(path), n_files=len(files)))
    trials: list[Trial] = []
    seen: dict[str, str] = {}
    for file in progress(files, desc="importing episode files", verbose=verbose):
        try:
            file_spec, ep_modalities, meta = _file_spec(file, unlabelled)
            part, report = read_table(file, file_spec, {}, verbose=False, ep_modalities=ep_modalities)
        except ImportValidationError as err:
            collector.problem(err)
            continue
        collector.report.skipped.extend(report.skipped)
        _restore_meta(part, meta)
        for t in part:
            if t.trial_id in seen:
                collector.problem(
                    ImportValidationError(file, None, "", f"trial {t.trial_id!r} is also in {seen[t.trial_id]}"),
                    t.trial_id,
                    t.object_id,
                )
                continue
            seen[t.trial_id] = str(file)
            trials.append(t)
    trialset = finish(trials, label_spec, collector, provenance={"source": str(path), "importer": "import_lerobot"})
    return trialset, collector.report
