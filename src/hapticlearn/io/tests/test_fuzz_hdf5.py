"""Fuzzing the HDF5 reader: corrupted TrialSet files must give ``FormatError``, never another exception or silence.

Hypothesis generates corruptions of small valid files (four of schema 2, the schema-1 fixture):
truncations, byte flips anywhere in the file (structure and data), and h5py-level edits that break the
schema (deleted or dangling datasets, wrong dtypes and lengths, duplicate ids, NaN samples, bad UTF-8,
deeply nested JSON, bad schema versions). Each corrupted file is read
twice (``preload=True``, and ``preload=False`` followed by ``load()``) in a worker subprocess, so a crash of
the process is counted rather than fatal. Every read is classified:

- ``documented``: :class:`~hapticlearn.io.FormatError`;
- ``intact``: read without error and equal to the original (the corruption touched nothing that is read);
- ``undocumented``: any other exception;
- ``silent``: read without error but different from the original (an invalid file accepted);
- ``crash``: the worker process died;
- ``v1_unchecksummed``: a byte flip (or an image row added or dropped) in the schema-1 file read as
  different data: version 1 has no checksums and no stored image shapes (the reason for version 2), so
  this is a known limit, counted apart.

Profile from ``HAPTICLEARN_FUZZ_PROFILE``: ``fast`` (default, in ``make test``: 250 fixed-seed cases; asserts
zero undocumented, silent and crash) or ``long`` (``make fuzz``: 10,000 cases; prints the counts, same asserts).
"""

from __future__ import annotations

import collections
import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hapticlearn import Signal, Trial, TrialSet

PROFILE = os.environ.get("HAPTICLEARN_FUZZ_PROFILE", "fast")
N_CASES = {"fast": 250, "long": 10_000}[PROFILE]

pytestmark = pytest.mark.fuzz


def _base_trialsets() -> list[tuple[TrialSet, str | None]]:
    """Small valid TrialSets covering every part of the schema, and the compression each is saved with."""
    rng = np.random.default_rng(7)
    trials = []
    for i, obj in enumerate(["cork", "foam", "cork", "felt"]):
        signals = {
            "squeeze": {
                "biotac0": Signal(rng.integers(0, 4000, (3, 16)).astype(float), 100.0, ["PDC", "TDC", "E1"], None, "b"),
                "biotac0_pac": Signal(rng.normal(size=(1, 32)), 2200.0, ["PAC"], ["counts"], "biotac"),
            },
            "slide": {"gripper": Signal(rng.normal(size=(2, 8)), 50.0, ["width", "force"], ["m", "N"])},
        }
        images = {"tactile": rng.integers(0, 255, (4, 5), dtype=np.uint8)} if i % 2 == 0 else {}
        meta = {"trial_index": i, "speed": 0.5 * i, "finger": "index", "ok": bool(i % 2)}
        trials.append(Trial(signals, trial_id=f"{obj}_t{i:02d}", object_id=obj, images=images, meta=meta))
    objects = pd.DataFrame(
        {"category": ["natural", None, "textile"], "hardness": [2, 5, 1], "stiffness": [0.25, np.nan, 3.0]},
        index=["cork", "foam", "felt"],
    )
    adjectives = pd.DataFrame({"soft": [0, 1, 1], "porous": [1, 1, 0]}, index=["cork", "foam", "felt"])
    full = TrialSet(
        trials,
        objects=objects,
        multilabels={"adjectives": adjectives},
        object_images={
            "foam": {"front": rng.integers(0, 255, (3, 3, 3), dtype=np.uint8)},
            "felt": {"top": rng.random((2, 2))},
        },
        provenance={"source": "fuzz base", "licence": "CC0"},
    )
    bare = TrialSet([Trial({"tap": {"m": Signal(rng.normal(size=(1, 6)), 10.0, ["x"])}}, trial_id="t", object_id="o")])
    return [(full, None), (full, "lzf"), (full, "gzip"), (bare, None)]


_WORKER = textwrap.dedent(
    """
    import sys, traceback
    import numpy as np
    from hapticlearn import read_trialset
    from hapticlearn.io import FormatError

    def same(a, b):
        if a != b or a.provenance != b.provenance or list(a.multilabels) != list(b.multilabels):
            return False
        if not a.objects.equals(b.objects) or list(a.objects.dtypes) != list(b.objects.dtypes):
            return False
        if any(not a.multilabels[k].equals(b.multilabels[k]) for k in a.multilabels):
            return False
        if [(k, type(v)) for t in a for k, v in t.meta.items()] != [(k, type(v)) for t in b for k, v in t.meta.items()]:
            return False
        if a.object_images.keys() != b.object_images.keys():
            return False
        return all(
            a.object_images[o].keys() == b.object_images[o].keys()
            and all(np.array_equal(a.object_image(o, v), b.object_image(o, v)) for v in a.object_images[o])
            for o in a.object_images
        )

    originals = [read_trialset(p) for p in sys.argv[1:]]
    for line in sys.stdin:
        base, path = line.split(" ", 1)
        path = path.strip()
        out = []
        for preload in (True, False):
            try:
                ts = read_trialset(path, preload=preload)
                ts = ts.load()
                out.append("intact" if same(ts, originals[int(base)]) else "silent")
            except FormatError:
                out.append("documented")
            except BaseException as err:
                detail = (type(err).__name__ + ":" + str(err).replace(chr(10), " ")[:200]).replace(" ", "_")
                out.append("undocumented=" + detail)
        print(" ".join(out), flush=True)
    """
)


