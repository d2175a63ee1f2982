"""The dataset registry, the data home, file checks and checksums.

Each registered dataset is a folder ``<data_home>/<name>`` holding a published corpus exactly as
listed in the registry (relative path and SHA-256 of every file). Nothing here touches the network:
a missing dataset is an error that says which files are expected where and where the original is
published; checksums are verified on demand (:func:`verify_dataset`).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any

from ..utils import progress

__all__ = [
    "DATA_HOME_ENV",
    "DatasetInfo",
    "DatasetNotFoundError",
    "VerifyReport",
    "convert_dataset",
    "dataset_path",
    "get_data_home",
    "get_dataset_info",
    "list_datasets",
    "load_dataset",
    "register_dataset",
    "verify_dataset",
]

#: Environment variable naming the data home (used when no ``data_home`` is passed).
DATA_HOME_ENV = "HAPTICLEARN_DATA"
_DEFAULT_DATA_HOME = "~/hapticlearn_data"
#: How many missing files a "not found" message lists by name.
_MAX_LISTED = 12


class DatasetNotFoundError(FileNotFoundError):
    """A registered dataset (or some of its files) is not in the data home."""


def get_data_home(data_home: str | os.PathLike | None = None) -> Path:
    """The folder that holds the datasets, one sub-folder per dataset name.

    Resolution order (as in MNE and scikit-learn): the explicit ``data_home``, then the
    ``HAPTICLEARN_DATA`` environment variable, then ``~/hapticlearn_data``. ``~`` is expanded. The
    folder is created when it does not exist, so a user can copy datasets into it.

    Parameters
    ----------
    data_home : str or path-like, optional
        An explicit folder; overrides the environment variable.

    Returns
    -------
    Path
        The absolute data home.
    """
    path = _resolve_data_home(data_home)
    path.mkdir(parents=True, exist_ok=True)
    return path


def _resolve_data_home(data_home: str | os.PathLike | None) -> Path:
    """:func:`get_data_home` without creating the folder (for look-ups that must not write)."""
    if data_home is not None and not isinstance(data_home, (str, os.PathLike)):
        raise TypeError(f"data_home must be a path (str or os.PathLike) or None, got {type(data_home).__name__}")
    chosen = os.fspath(data_home) if data_home is not None else os.environ.get(DATA_HOME_ENV) or _DEFAULT_DATA_HOME
    return Path(chosen).expanduser().resolve()


def _data_home_origin(data_home: str | os.PathLike | None) -> str:
    if data_home is not None:
        return "the data_home argument"
    if os.environ.get(DATA_HOME_ENV):
        return f"the {DATA_HOME_ENV} environment variable"
    return f"the default {_DEFAULT_DATA_HOME} ({DATA_HOME_ENV} is not set)"


def _read_checksums(name: str) -> dict[str, str]:
    """Relative path -> SHA-256 from the ``_checksums/<name>.sha256`` file shipped with the package."""
    text = resources.files(__package__).joinpath("_checksums", f"{name}.sha256").read_text(encoding="utf-8")
    files: dict[str, str] = {}
    for line in text.splitlines():
        if line.strip():
            digest, rel = line.split(maxsplit=1)
            files[rel.strip().lstrip("*")] = digest.lower()
    return files


@dataclass(frozen=True)
class DatasetInfo:
    """One registered dataset: what it is, where it comes from, its files and its loader.

    Attributes
    ----------
    name : str
        Registry name; also the folder name under the data home.
    title, description : str
        One line, and a paragraph on content, counts and caveats.
    citation : str
        The papers to cite.
    licence : str
        The licence as found at the source ("none stated" where none is).
    source : str
        Where the original is published (repository and commit).
    kind : str
        ``"trialset"`` (the loader returns a :class:`~hapticlearn.TrialSet`) or ``"features"``.
    loader : callable
        ``loader(data_home=None, **kw)``.
    caveats : tuple of str
        Facts a user must know before drawing conclusions from the data.
    """

    name: str
    title: str
    description: str
    citation: str
    licence: str
    source: str
    kind: str
    loader: Callable[..., Any] = field(repr=False, compare=False)
    caveats: tuple[str, ...] = ()

    @cached_property
    def files(self) -> dict[str, str]:
        """Every file of the dataset: relative path -> SHA-256 (hex)."""
        return _read_checksums(self.name)

    def to_dict(self, *, with_files: bool = False) -> dict[str, Any]:
        """A JSON-ready summary (file list only when ``with_files``)."""
        out: dict[str, Any] = {
            "name": self.name,
            "title": self.title,
            "description": self.description,
            "citation": self.citation,
            "licence": self.licence,
            "source": self.source,
            "kind": self.kind,
            "loader": f"{self.loader.__module__.rsplit('._', 1)[0]}.{self.loader.__name__}",
            "caveats": list(self.caveats),
            "n_files": len(self.files),
        }
        if with_files:
            out["files"] = dict(self.files)
        return out


_REGISTRY: dict[str, DatasetInfo] = {}


def register_dataset(info: DatasetInfo, *, overwrite: bool = False) -> DatasetInfo:
    """Add ``info`` to the registry; refuses to replace an existing name unless ``overwrite=True``."""
    if info.name in _REGISTRY and not overwrite:
        raise ValueError(f"dataset {info.name!r} is already registered; pass overwrite=True to replace it")
    if info.kind not in ("trialset", "features"):
        raise ValueError(f"dataset kind must be 'trialset' or 'features', got {info.kind!r}")
    _REGISTRY[info.name] = info
    return info


def list_datasets() -> list[str]:
    """Names of the registered datasets, sorted."""
    return sorted(_REGISTRY)


def get_dataset_info(name: str) -> DatasetInfo:
    """The registry entry of dataset ``name``."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown dataset {name!r}; registered datasets: {list_datasets()}") from None


