"""Corpora larger than memory: a folder of TrialSet HDF5 shards opened as one lazy TrialSet.

A *corpus* is a folder of hapticlearn HDF5 files (``shard-00000.h5``, ``shard-00001.h5``…) and a
manifest ``corpus.json`` written last by :func:`write_corpus`. :func:`open_corpus` (and
:func:`~hapticlearn.io.read_trialset` given a folder) opens every shard with ``preload=False``, checks
that the shards agree and returns one :class:`ShardedTrialSet`: a :class:`~hapticlearn.TrialSet`
whose signals stay on disk until used and that knows where each shard starts.
:func:`transform_by_shard` runs a fitted transformer over it one shard (or batch) at a time, so only
one shard's signals are in memory at once. Layout and rules: ``docs/corpora.md``.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pandas as pd

from .._trialset import TrialSet, _merge_tables, merge_provenance
from .._version import __version__
from ..utils._logging import logger, progress
from ._hdf5_atomic import clean_stale_temps, new_temp, publish
from ._hdf5_common import SUFFIXES, FormatError, close_handle

__all__ = [
    "CORPUS_FORMAT",
    "CORPUS_VERSION",
    "MANIFEST_NAME",
    "ShardedTrialSet",
    "open_corpus",
    "write_corpus",
    "transform_by_shard",
    "shard_name",
]

MANIFEST_NAME = "corpus.json"
CORPUS_FORMAT = "hapticlearn.corpus"
CORPUS_VERSION = 1


def shard_name(index: int) -> str:
    """File name of shard ``index`` as :func:`write_corpus` writes it (zero-padded, so names sort in order)."""
    return f"shard-{index:05d}.h5"


# -- the combined TrialSet -----------------------------------------------------------------------
class ShardedTrialSet(TrialSet):
    """A :class:`~hapticlearn.TrialSet` made of shards on disk; behaves exactly like one.

    Indexing, labels, groups, ``to_array`` and iteration are those of ``TrialSet`` (a subset is a
    plain ``TrialSet``). What it adds is where each shard lies: :attr:`shard_paths`,
    :attr:`shard_bounds` and :meth:`iter_shards`, which :func:`transform_by_shard` uses.
    """

    def __init__(
        self,
        trials: Sequence[Any],
        *,
        shard_paths: Sequence[str | Path] = (),
        shard_bounds: Sequence[tuple[int, int]] = (),
        **kwargs: Any,
    ) -> None:
        super().__init__(trials, **kwargs)
        self.shard_paths = [Path(p) for p in shard_paths]
        self.shard_bounds = [(int(a), int(b)) for a, b in shard_bounds]
        if len(self.shard_paths) != len(self.shard_bounds):
            raise ValueError(f"{len(self.shard_paths)} shard paths for {len(self.shard_bounds)} shard bounds")

    @property
    def n_shards(self) -> int:
        """Number of shards."""
        return len(self.shard_paths)

    def iter_shards(self) -> Iterator[tuple[Path, TrialSet]]:
        """Yield ``(path, trials)`` for each shard in order; ``trials`` is a lazy view (nothing is read)."""
        for path, (start, stop) in zip(self.shard_paths, self.shard_bounds):
            yield path, self[start:stop]

    def __repr__(self) -> str:
        return super().__repr__()[:-1] + f" | {self.n_shards} shards>"


# -- manifest ------------------------------------------------------------------------------------
def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _read_manifest(folder: Path) -> list[dict[str, Any]] | None:
    """The shard entries of ``folder/corpus.json``, checked; ``None`` when there is no manifest."""
    mpath = folder / MANIFEST_NAME
    if not mpath.exists():
        return None
    try:
        manifest = json.loads(mpath.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise FormatError(f"{mpath}: not a readable JSON manifest ({err})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != CORPUS_FORMAT:
        raise FormatError(f"{mpath}: field 'format' must be {CORPUS_FORMAT!r}")
    if manifest.get("version") != CORPUS_VERSION:
        raise FormatError(
            f"{mpath}: field 'version' is {manifest.get('version')!r}; this hapticlearn reads {CORPUS_VERSION}"
        )
    shards = manifest.get("shards")
    if not isinstance(shards, list) or not shards:
        raise FormatError(f"{mpath}: field 'shards' must be a non-empty list")
    seen: set[str] = set()
    for i, entry in enumerate(shards):
        if not isinstance(entry, dict) or not isinstance(entry.get("file"), str):
            raise FormatError(f"{mpath}: shards[{i}] must be an object with a 'file' name")
        name = entry["file"]
        if Path(name).name != name or Path(name).suffix.lower() not in SUFFIXES:
            raise FormatError(f"{mpath}: shards[{i}]: {name!r} is not a shard file name in this folder")
        if name in seen:
            raise FormatError(f"{mpath}: shards[{i}]: {name!r} is listed twice")
        seen.add(name)
        for key in ("n_trials", "size"):
            if not isinstance(entry.get(key), int) or isinstance(entry.get(key), bool) or entry[key] < 0:
                raise FormatError(f"{mpath}: shards[{i}] ({name}): field {key!r} must be an integer >= 0")
    return shards


def _shard_files(
    source: str | Path | Sequence[str | Path],
) -> tuple[list[Path], list[dict[str, Any]] | None, Path | None]:
    """The shard paths in their order, the manifest entries (or None) and the folder (or None)."""
    if isinstance(source, (str, os.PathLike)):
        folder = Path(source)
        if not folder.exists():
            raise FileNotFoundError(f"{folder} does not exist")
        if not folder.is_dir():
            return [folder], None, None
        entries = _read_manifest(folder)
        if entries is None:
            paths = sorted(
                (p for p in folder.iterdir() if p.suffix.lower() in SUFFIXES and not p.name.startswith(".")),
                key=lambda p: p.name,
            )
            if not paths:
                raise FileNotFoundError(f"{folder}: no {MANIFEST_NAME} and no shard files ({'/'.join(SUFFIXES)})")
            return paths, None, folder
        paths = [folder / e["file"] for e in entries]
        for path, entry in zip(paths, entries):
            if not path.exists():
                raise FileNotFoundError(f"{folder / MANIFEST_NAME} lists shard {entry['file']!r}, which is missing")
            size = path.stat().st_size
            if size != entry["size"]:
                raise FormatError(
                    f"{path}: {size} bytes, but {MANIFEST_NAME} records {entry['size']}"
                    " (the shard changed since it was written)"
                )
        listed = {e["file"] for e in entries}
        extra = sorted(
            p.name
            for p in folder.iterdir()
            if p.suffix.lower() in SUFFIXES and not p.name.startswith(".") and p.name not in listed
        )
        if extra:
            warnings.warn(
                f"{folder}: shard files not in {MANIFEST_NAME} are ignored: {extra[:5]}", UserWarning, stacklevel=3
            )
        return paths, entries, folder
    paths = [Path(p) for p in source]
    if not paths:
        raise ValueError("open_corpus: empty list of shard paths")
    for p in paths:
        if not p.is_file():
            raise FileNotFoundError(f"shard {p} does not exist")
    if len({p.resolve() for p in paths}) != len(paths):
        raise ValueError("open_corpus: a shard path is listed twice")
    return paths, None, None


# -- checking that shards agree ------------------------------------------------------------------
def _schema_version(path: Path) -> int:
    try:
        with h5py.File(path, "r") as f:
            return int(f.attrs.get("schema_version", -1))
    except (OSError, TypeError, ValueError) as err:
        raise FormatError(f"{path}: cannot read the attribute 'schema_version' ({err})") from None


def _signature(trials: TrialSet) -> dict[tuple[str, str], tuple[tuple[float, ...], tuple[str, ...]]]:
    """(EP, modality) -> (sampling rates, channel names), from the tables only (no signal is read)."""
    rates: dict[tuple[str, str], set[float]] = {}
    channels: dict[tuple[str, str], tuple[str, ...]] = {}
    for t in trials:
        for ep, mods in t.signals.items():
            for mod, sig in mods.items():
                rates.setdefault((ep, mod), set()).add(sig.sfreq)
                channels.setdefault((ep, mod), sig.ch_names)
    return {k: (tuple(sorted(rates[k])), channels[k]) for k in rates}


def _dtype_kind(column: pd.Series) -> str:
    if pd.api.types.is_bool_dtype(column):
        return "bool"
    if pd.api.types.is_numeric_dtype(column):
        return "number"
    return "text"


class _Agreement:
    """Checks every shard against the first: format version, signals, channels, rates, label columns."""

    def __init__(self, path: Path, version: int, ts: TrialSet) -> None:
        self.path, self.version, self.signature = path, version, _signature(ts)
        self.objects = {c: _dtype_kind(ts.objects[c]) for c in ts.objects.columns}
        self.multilabels = {k: list(v.columns) for k, v in ts.multilabels.items()}

    def check(self, path: Path, version: int, ts: TrialSet) -> None:
        first = self.path.name
        if version != self.version:
            raise FormatError(f"{path}: schema_version {version}, but {first} has {self.version}")
        sig = _signature(ts)
        if set(sig) != set(self.signature):
            extra = sorted(set(sig) - set(self.signature))
            lost = sorted(set(self.signature) - set(sig))
            raise FormatError(
                f"{path}: signals (EP, modality) differ from {first}'s: extra {extra[:5]}, missing {lost[:5]}"
            )
        for (ep, mod), (rates, chs) in sig.items():
            ref_rates, ref_chs = self.signature[(ep, mod)]
            if chs != ref_chs:
                raise FormatError(
                    f"{path}: EP {ep!r}, modality {mod!r}: channels {list(chs)} differ from {first}'s {list(ref_chs)}"
                )
            if rates != ref_rates:
                raise FormatError(
                    f"{path}: EP {ep!r}, modality {mod!r}: sampling rates {list(rates)} Hz"
                    f" differ from {first}'s {list(ref_rates)} Hz"
                )
        objects = {c: _dtype_kind(ts.objects[c]) for c in ts.objects.columns}
        if list(objects) != list(self.objects):
            raise FormatError(f"{path}: label columns {list(objects)} differ from {first}'s {list(self.objects)}")
        for col, kind in objects.items():
            if kind != self.objects[col] and ts.objects[col].notna().any():
                raise FormatError(
                    f"{path}: label column {col!r} holds {kind} values, {first}'s holds {self.objects[col]}"
                )
        multi = {k: list(v.columns) for k, v in ts.multilabels.items()}
        if list(multi) != list(self.multilabels):
            raise FormatError(f"{path}: multilabel tasks {list(multi)} differ from {first}'s {list(self.multilabels)}")
        for task, labels in multi.items():
            if labels != self.multilabels[task]:
                raise FormatError(
                    f"{path}: multilabel task {task!r}: labels {labels} differ from {first}'s {self.multilabels[task]}"
                )


class _ShardStream:
    """Opens the shards of a corpus one after the other, checking each against those before it.

    Iterating yields ``(path, trials)``; only the current shard's tables are held (plus every trial
    id seen, for the uniqueness check, and the merged object and multilabel tables, which are small),
    so :func:`transform_by_shard` can walk a corpus of any size.
    """

    def __init__(self, source: str | Path | Sequence[str | Path], *, preload: bool, verify: bool) -> None:
        self.paths, self.entries, self.folder = _shard_files(source)
        self.preload, self.verify = preload, verify
        self.objects: pd.DataFrame | None = None
        self.multilabels: dict[str, pd.DataFrame] = {}

    def _merge(self, table: pd.DataFrame, old: pd.DataFrame | None, path: Path, what: str) -> pd.DataFrame:
        if old is None:
            return table
        try:
            return _merge_tables([old, table], what)
        except ValueError as err:  # an object in two shards with different labels
            raise FormatError(f"{path}: {err} (an earlier shard has other values)") from None

    def __iter__(self) -> Iterator[tuple[Path, TrialSet]]:
        from ._hdf5 import read_trialset

        owner: dict[str, Path] = {}
        agreement: _Agreement | None = None
        for k, path in enumerate(self.paths):
            entry = self.entries[k] if self.entries is not None else None
            if self.verify and entry is not None and entry.get("sha256") is not None:
                if _sha256(path) != entry["sha256"]:
                    raise FormatError(f"{path}: SHA-256 differs from the one in {MANIFEST_NAME} (damaged or replaced)")
            ts = read_trialset(path, preload=self.preload)
            if entry is not None and len(ts) != entry["n_trials"]:
                raise FormatError(f"{path}: {len(ts)} trials, but {MANIFEST_NAME} records {entry['n_trials']}")
            version = _schema_version(path)
            if agreement is None:
                agreement = _Agreement(path, version, ts)
            else:
                agreement.check(path, version, ts)
            for tid in ts.trial_ids:
                other = owner.setdefault(tid, path)
                if other is not path:
                    raise ValueError(f"trial id {tid!r} is in two shards: {other} and {path}")
            self.objects = self._merge(ts.objects, self.objects, path, "objects table")
            for task, table in ts.multilabels.items():
                self.multilabels[task] = self._merge(
                    table, self.multilabels.get(task), path, f"multilabel task {task!r}"
                )
            yield path, ts


# -- opening -------------------------------------------------------------------------------------
def open_corpus(
    source: str | Path | Sequence[str | Path],
    *,
    preload: bool = False,
    verify: bool = False,
    verbose: bool | None = None,
) -> ShardedTrialSet:
    """Open a folder of TrialSet HDF5 shards (or a list of shard files) as one lazy TrialSet.

    Parameters
    ----------
    source : path or sequence of paths
        A corpus folder, one shard file, or shard files in the order wanted. In a folder the
        manifest ``corpus.json`` gives the shards and their order when present (each listed shard
        must exist and have the recorded size); without it every ``*.h5`` / ``*.hdf5`` file is a
        shard, in file-name order.
    preload : bool, default=False
        Read every signal into memory now. By default only the tables are read; signals stay on
        disk until accessed.
    verify : bool, default=False
        Also check each shard's SHA-256 against the manifest (reads every byte once).
    verbose : bool, optional
        Show a progress bar over the shards.

    Returns
    -------
    ShardedTrialSet
        Trials in shard order; trial ids unique across shards.

    Raises
    ------
    FormatError
        Shards that disagree (schema version, (EP, modality) blocks, channels, sampling rates,
        label columns, multilabel labels, an object's labels), naming the shard and the field; a
        manifest that does not match the folder.
    ValueError
        A trial id in two shards, naming both.
    """
    shards = _ShardStream(source, preload=preload, verify=verify)
    parts = [ts for _, ts in progress(shards, desc="opening shards", total=len(shards.paths), verbose=verbose)]
    paths, folder = shards.paths, shards.folder
    objects, multilabels = shards.objects, shards.multilabels
    images: dict[str, dict[str, Any]] = {}
    for ts in parts:  # an object in several shards: its images are stored in each; the first copy is used
        for obj, views in ts.object_images.items():
            merged = images.setdefault(obj, {})
            for view, image in views.items():
                merged.setdefault(view, image)
    provenance = merge_provenance([ts.provenance for ts in parts])  # as TrialSet.concatenate
    bounds, start = [], 0
    for ts in parts:
        bounds.append((start, start + len(ts)))
        start += len(ts)
    logger.info("opened %d shards, %d trials%s", len(paths), start, f" from {folder}" if folder else "")
    return ShardedTrialSet(
        [t for ts in parts for t in ts],
        objects=objects,
        multilabels=multilabels,
        object_images=images,
        provenance=provenance,
        shard_paths=paths,
        shard_bounds=bounds,
    )


# -- writing -------------------------------------------------------------------------------------
def _chunks(trials: TrialSet, n_shards: int) -> Iterator[TrialSet]:
    for idx in np.array_split(np.arange(len(trials)), n_shards):
        yield trials[idx]


def write_corpus(
    trials: TrialSet | Iterable[TrialSet],
    folder: str | Path,
    *,
    n_shards: int | None = None,
    overwrite: bool = False,
    compression: str | None = "default",
    verbose: bool | None = None,
) -> Path:
    """Write a corpus folder: one HDF5 shard per part, each written atomically, then the manifest.

    Parameters
    ----------
    trials : TrialSet or iterable of TrialSet
        A TrialSet, cut into ``n_shards`` contiguous shards of (nearly) equal trial counts, trial
        order kept; or an iterable (a generator) of TrialSets, one shard each, written as they come
        so the whole corpus is never in memory.
    folder : path
        The corpus folder; created if needed.
    n_shards : int, optional
        Number of shards for a TrialSet (default 1); not allowed with an iterable.
    overwrite : bool, default=False
        Replace an existing corpus in ``folder``. Without it a folder holding a manifest or shard
        files is an error and nothing is written. With it, the old manifest is removed first and
        old shards that the new corpus does not reuse are deleted after the new manifest is written.
    compression : str or None, default="default"
        Per-shard compression, as in :meth:`TrialSet.save`.

    Returns
    -------
    Path
        The manifest ``folder/corpus.json``. Shards are ``shard-00000.h5``, ``shard-00001.h5``…;
        the manifest records each shard's file name, trial and object counts, size and SHA-256.
    """
    from ._hdf5 import DEFAULT_COMPRESSION, write_trialset

    folder = Path(folder)
    if isinstance(trials, TrialSet):
        n = 1 if n_shards is None else n_shards
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n_shards must be an integer >= 1, got {n_shards!r}")
        if n > len(trials):
            raise ValueError(f"n_shards={n} is more than the {len(trials)} trials; every shard needs a trial")
        parts: Iterable[TrialSet] = _chunks(trials, int(n))
    elif n_shards is not None:
        raise ValueError("n_shards applies to a TrialSet; an iterable of TrialSets gives one shard per item")
    else:
        parts = trials
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(f"{folder} exists and is not a folder")
    old = (
        sorted(
            p
            for p in folder.glob("*")
            if p.name == MANIFEST_NAME or (p.suffix.lower() in SUFFIXES and not p.name.startswith("."))
        )
        if folder.exists()
        else []
    )
    if old and not overwrite:
        raise FileExistsError(f"{folder} already holds a corpus ({old[0].name}…); pass overwrite=True to replace it")
    folder.mkdir(parents=True, exist_ok=True)
    manifest_path = folder / MANIFEST_NAME
    manifest_path.unlink(missing_ok=True)  # a half-replaced corpus must not look complete
    filt = DEFAULT_COMPRESSION if compression == "default" else compression
    entries: list[dict[str, Any]] = []
    seen_ids: dict[str, str] = {}
    for k, part in enumerate(progress(parts, desc="writing shards", verbose=verbose)):
        if not isinstance(part, TrialSet):
            raise TypeError(f"shard {k}: expected a TrialSet, got {type(part).__name__}")
        if not len(part):
            raise ValueError(f"shard {k} is empty; every shard needs a trial")
        for tid in part.trial_ids:
            if seen_ids.setdefault(tid, shard_name(k)) != shard_name(k):
                raise ValueError(f"trial id {tid!r} is in two shards: {seen_ids[tid]} and {shard_name(k)}")
        path = write_trialset(part, folder / shard_name(k), overwrite=overwrite, compression=filt)
        entries.append(
            {
                "file": path.name,
                "n_trials": len(part),
                "n_objects": part.n_objects,
                "size": path.stat().st_size,
                "sha256": _sha256(path),
            }
        )
        logger.info("wrote %s (%d trials)", path, len(part))
    if not entries:
        raise ValueError("write_corpus: no shards to write (empty iterable)")
    manifest = {
        "format": CORPUS_FORMAT,
        "version": CORPUS_VERSION,
        "hapticlearn_version": __version__,
        "n_trials": sum(e["n_trials"] for e in entries),
        "shards": entries,
    }
    clean_stale_temps(manifest_path)
    tmp = new_temp(manifest_path)
    try:
        tmp.write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
        publish(tmp, manifest_path, overwrite=False)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    written = {e["file"] for e in entries}
    for p in old:  # overwrite=True: shards of the old corpus beyond the new count
        if p.name != MANIFEST_NAME and p.name not in written:
            p.unlink(missing_ok=True)
    return manifest_path


# -- computing features shard by shard -----------------------------------------------------------
def transform_by_shard(
    transformer: Any,
    corpus: TrialSet | str | Path | Sequence[str | Path],
    *,
    batch: int | None = None,
    verbose: bool | None = None,
) -> np.ndarray | pd.DataFrame:
    """Run a fitted transformer over a corpus one shard (or ``batch`` trials) at a time; stack the results.

    Only the part being transformed has its signals in memory (the signals of a lazy corpus are
    read as the transformer touches them and dropped after), so peak memory is that of one shard,
    whatever the corpus size (``benchmarks/bench_shards.py``).

    Parameters
    ----------
    transformer : fitted estimator with ``transform``
        E.g. :class:`~hapticlearn.features.ChannelStatistics` fitted on a sample of the corpus.
    corpus : TrialSet or path(s)
        A TrialSet (a :class:`ShardedTrialSet` from :func:`open_corpus`, or any other), or what
        :func:`open_corpus` opens. Given paths, the shards are opened one at a time (and checked
        against each other as :func:`open_corpus` checks them), so not even the tables of the
        whole corpus are held: the bounded way for a corpus of any size.
    batch : int, optional
        Trials per call to ``transform``. Default: one shard per call for a
        :class:`ShardedTrialSet`, 256 trials otherwise.

    Returns
    -------
    ndarray of shape (n_trials, n_features), or a DataFrame when the transformer outputs pandas
        Rows in corpus order, equal to ``transformer.transform(corpus)``.
    """
    from sklearn.utils.validation import check_is_fitted

    if not hasattr(transformer, "transform"):
        raise TypeError(f"{type(transformer).__name__} has no transform method")
    check_is_fitted(transformer)
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, (int, np.integer)) or batch < 1):
        raise ValueError(f"batch must be an integer >= 1, got {batch!r}")
    outputs = []
    if not isinstance(corpus, TrialSet):  # a folder or files: one shard open at a time, checked as it comes
        stream = _ShardStream(corpus, preload=False, verify=False)
        for path, shard in progress(stream, desc="features by shard", total=len(stream.paths), verbose=verbose):
            step = len(shard) if batch is None else int(batch)
            outputs.extend(transformer.transform(shard[a : a + step]) for a in range(0, len(shard), step))
            close_handle(str(path.resolve()))  # HDF5 keeps caches per open file: release them with the shard
    else:
        if not len(corpus):
            raise ValueError("transform_by_shard on an empty corpus")
        if batch is None and isinstance(corpus, ShardedTrialSet) and corpus.n_shards:
            bounds = corpus.shard_bounds
        else:
            step = 256 if batch is None else int(batch)
            bounds = [(a, min(a + step, len(corpus))) for a in range(0, len(corpus), step)]
        paths = corpus.shard_paths if bounds is getattr(corpus, "shard_bounds", None) else [None] * len(bounds)
        for (start, stop), path in zip(progress(bounds, desc="features by shard", verbose=verbose), paths):
            outputs.append(transformer.transform(corpus[start:stop]))
            if path is not None:  # reopened on demand if the corpus is read again
                close_handle(str(path.resolve()))
    if isinstance(outputs[0], pd.DataFrame):
        return pd.concat(outputs, ignore_index=True)
    return np.concatenate([np.asarray(o) for o in outputs], axis=0)
