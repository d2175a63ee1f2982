"""Import ROS 1 / ROS 2 bags (read with ``rosbags``): topics become modalities on one common clock."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import replace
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
from ._import_mapping import ModalitySpec, parse_modalities, str_list
from ._import_sensors import fill_from_sensor
from ._import_signals import signals_from_columns
from ._import_spec import CLOCKS, ImportSpec, resolve_spec
from ._import_values import meta_value

__all__ = ["import_rosbag"]

#: The ImportSpec fields import_rosbag reads, besides those every importer reads.
BAG_OPTIONS = ("topics", "ep", "ep_topic", "object", "pattern", "files_table", "clock")
END_MARKERS = ("", "none", "end", "stop")


def _is_ros2(path: Path) -> bool:
    return path.is_dir() and (path / "metadata.yaml").is_file()


def _discover(folder: Path) -> list[Path]:
    """ROS 1 ``.bag`` files and ROS 2 bag folders (with ``metadata.yaml``) in ``folder``."""
    if _is_ros2(folder):
        return [folder]
    found = [p for p in folder.iterdir() if (p.is_file() and p.suffix == ".bag") or _is_ros2(p)]
    return sorted(found)


def _parse_topics(raw: Any, where: str) -> list[ModalitySpec]:
    """Parse ``{topic: {modality, fields, ch_names, units, sensor, sfreq, clock}}``; the topic goes in ``extra``."""
    if not isinstance(raw, Mapping) or not raw:
        raise ImportValidationError(where, None, "topics", "give at least one topic: {topic: {modality, fields}}")
    specs: list[ModalitySpec] = []
    for topic, body in raw.items():
        key = f"topics.{topic}"
        if isinstance(body, str):
            body = {"modality": body}
        if not isinstance(body, Mapping) or "modality" not in body:
            raise ImportValidationError(where, None, key, "expected {modality: NAME, fields: [...]}")
        body = dict(body)
        modality = body.pop("modality")
        body.setdefault("fields", ["data"])
        ch_names = body.pop("ch_names", None)
        units = body.pop("units", None)
        parsed = parse_modalities({modality: body}, where, column_key="fields", extra_keys=("clock", "stream"))[0]
        topic_clock = parsed.extra.get("clock")
        if topic_clock is not None and topic_clock not in CLOCKS:
            raise ImportValidationError(
                where, None, f"{key}.clock", f"must be one of {list(CLOCKS)}, got {topic_clock!r}"
            )
        if parsed.name in {s.name for s in specs}:
            raise ImportValidationError(where, None, key, f"modality {parsed.name!r} comes from two topics")
        parsed.extra = {
            **({"stream": parsed.extra["stream"]} if "stream" in parsed.extra else {}),
            "topic": str(topic),
            "clock": topic_clock,
            "ch_names": None if ch_names is None else str_list(ch_names, where, f"{key}.ch_names"),
            "units": None if units is None else str_list(units, where, f"{key}.units"),
        }
        specs.append(parsed)
    return specs


def _field(msg: Any, path: str) -> Any:
    for part in path.split("."):
        msg = getattr(msg, part)
    return msg


def _values(msg: Any, fields: Sequence[str], file: str, row: int, topic: str) -> list[float]:
    out: list[float] = []
    for f in fields:
        try:
            value = _field(msg, f)
        except AttributeError:
            raise ImportValidationError(file, row, f"{topic}.{f}", "missing channel: no such message field") from None
        arr = np.asarray(value)
        if arr.dtype.kind not in "fiub":
            raise ImportValidationError(file, row, f"{topic}.{f}", f"not a number: {str(value)[:40]!r}")
        out.extend(arr.astype(np.float64).ravel().tolist())
    return out


def _stamp(msg: Any, received: int, clock: str, file: str, row: int, topic: str) -> int:
    if clock == "bag":
        return int(received)
    header = getattr(msg, "header", None)
    if header is None:
        raise ImportValidationError(file, row, topic, "clock='header' but this message type has no header")
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _read_bag(path: Path, info: Mapping[str, str], spec: ImportSpec, modalities: Sequence[ModalitySpec]) -> list[Piece]:
    """The one trial a bag holds: every mapped topic, cut into EP windows on the common clock."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    file = str(path)
    clock = spec.clock
    ep_topic = spec.ep_topic
    by_topic = {m.extra["topic"]: m for m in modalities}
    times: dict[str, list[int]] = {t: [] for t in by_topic}
    values: dict[str, list[list[float]]] = {t: [] for t in by_topic}
    markers: list[tuple[int, str, int]] = []
    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as err:  # rosbags raises several reader errors for broken or unknown files
        raise ImportValidationError(file, None, "", f"not a readable ROS bag ({err})") from None
    try:
        present = {c.topic for c in reader.connections}
        for topic in by_topic:
            if topic not in present:
                raise ImportValidationError(file, None, topic, "missing channel: topic not in the bag")
        if ep_topic is not None and ep_topic not in present:
            raise ImportValidationError(file, None, ep_topic, "the EP topic is not in the bag")
        allowed = set(by_topic) | {ep_topic} | set(spec.ignore)
        for topic in sorted(present):
            if topic not in allowed:
                raise ImportValidationError(
                    file, None, topic, "unknown topic: map it to a modality or list it under 'ignore'"
                )
        conns = [c for c in reader.connections if c.topic in by_topic or c.topic == ep_topic]
        counts: dict[str, int] = {}
        for conn, received, raw in reader.messages(connections=conns):
            row = counts.get(conn.topic, 0)
            counts[conn.topic] = row + 1
            try:
                msg = reader.deserialize(raw, conn.msgtype)
            except Exception as err:  # a corrupt message
                raise ImportValidationError(file, row, conn.topic, f"cannot decode the message ({err})") from None
            if conn.topic == ep_topic:
                stamp = (
                    int(received)
                    if getattr(msg, "header", None) is None or clock == "bag"
                    else _stamp(msg, received, "header", file, row, conn.topic)
                )
                markers.append((stamp, str(getattr(msg, "data", "")).strip(), row))
                continue
            modality = by_topic[conn.topic]
            vals = _values(msg, modality.columns, file, row, conn.topic)
            if values[conn.topic] and len(vals) != len(values[conn.topic][0]):
                raise ImportValidationError(
                    file, row, conn.topic, f"{len(vals)} values where earlier messages had {len(values[conn.topic][0])}"
                )
            values[conn.topic].append(vals)
            times[conn.topic].append(_stamp(msg, received, modality.extra["clock"] or clock, file, row, conn.topic))
    finally:
        reader.close()

    for topic, ts in times.items():
        if not ts:
            raise ImportValidationError(file, None, topic, "empty: no messages on this topic")
    first = min(ts[0] for ts in times.values())
    last = max(max(ts) for ts in times.values())
    if ep_topic is None:
        ep = info.get("ep") or spec.ep
        if not ep:
            raise ImportValidationError(file, None, "ep", "no EP: give ep, ep_topic or a pattern with (?P<ep>...)")
        windows = [(str(ep), first, last + 1, None)]
    else:
        if not markers:
            raise ImportValidationError(file, None, ep_topic, "empty: no EP markers")
        markers.sort(key=lambda m: m[0])
        windows = []
        seen: set[str] = set()
        for k, (start, name, row) in enumerate(markers):
            if name.lower() in END_MARKERS:
                continue
            if name in seen:
                raise ImportValidationError(file, row, ep_topic, f"EP {name!r} starts twice")
            seen.add(name)
            end = markers[k + 1][0] if k + 1 < len(markers) else last + 1
            windows.append((name, start, end, row))
        if not windows:
            raise ImportValidationError(file, None, ep_topic, "no EP markers name an EP")

    signals: dict[str, dict] = {}
    meta: dict[str, Any] = {k: meta_value(v) for k, v in info.items() if k not in ("trial", "object", "ep")}
    meta["t0"] = windows[0][1] / 1e9
    for ep, start, end, _ in windows:
        signals[ep] = {}
        for modality in modalities:
            topic = modality.extra["topic"]
            t = np.asarray(times[topic], dtype=np.int64)
            idx = np.flatnonzero((t >= start) & (t < end))
            if idx.size == 0:
                raise ImportValidationError(file, None, topic, f"empty: no messages during EP {ep!r}")
            data = np.asarray([values[topic][i] for i in idx], dtype=np.float64)
            n_ch = data.shape[1]
            units, given = modality.extra["units"], modality.extra["ch_names"]
            if modality.sensor:  # the profile fills what the mapping leaves out; scalar fields are matched by name
                scalar = n_ch == len(modality.columns)
                profiled = fill_from_sensor(
                    replace(modality, ch_names=modality.extra["ch_names"] or [], units=units),
                    file,
                    n_channels=n_ch,
                    names=[c.rpartition(".")[2] for c in modality.columns] if scalar else None,
                    ch_names_given=modality.extra["ch_names"] is not None,
                    has_time=True,
                    fld=topic,
                )
                if profiled.ch_names:
                    given, units = profiled.ch_names, profiled.units
            names = given or (
                modality.columns
                if n_ch == len(modality.columns)
                else [f"{modality.columns[0]}[{j}]" for j in range(n_ch)]
            )
            if len(names) != n_ch:
                raise ImportValidationError(
                    file, int(idx[0]), topic, f"{n_ch} values per message but {len(names)} ch_names"
                )
            if units is not None and len(units) != n_ch:
                raise ImportValidationError(
                    file, int(idx[0]), topic, f"{n_ch} values per message but {len(units)} units"
                )
            fields = [f"{topic}[{j}]" for j in range(n_ch)]
            columns = dict(zip(fields, data.T))
            columns[topic] = (t[idx] - start) / 1e9  # the timestamps: errors in them name the topic
            sub = ModalitySpec(modality.name, fields, names, modality.sfreq, units, modality.sensor)
            signals[ep].update(
                signals_from_columns(columns, idx, [sub], time=topic, time_scale=1.0, file=file, rtol=spec.rtol)
            )
            meta[f"tstart__{ep}__{modality.name}"] = float((t[idx[0]] - start) / 1e9)
    trial_id = info.get("trial") or path.stem
    object_id = info.get("object") or spec.object
    if not object_id:
        raise ImportValidationError(
            file, None, "object", "no object: give object, a pattern with (?P<object>...) or a files table"
        )
    return [Piece(file, str(trial_id), str(object_id), signals, meta)]