def dataset_path(name: str, *, data_home: str | os.PathLike | None = None, check: bool = True) -> Path:
    """The folder of dataset ``name`` (``<data_home>/<name>``).

    With ``check=True`` every registered file must exist there, or :class:`DatasetNotFoundError`
    says which files are expected where and where the original is published. Checksums are not
    computed here (see :func:`verify_dataset`).
    """
    info = get_dataset_info(name)
    folder = _resolve_data_home(data_home) / name
    if check:
        missing = [rel for rel in info.files if not (folder / rel).is_file()]
        if missing:
            raise DatasetNotFoundError(_missing_message(info, folder, missing, _data_home_origin(data_home)))
    return folder


def _missing_message(info: DatasetInfo, folder: Path, missing: list[str], origin: str) -> str:
    n_total = len(info.files)
    if len(missing) == n_total:
        head = f"dataset {info.name!r} not found: none of its {n_total} files is in {folder}"
    else:
        head = f"dataset {info.name!r} is incomplete: {len(missing)} of its {n_total} files are missing from {folder}"
    listed = "\n".join(f"  {folder / rel}" for rel in missing[:_MAX_LISTED])
    more = f"\n  ... and {len(missing) - _MAX_LISTED} more" if len(missing) > _MAX_LISTED else ""
    return (
        f"{head}\n"
        f"(data home {folder.parent}, from {origin}).\n"
        f"Expected layout of {folder}: {_layout(info.files)}.\n"
        f"Missing files:\n{listed}{more}\n"
        f"The full list with SHA-256: `hapticlearn datasets info {info.name} --files`.\n"
        f"The original is published at: {info.source}.\n"
        f"Copy the dataset folder to {folder} (or pass data_home= / set {DATA_HOME_ENV} to the folder "
        f"that contains {info.name}/), then check it with `hapticlearn datasets verify {info.name}`."
    )


