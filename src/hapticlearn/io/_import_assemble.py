"""Trials from pieces: merge the parts of each trial read from different sources, join labels, build the set."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from .._trial import Signal, Trial
from .._trialset import TrialSet
from ..utils import logger
from ._import_errors import Collector, ImportReport, ImportValidationError
from ._import_labels import LabelSpec, read_labels


@dataclass
class Piece:
    """Part of a trial read from one source: some EPs of one trial, plus its object and metadata."""

    file: str
    trial_id: str
    object_id: str
    signals: dict[str, dict[str, Signal]]
    meta: dict[str, Any]
    row: int | None = None


def assemble(pieces: Sequence[Piece], failed: Mapping[str, str], collector: Collector) -> list[Trial]:
    """Merge pieces into trials (by trial id) and check that they agree.

    ``failed`` maps trial ids whose other pieces already failed to the file that failed; the pieces
    of those trials are skipped too and reported, so no part of a trial disappears unseen.
    """
    by_trial: dict[str, list[Piece]] = {}
    for p in pieces:
        by_trial.setdefault(p.trial_id, []).append(p)
    trials: list[Trial] = []
    for trial_id, parts in by_trial.items():
        if trial_id in failed:
            for p in parts:
                collector.problem(
                    ImportValidationError(p.file, p.row, "", f"skipped with trial {trial_id!r}: {failed[trial_id]}"),
                    trial_id,
                    p.object_id,
                )
            continue
        try:
            trials.append(_merge(trial_id, parts))
        except ImportValidationError as err:
            collector.problem(err, trial_id, parts[0].object_id)
            for p in parts:
                if (p.file, p.row) != (err.file, err.row):
                    collector.problem(
                        ImportValidationError(p.file, p.row, "", f"skipped with trial {trial_id!r}: {err}"),
                        trial_id,
                        p.object_id,
                    )
    return trials


def _merge(trial_id: str, parts: Sequence[Piece]) -> Trial:
    first = parts[0]
    signals: dict[str, dict[str, Signal]] = {}
    meta = dict(first.meta)
    sources = []
    for p in parts:
        if p.object_id != first.object_id:
            raise ImportValidationError(
                p.file, p.row, "object", f"trial {trial_id!r} is of object {first.object_id!r} in {first.file}"
            )
        for key, value in p.meta.items():
            if key in meta and meta[key] != value:
                raise ImportValidationError(
                    p.file, p.row, key, f"trial {trial_id!r} has {key}={meta[key]!r} in {first.file}, {value!r} here"
                )
            meta[key] = value
        for ep, mods in p.signals.items():
            if ep in signals:
                raise ImportValidationError(p.file, p.row, "ep", f"trial {trial_id!r} has EP {ep!r} twice")
            signals[ep] = mods
        if p.file not in sources:
            sources.append(p.file)
    meta.setdefault("source", ";".join(Path(s).name for s in sources))
    try:
        return Trial(signals, trial_id=trial_id, object_id=first.object_id, meta=meta)
    except (ValueError, TypeError) as err:
        raise ImportValidationError(first.file, first.row, "", str(err)) from None


def run_piece(
    collector: Collector,
    failed: dict[str, str],
    file: str,
    build: Callable[[], list[Piece]],
    trial_id: str = "",
    object_id: str = "",
) -> list[Piece]:
    """Call ``build``; in skip mode a failure is recorded and its trial marked failed."""
    try:
        return build()
    except ImportValidationError as err:
        collector.problem(err, trial_id, object_id)
        if trial_id:
            failed[trial_id] = str(err)
        return []


def import_trials(
    jobs: Iterable[tuple[str, str, str, Callable[[], list[Piece]]]],
    collector: Collector,
    label_spec: LabelSpec | None,
    *,
    source: str,
    importer: str,
    keep_source: bool = True,
) -> tuple[TrialSet, ImportReport]:
    """Run every job ``(file, trial id, object id, read)``, merge the pieces into trials, join the labels.

    Without ``keep_source`` the trials get no ``source`` metadata (for importers of one table).
    """
    pieces: list[Piece] = []
    failed: dict[str, str] = {}
    for file, trial_id, object_id, read in jobs:
        pieces.extend(run_piece(collector, failed, file, read, trial_id, object_id))
    trials = assemble(pieces, failed, collector)
    if not keep_source:
        for t in trials:
            t.meta.pop("source", None)
    provenance = {"source": source, "importer": importer}
    return finish(trials, label_spec, collector, provenance=provenance), collector.report


def finish(
    trials: list[Trial],
    label_spec: LabelSpec | None,
    collector: Collector,
    *,
    provenance: Mapping[str, str],
) -> TrialSet:
    """Join labels to the trials (labels for objects without trials are a problem) and build the set."""
    objects = None
    multi: dict[str, pd.DataFrame] = {}
    if label_spec is not None:
        objects, multi, lines = read_labels(label_spec, collector)
        present = {t.object_id for t in trials}
        failed_objects = {s.object_id for s in collector.report.skipped if s.object_id and s.trial_id}
        orphan = [o for o in objects.index if o not in present]
        for o in orphan:
            line = int(lines[list(objects.index).index(o)])
            reason = "labels for an object that has no trials"
            if o in failed_objects:
                reason += " (all its trials were skipped)"
            collector.problem(ImportValidationError(label_spec.file, line, label_spec.object_column, reason), "", o)
        if orphan:
            objects = objects.drop(index=orphan)
            multi = {k: v.drop(index=[o for o in orphan if o in v.index]) for k, v in multi.items()}
    trialset = TrialSet(trials, objects=objects, multilabels=multi, provenance=provenance)
    collector.report.n_trials = len(trialset)
    if collector.report.skipped:
        logger.warning(
            "import of %s: %d trials imported, %d trials and %d items skipped (see the import report)",
            collector.report.source,
            len(trialset),
            len(collector.report.skipped_trials),
            len(collector.report.skipped),
        )
    return trialset