def import_rosbag(
    path: str | Path,
    spec: ImportSpec | Mapping[str, Any] | str | os.PathLike[str] | None = None,
    *,
    verbose: bool | None = None,
    **overrides: Any,
) -> tuple[TrialSet, ImportReport]:
    """Import ROS 1 (``.bag``) and ROS 2 (folder with ``metadata.yaml``) bags, one trial per bag.

    Each mapped topic becomes one modality. Every message is stamped on one clock (``header``:
    the message's ``header.stamp``; ``bag``: the time the recorder received it) and every EP is a
    window on that clock; each modality keeps the messages inside the window, and its first
    sample's offset from the window start is kept as trial metadata ``tstart__<ep>__<modality>``
    (seconds), so modalities stay aligned. Needs ``rosbags`` (``pip install 'hapticlearn[ros]'``).

    Parameters
    ----------
    path : path
        A bag, or a folder of bags (``.bag`` files and ROS 2 bag folders).
    spec : ImportSpec, dict or path, optional
        The options, or a mapping read with :meth:`ImportSpec.from_mapping`. Its ``topics`` are
        ``{topic: {modality, fields, ch_names, units, sensor, sfreq, clock}}``: ``fields`` are
        message attribute paths (``wrench.force.x``; default ``data``); a field holding an array
        gives one channel per element. The sampling rate comes from the timestamps (and is checked
        against ``sfreq`` when given).
    verbose : bool, optional
        Show a progress bar.
    **overrides
        :class:`ImportSpec` fields that replace the spec's (``None`` leaves a field as it is).
        import_rosbag reads ``topics``, ``ep``, ``ep_topic``, ``object``, ``pattern``,
        ``files_table``, ``clock`` and those every importer reads (see :func:`import_csv`);
        ``ignore`` lists topics.

    Returns
    -------
    trials : TrialSet
    report : ImportReport

    Notes
    -----
    The EP is ``ep`` for the whole bag, or each message on ``ep_topic`` (a ``std_msgs/String``)
    names the EP starting at that time (``""``, ``none``, ``end`` or ``stop`` end an EP without
    starting one). Topics whose messages have no header need ``clock: bag``; EP markers without a
    header use the receive time.
    """
    try:
        import rosbags  # noqa: F401
    except ImportError as err:  # pragma: no cover - rosbags is in the 'ros' extra
        raise ImportError("importing ROS bags needs rosbags: pip install 'hapticlearn[ros]'") from err
    path = Path(path)
    spec = resolve_spec(spec, overrides, importer="import_rosbag", options=BAG_OPTIONS)
    modalities = _parse_topics(spec.topics, spec.origin)
    if not path.exists():
        raise ImportValidationError(path, None, "", "no such file or folder")
    folder = path if path.is_dir() and not _is_ros2(path) else path.parent
    label_spec = labels_of(spec, folder)
    collector = Collector(spec.on_error, ImportReport(str(path)))
    pattern = compile_pattern(spec.pattern, spec.origin)
    if path.is_file() or _is_ros2(path):
        infos = file_infos(folder, collector, pattern=pattern, discover=lambda _: [path], what="bags")
    else:
        infos = file_infos(
            folder, collector, pattern=pattern, files_table=spec.files_table, discover=_discover, what="bags"
        )
    collector.report.n_files = len(infos)
    jobs = (
        (
            str(bag),
            info.get("trial") or bag.stem,
            info.get("object") or spec.object or "",
            partial(_read_bag, bag, info, spec, modalities),
        )
        for bag, info in progress(infos, desc="importing bags", verbose=verbose)
    )
    return import_trials(jobs, collector, label_spec, source=str(path), importer="import_rosbag")