def _layout(files: dict[str, str]) -> str:
    """``"a.csv; mat/ (60 files)"``: top-level files by name, folders with their file counts."""
    top: dict[str, int] = {}
    for rel in files:
        head = rel.split("/", 1)[0] + ("/" if "/" in rel else "")
        top[head] = top.get(head, 0) + 1
    return "; ".join(k if not k.endswith("/") else f"{k} ({n} files)" for k, n in top.items())


@dataclass
class VerifyReport:
    """Result of :func:`verify_dataset`: which files are missing or differ from the registry."""

    name: str
    folder: Path
    n_files: int
    n_ok: int = 0
    missing: list[str] = field(default_factory=list)
    mismatched: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.missing and not self.mismatched

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "folder": str(self.folder),
            "n_files": self.n_files,
            "n_ok": self.n_ok,
            "ok": self.ok,
            "missing": self.missing,
            "mismatched": self.mismatched,
        }

    def __str__(self) -> str:
        if self.ok:
            return f"{self.name}: all {self.n_files} files in {self.folder} match their SHA-256"
        lines = [f"{self.name}: {self.n_ok} of {self.n_files} files in {self.folder} match their SHA-256"]
        lines += [f"  missing: {rel}" for rel in self.missing[:_MAX_LISTED]]
        lines += [f"  checksum differs: {rel}" for rel in self.mismatched[:_MAX_LISTED]]
        hidden = max(0, len(self.missing) - _MAX_LISTED) + max(0, len(self.mismatched) - _MAX_LISTED)
        if hidden:
            lines.append(f"  ... and {hidden} more")
        return "\n".join(lines)


def _sha256(path: Path, chunk: int = 1 << 20) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            digest.update(block)
    return digest.hexdigest()


def verify_dataset(
    name: str, *, data_home: str | os.PathLike | None = None, verbose: bool | None = None
) -> VerifyReport:
    """Check every file of dataset ``name`` against its registered SHA-256.

    Returns a :class:`VerifyReport` (``report.ok``, ``report.missing``, ``report.mismatched``);
    it never raises for missing or changed files, so a caller can print the whole picture.
    """
    info = get_dataset_info(name)
    folder = dataset_path(name, data_home=data_home, check=False)
    report = VerifyReport(name=name, folder=folder, n_files=len(info.files))
    for rel, expected in progress(info.files.items(), desc=f"verifying {name}", verbose=verbose):
        path = folder / rel
        if not path.is_file():
            report.missing.append(rel)
        elif _sha256(path) != expected:
            report.mismatched.append(rel)
        else:
            report.n_ok += 1
    return report


def load_dataset(name: str, *, data_home: str | os.PathLike | None = None, **kwargs: Any) -> Any:
    """Load dataset ``name`` with its registered loader (keyword arguments are passed on)."""
    return get_dataset_info(name).loader(data_home=data_home, **kwargs)


def convert_dataset(
    name: str,
    fname: str | os.PathLike,
    *,
    data_home: str | os.PathLike | None = None,
    overwrite: bool = False,
    compression: str | None = "default",
    **kwargs: Any,
) -> Path:
    """Load dataset ``name`` and write it to the hapticlearn HDF5 format in one call.

    ``compression`` as in :meth:`TrialSet.save` (``"default"``: the measured ``hapticlearn.io.DEFAULT_COMPRESSION``).

    Only datasets of kind ``"trialset"`` can be converted; the feature tables of
    ``phac2-penn-bolt-features`` are not signals (save them with ``DataFrame.to_csv``).
    The write is atomic and refuses an existing file unless ``overwrite=True``.
    """
    info = get_dataset_info(name)
    if info.kind != "trialset":
        raise ValueError(
            f"dataset {name!r} holds {info.kind}, not recorded signals, so it has no TrialSet to convert; "
            "use the loader's tables (for example `.static.to_csv(...)`) instead"
        )
    path = Path(fname)
    if path.exists() and not overwrite:  # fail before the (possibly long) load
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    trials = info.loader(data_home=data_home, **kwargs)
    return trials.save(path, overwrite=overwrite, compression=compression)