class _Worker:
    """A reader subprocess fed one corrupted file per line; restarted (and the case counted a crash) if it dies."""

    def __init__(self, bases: list[Path]) -> None:
        self.bases = bases
        self.proc: subprocess.Popen | None = None

    def _start(self) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-c", _WORKER, *map(str, self.bases)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )

    def classify(self, base: int, path: Path) -> list[str]:
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        assert self.proc is not None and self.proc.stdin is not None and self.proc.stdout is not None
        try:
            self.proc.stdin.write(f"{base} {path}\n")
            self.proc.stdin.flush()
            line = self.proc.stdout.readline()
        except BrokenPipeError:
            line = ""
        if not line:
            self.proc.wait()
            self.proc = None
            return ["crash", "crash"]
        return line.split()

    def close(self) -> None:
        if self.proc is not None:
            self.proc.stdin.close()  # type: ignore[union-attr]
            self.proc.wait(timeout=30)


def _datasets(path: Path) -> list[str]:
    names: list[str] = []
    with h5py.File(path) as f:
        f.visititems(lambda name, node: names.append(name) if isinstance(node, h5py.Dataset) else None)
    return sorted(names)


# -- schema-breaking h5py edits ---------------------------------------------------------------------
def _replace(f: h5py.File, name: str, data) -> None:
    attrs = dict(f[name].attrs)
    del f[name]
    ds = f.create_dataset(name, data=data)
    for k, v in attrs.items():
        ds.attrs[k] = v


def _edit(f: h5py.File, name: str, op: str, k: int) -> bool:
    """Apply ``op`` to dataset ``name``; False when it does not apply (the case is then a plain read)."""
    ds = f[name]
    values = ds[()]
    is_column = "/columns/" in name or re.search(r"^objects/c\d{4}$|^multilabels/.+/c\d{4}$", name) is not None
    if op == "delete":
        del f[name]
    elif op == "dangling_link":
        del f[name]
        f[name] = h5py.SoftLink("/nowhere")
    elif op == "group":
        del f[name]
        f.create_group(name)
    elif op == "drop_row" and values.ndim >= 1 and len(values) > 0:
        _replace(f, name, values[:-1])
    elif op == "extra_row" and values.ndim >= 1 and len(values) > 0:
        _replace(f, name, np.concatenate([values, values[-1:]]))
    elif op == "as_text" and values.dtype.kind != "S":
        _replace(f, name, np.full(values.shape, b"5", dtype="S1"))
    elif op == "as_float" and values.dtype.kind == "S" and not is_column:
        _replace(f, name, np.zeros(values.shape))
    elif op == "as_complex" and values.dtype.kind == "f" and not is_column:
        _replace(f, name, values.astype(np.complex128))
    elif op == "as_bool" and values.dtype.kind in "iuf" and not is_column:
        _replace(f, name, values != 0)
    elif op == "nan" and values.dtype.kind == "f" and values.size and not is_column:
        values = values.copy()
        values.flat[k % values.size] = np.nan
        _replace(f, name, values)
    elif op == "negative" and values.dtype.kind == "i" and values.size and not is_column and "shape" not in name:
        values = values.copy()
        values.flat[k % values.size] = -1 - k
        _replace(f, name, values)
    elif op == "duplicate" and values.ndim == 1 and len(values) > 1 and name.endswith(("_id", "column_names")):
        values = values.copy()
        values[1] = values[0]
        _replace(f, name, values)
    elif op == "bad_utf8" and values.dtype.kind == "S" and values.size:
        values = values.astype(f"S{max(values.dtype.itemsize, 2)}")
        values.flat[k % values.size] = b"\xff\xfe"
        _replace(f, name, values)
    elif op == "deep_json" and values.dtype.kind == "S" and values.size:
        values = values.astype("S100000")
        values.flat[k % values.size] = b"[" * 50_000 + b"]" * 50_000
        _replace(f, name, values)
    elif op == "empty_text" and values.dtype.kind == "S" and values.size and name.endswith(("_id", "ep", "modality")):
        values = values.copy()
        values.flat[k % values.size] = b""
        _replace(f, name, values)
    elif op == "scalar":
        del f[name]
        f.create_dataset(name, data=values.flat[0] if values.size else 0)
    else:
        return False
    return True


_ROOT_EDITS = [
    ("schema_version", 1.9),
    ("schema_version", "2"),
    ("schema_version", 3),
    ("schema_version", True),
    ("schema_version", 1),
    ("schema_version", np.array([2, 2])),
    ("format", "something.else"),
    ("format", 7),
]
_OPS = [
    "delete", "dangling_link", "group", "drop_row", "extra_row", "as_text", "as_float", "as_complex", "as_bool",
    "nan", "negative", "duplicate", "bad_utf8", "deep_json", "empty_text", "scalar",
]  # fmt: skip


class _Corpus(dict):
    """The base files, their bytes and dataset names, the worker and the counts (short repr for hypothesis)."""

    def __repr__(self) -> str:
        return f"<fuzz corpus of {len(self['bases'])} base files>"


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz_bases")
    bases = [ts.save(folder / f"base{i}.h5", compression=c) for i, (ts, c) in enumerate(_base_trialsets())]
    bases.append(folder / "v1.h5")  # a schema-1 file: the version-1 reader is fuzzed too
    bases[-1].write_bytes((Path(__file__).parent / "data" / "v1_small.h5").read_bytes())
    worker = _Worker(bases)
    counts: collections.Counter = collections.Counter()
    examples: dict[str, str] = {}
    yield _Corpus(
        {
            "bases": bases,
            "bytes": [b.read_bytes() for b in bases],
            "datasets": [_datasets(b) for b in bases],
            "worker": worker,
            "counts": counts,
            "examples": examples,
            "folder": tmp_path_factory.mktemp("fuzz_cases"),
        }
    )
    worker.close()


@st.composite
def corruptions(draw, n_bases: int):
    base = draw(st.integers(0, n_bases - 1))
    kind = draw(st.sampled_from(["truncate", "flip", "flip", "edit", "edit", "edit", "root"]))
    if kind == "truncate":
        return base, kind, draw(st.floats(0.0, 0.999))
    if kind == "flip":
        return base, kind, draw(st.lists(st.tuples(st.floats(0.0, 0.999), st.integers(1, 255)), min_size=1, max_size=4))
    if kind == "root":
        return base, kind, draw(st.integers(0, len(_ROOT_EDITS) - 1))
    return base, kind, (draw(st.integers(0, 10_000)), draw(st.sampled_from(_OPS)), draw(st.integers(0, 100)))


def _corrupt(corpus: dict, base: int, kind: str, arg, target: Path) -> str:
    raw = bytearray(corpus["bytes"][base])
    if kind == "truncate":
        raw = raw[: int(arg * len(raw))]
        target.write_bytes(bytes(raw))
        return f"truncate at {int(arg * len(corpus['bytes'][base]))}"
    if kind == "flip":
        for where, mask in arg:
            raw[int(where * len(raw))] ^= mask
        target.write_bytes(bytes(raw))
        return f"flip {[(int(w * len(raw)), m) for w, m in arg]}"
    target.write_bytes(bytes(raw))
    with h5py.File(target, "r+") as f:
        if kind == "root":
            key, value = _ROOT_EDITS[arg]
            f.attrs[key] = value
            return f"root attribute {key}={value!r}"
        pick, op, k = arg
        names = corpus["datasets"][base]
        name = names[pick % len(names)]
        applied = _edit(f, name, op, k)
        return f"{op} {name}" if applied else "unchanged"


@settings(
    max_examples=N_CASES,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=list(HealthCheck),
)
@given(case=st.data())
def test_corrupted_files_give_format_error(corpus, case):
    base, kind, arg = case.draw(corruptions(len(corpus["bases"])))
    target = corpus["folder"] / "case.h5"
    description = f"base{base} " + _corrupt(corpus, base, kind, arg, target)
    outcomes = corpus["worker"].classify(base, target)
    target.unlink()
    for outcome in outcomes:
        label = outcome.split("=")[0]
        image_rows = kind == "edit" and arg[1] in ("drop_row", "extra_row") and "images" in description
        v1_blind = kind == "flip" or image_rows
        if label == "silent" and base == len(corpus["bases"]) - 1 and v1_blind:
            # schema 1 has no checksums and stores no image shapes: a flipped sample byte or an image with
            # one row more or less is a different valid version-1 file, not a detectable error
            label = "v1_unchecksummed"
        corpus["counts"][label] += 1
        if label in ("undocumented", "silent", "crash"):
            corpus["examples"].setdefault(f"{label}: {description}", outcome)
        if description.endswith(" unchanged"):
            assert label == "intact", (description, outcome)
    done = sum(corpus["counts"].values()) // 2
    if PROFILE == "long" and done % 500 == 0:  # progress, so an interrupted long run still reports
        print(f"\nHDF5 fuzz after {done} files: {json.dumps(dict(sorted(corpus['counts'].items())))}", flush=True)


def test_fuzz_counts(corpus):
    """Report the counts (``-s`` shows them) and require no undocumented exception, silent acceptance or crash."""
    counts = corpus["counts"]
    assert sum(counts.values()) == 2 * N_CASES, "test_corrupted_files_give_format_error must run first"
    report = {"profile": PROFILE, "files": N_CASES, "reads": sum(counts.values()), **dict(sorted(counts.items()))}
    print("\nHDF5 fuzz:", json.dumps(report))
    for example, outcome in list(corpus["examples"].items())[:20]:
        print("  ", example, "->", outcome)
    assert counts["documented"] > N_CASES // 2
    assert counts["undocumented"] == 0 and counts["silent"] == 0 and counts["crash"] == 0, dict(counts)
