"""Fuzzing the importers: mapping files, CSV folders, NPZ archives and long tables (CSV, Parquet).

Hypothesis builds inputs that mix good trials (written from known arrays) with bad ones, each bad one
broken in one way that is invalid by construction (a number written ``1_000`` or with Arabic-Indic
digits, a NBSP-padded cell, a repeated timestamp, a ``.npy`` header declaring 2**43 elements, a
``../`` path, a ragged vector column, a mapping value of the wrong type, ...). Every import is classified:

- ``documented``: :class:`~hapticlearn.io.ImportValidationError` where one was due;
- ``accepted``: a valid input imported, every good trial bit-exact;
- ``undocumented``: any other exception (goal 0);
- ``silent``: an invalid input (a bad trial, a bad mapping value) accepted (goal 0);
- ``aborted``: a skip-mode import that raised although good trials could be read (goal 0);
- ``mismatch``: a good trial missing or not bit-exact (goal 0).

In skip mode the good rows in and the rows out are counted. Crashes (the process dying) would stop the
run; the counts are printed only when it completes. Profile from ``HAPTICLEARN_FUZZ_PROFILE``: ``fast``
(default, in ``make test``: 200 fixed-seed cases per area, 800 in all; asserts the zeros) or ``long``
(``make fuzz``: 2,500 cases per area, 10,000 in all, or ``HAPTICLEARN_FUZZ_CASES`` per area; prints the
counts, same asserts).
"""

from __future__ import annotations

import collections
import csv
import os
import tempfile
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hapticlearn.io import ImportSpec, ImportValidationError, import_csv, import_npz, import_table

PROFILE = os.environ.get("HAPTICLEARN_FUZZ_PROFILE", "fast")
AREAS = ("mapping", "csv", "npz", "table")
#: Cases per area; ``HAPTICLEARN_FUZZ_CASES`` sets the long profile's (default 2,500: 10,000 in all).
N_CASES = {
    "fast": dict.fromkeys(AREAS, 200),
    "long": dict.fromkeys(AREAS, int(os.environ.get("HAPTICLEARN_FUZZ_CASES", "2500"))),
}
if PROFILE not in N_CASES:  # pragma: no cover - a typo in the environment
    raise ValueError(f"HAPTICLEARN_FUZZ_PROFILE={PROFILE!r}: use one of {sorted(N_CASES)}")

pytestmark = pytest.mark.fuzz


@pytest.fixture(autouse=True)
def _quiet_logger():
    """Skip-mode imports log a warning each; thousands of cases would bury the counts."""
    from hapticlearn.utils import logger

    level = logger.level
    logger.setLevel("ERROR")
    yield
    logger.setLevel(level)


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
#: Text that Python's float() reads but the importers must refuse (issue 14), and plain junk.
BAD_NUMBERS = [
    "1_000", "\u0661\u0662\u0663", "\uff11\uff12", "\xa01.5", "1.5\xa0", "\u20071", "\U0001d7cf", "0x10",
    "1e", "--1", "1,5", "\t1", "x", "1.5.2", "\u0663.\u0665", "+-2", "nan%", "\u06f1",
]  # fmt: skip


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


class Tally:
    """Outcome counts of one area, with the first few surprises kept for the message."""

    def __init__(self, area: str) -> None:
        self.area = area
        self.counts: collections.Counter[str] = collections.Counter()
        self.examples: list[str] = []

    def add(self, outcome: str, detail: str = "") -> None:
        self.counts[outcome] += 1
        if outcome in ("undocumented", "silent", "aborted", "mismatch") and len(self.examples) < 5:
            self.examples.append(f"{outcome}: {detail}")
            if os.environ.get("HAPTICLEARN_FUZZ_VERBOSE"):
                print(f"{self.area} {outcome}: {detail}")

    def run(self, strategy: st.SearchStrategy, check: Callable[[Any, Tally], None]) -> None:
        @settings(
            max_examples=N_CASES[PROFILE][self.area],
            derandomize=True,
            database=None,
            deadline=None,
            suppress_health_check=list(HealthCheck),
        )
        @given(strategy)
        def inner(case: Any) -> None:
            try:
                check(case, self)
            except ImportValidationError:
                raise
            except Exception as err:  # the harness's own failures are counted, never hidden
                self.add("undocumented", f"{type(err).__name__}: {err} | {traceback.format_exc(limit=-3)}")

        inner()
        c = self.counts
        print(
            f"\n[fuzz {PROFILE}] {self.area}: {sum(v for k, v in c.items() if not k.startswith('rows'))} cases | "
            f"documented {c['documented']} | accepted {c['accepted']} | undocumented {c['undocumented']} | "
            f"silent {c['silent']} | aborted {c['aborted']} | mismatch {c['mismatch']} | crashes 0 | "
            f"skip mode: good rows in {c['rows_in']}, out bit-exact {c['rows_out']}"
        )
        bad = {k: c[k] for k in ("undocumented", "silent", "aborted", "mismatch") if c[k]}
        assert not bad and c["rows_in"] == c["rows_out"], (bad, c["rows_in"], c["rows_out"], self.examples)


def _attempt(
    tally: Tally,
    load: Callable[[], Any],
    refusal: Callable[[ImportValidationError], tuple[str, str]],
    context: str = "",
) -> Any:
    """``load()``'s result, or None once its failure is counted: an :class:`ImportValidationError` as
    ``refusal(err)`` says (outcome, detail), any other exception as ``undocumented``."""
    try:
        return load()
    except ImportValidationError as err:
        tally.add(*refusal(err))
    except Exception as err:
        tally.add("undocumented", f"{type(err).__name__}: {err}{context}"[:300])
    return None


# -- mapping files ---------------------------------------------------------------------------------------
GOOD_MAPPING: dict[str, Any] = {
    "files": "*.csv",
    "pattern": r"(?P<object>[a-z]+)_(?P<trial>\d+)\.csv",
    "time": "t",
    "ep": "tap",
    "modalities": {"biotac0": {"columns": ["pdc", "tac"], "sensor": "biotac"}, "grip": ["w"]},
}
#: Values of the wrong type (or out of range) for each key: every one must be refused, naming the key.
WRONG = {
    "files": [5, ["*.csv"], "", {"a": 1}, True],
    "pattern": [5, ["x"], "(", "(?P<trial", True, 1.5],
    "time": [["t"], 1.5, {"t": 1}, True],
    "time_unit": [["s"], "minutes", 1, None.__class__.__name__, True],
    "ep": [["tap"], 1.5, {"a": 1}, True],
    "sfreq": [0, -1, "1_000", "\u0661\u0660\u0660", int("9" * 401), float("inf"), float("nan"), True, [100], "x", 1e12],
    "rtol": [-0.1, 1, "0.1", True, [0.1], float("nan")],
    "labels": [5, [1], True, 1.5, {"columns": ["a"]}, {"file": 5}, {"file": "l.csv", "bogus": 1}],
    "ignore": [5.5, [1.5], {"a": 1}, [None], True],
    "on_error": ["ignore", 1, ["skip"], True],
    "modalities": [
        ["pdc"], 5, {}, {"m": 5.5}, {"m": {"columns": []}}, {"m": {"columns": ["pdc"], "sfreq": "fast"}},
        {"m": {"columns": ["pdc"], "units": ["a", "b"]}}, {"m": {"columns": ["pdc"], "ch_names": 5}},
        {"m": {"columns": ["pdc"], "bogus": 1}}, {"a/b": ["pdc"]}, {"m": {"columns": ["pdc", "pdc"]}},
        {"m": {"columns": ["pdc"], "sensor": "biotac", "stream": "nope"}},
        {"m": {"columns": ["pdc", "x"], "sensor": "biotac"}}, {"m": {"columns": ["pdc"], "time": [1]}},
        {"m": {"columns": ["a", "b"], "sensor": "biotac"}}, {"m": {"columns": ["pdc"], "sensor": 5}},
    ],
    "bogus_key": [1, "x"],
}  # fmt: skip
ANY_VALUE = st.recursive(
    st.one_of(
        st.none(), st.booleans(), st.integers(-(10**30), 10**30), st.floats(), st.text(max_size=8),
        st.sampled_from(BAD_NUMBERS),
    ),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3),
    max_leaves=6,
)  # fmt: skip


@st.composite
def mappings(draw) -> tuple[dict[str, Any], str | None, bool | None, bool]:
    """A mapping, the key changed, whether it is invalid by construction (``None``: unknown), whether a file."""
    mapping = dict(GOOD_MAPPING)
    as_file = draw(st.booleans())  # a YAML mapping file, or a dict
    kind = draw(st.integers(0, 3))
    if kind == 0:
        return mapping, None, False, as_file
    if kind == 1:  # a value of the wrong type
        key = draw(st.sampled_from(sorted(WRONG)))
        mapping[key] = draw(st.sampled_from(WRONG[key]))
        return mapping, key, True, as_file
    key = draw(st.sampled_from(sorted(WRONG)))  # any value at all: valid or not, never another exception
    mapping[key] = draw(ANY_VALUE)
    return mapping, key, None, as_file


def _recordings(folder: Path, n: int = 2) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    out = {}
    for k in range(n):
        data = rng.normal(size=(3, 12))
        rows = [["t", "pdc", "tac", "w"]] + [[repr(i / 100), *map(repr, data[:, i].tolist())] for i in range(12)]
        _write(folder / f"cork_{k}.csv", rows)
        out[str(k)] = data
    return out


def _write(path: Path, content: list[list[str]] | bytes) -> None:
    if isinstance(content, bytes):
        path.write_bytes(content)
        return
    with open(path, "w", newline="", encoding="utf-8") as f:
        csv.writer(f).writerows(content)


def _check_mapping(case: tuple[dict[str, Any], str | None, bool | None, bool], tally: Tally) -> None:
    mapping, key, invalid, as_file = case
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        data = _recordings(folder)
        source: Any = mapping
        if as_file:
            import yaml

            source = folder / "mapping.yaml"
            source.write_text(yaml.safe_dump(mapping, allow_unicode=True), encoding="utf-8")

        def refusal(err: ImportValidationError) -> tuple[str, str]:
            if invalid is False:
                return "mismatch", f"a good mapping refused: {err}"
            if invalid and err.field.split(".")[0] != key:
                return "mismatch", f"the error names {err.field!r}, not {key!r}: {err}"
            return "documented", ""

        imported = _attempt(
            tally, lambda: import_csv(folder, ImportSpec.from_mapping(source)), refusal, f" for {mapping!r}"
        )
        if imported is None:
            return
        trials, _ = imported
    if invalid:
        tally.add("silent", f"accepted {mapping!r}"[:300])
        return
    if invalid is False:
        got = {t.trial_id: t.signal("tap", "biotac0").data for t in trials}
        same = got.keys() == data.keys() and all(np.array_equal(_bits(got[k]), _bits(data[k][:2])) for k in data)
        tally.add("accepted" if same else "mismatch", f"{mapping!r}")
    else:
        tally.add("accepted")


def test_fuzzed_mappings_are_refused_with_one_error_naming_the_key():
    Tally("mapping").run(mappings(), _check_mapping)


def test_mapping_file_of_any_bytes_is_a_documented_error_or_a_spec(tmp_path):
    """YAML/JSON files of junk: read into a spec, or one ImportValidationError naming the file."""
    cases = [b"", b"- a\n- b\n", b"{", b"\xff\xfe", b"a: [1, 2", b"sfreq: 1_000\n", b"files: 5\n", b"? [a]\n: 1\n"]
    cases += [
        b"modalities: {m: {columns: [a], sfreq: " + b"9" * 401 + b"}}\n",
        b"time_unit: [s]\n",
        b"!!python/object:os.system {}\n",
    ]
    for i, raw in enumerate(cases):
        for suffix in (".yaml", ".json"):
            path = tmp_path / f"m{i}{suffix}"
            path.write_bytes(raw)
            try:
                ImportSpec.from_mapping(path)
            except ImportValidationError as err:
                assert err.file == str(path)


# -- CSV folders -----------------------------------------------------------------------------------------
CSV_BREAKS = [
    "bad number", "nan cell", "empty cell", "ragged row", "unknown column", "missing column", "duplicate column",
    "repeated time", "backwards time", "gap", "binary", "empty", "header only", "latin-1", "ep comes back",
]  # fmt: skip


@st.composite
def csv_cases(draw) -> dict[str, Any]:
    n_files = draw(st.integers(1, 4))
    files = []
    for _ in range(n_files):
        n = draw(st.integers(4, 10))  # two EPs of at least 2 samples each
        data = draw(st.lists(st.lists(finite, min_size=n, max_size=n), min_size=2, max_size=2))
        brk = draw(st.one_of(st.none(), st.sampled_from(CSV_BREAKS)))
        files.append(
            {
                "data": np.array(data),
                "break": brk,
                "where": draw(st.integers(0, n - 1)),
                "junk": draw(st.sampled_from(BAD_NUMBERS)),
                "raw": draw(st.binary(max_size=40)),
            }
        )
    return {"files": files, "on_error": draw(st.sampled_from(["raise", "skip"])), "ep_column": draw(st.booleans())}


def _csv_rows(f: dict[str, Any], ep_column: bool) -> list[list[str]] | bytes:
    data, brk, k = f["data"], f["break"], f["where"]
    n = data.shape[1]
    t = [repr(i / 100) for i in range(n)]
    header = ["t", "phase", "pdc", "tac"] if ep_column else ["t", "pdc", "tac"]
    phases = ["squeeze"] * (n // 2) + ["hold"] * (n - n // 2)
    if brk == "ep comes back":
        phases = ["squeeze"] * n
        phases[k] = "hold"
        if k in (0, n - 1):  # make it come back for sure
            phases = ["squeeze", "hold", *["squeeze"] * (n - 2)]
    cells = [[repr(float(v)) for v in data[:, i]] for i in range(n)]
    if brk == "bad number":
        cells[k][0] = f["junk"]
    elif brk == "nan cell":
        cells[k][1] = "nan"
    elif brk == "empty cell":
        cells[k][0] = ""
    elif brk == "repeated time" and n > 1:
        t[max(k, 1)] = t[max(k, 1) - 1]
    elif brk == "backwards time" and n > 2:
        t[max(k, 1)], t[max(k, 1) - 1] = t[max(k, 1) - 1], t[max(k, 1)]
    elif brk == "gap":
        t = [repr(i / 100 + (0.05 if i >= max(k, 1) else 0.0)) for i in range(n)]
    rows = [header]
    for i in range(n):
        rows.append([t[i], *([phases[i]] if ep_column else []), *cells[i]])
    if brk == "ragged row":
        rows[1 + k] = rows[1 + k][:-1]
    elif brk == "unknown column":
        rows = [[*r, "extra" if i == 0 else "1"] for i, r in enumerate(rows)]
    elif brk == "missing column":
        rows = [r[:-1] for r in rows]
    elif brk == "duplicate column":
        rows = [[*r, r[-1]] for r in rows]
        rows[0][-1] = "tac"
    elif brk == "binary":
        return b"\x00\xff" + f["raw"]
    elif brk == "empty":
        return b""
    elif brk == "header only":
        return rows[:1]
    elif brk == "latin-1":
        text = "\n".join(",".join(r) for r in rows).encode() + b"\n\xe9,\xe9\n"
        return text
    if ep_column and brk in ("repeated time", "backwards time", "gap"):  # keep the break inside one EP
        for i in range(1, n + 1):
            rows[i][1] = "squeeze"
    return rows


def _effective_break(f: dict[str, Any], ep_column: bool) -> str | None:
    """The break of a file, if it exists at all: some need 2 or 3 samples, or an EP column."""
    n = f["data"].shape[1]
    brk = f["break"]
    if brk == "repeated time" and n < 2 or brk == "backwards time" and n < 3:
        return None
    if brk == "ep comes back" and not ep_column:
        return None
    return brk


def _check_csv(case: dict[str, Any], tally: Tally) -> None:
    files, on_error, ep_column = case["files"], case["on_error"], case["ep_column"]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for i, f in enumerate(files):
            _write(folder / f"f{i}.csv", _csv_rows(f, ep_column))
        kw = {"ep_column": "phase"} if ep_column else {"ep": "tap"}
        bad = {f"f{i}" for i, f in enumerate(files) if _effective_break(f, ep_column) is not None}
        good = {f"f{i}": f["data"] for i, f in enumerate(files) if f"f{i}" not in bad}

        def refusal(err: ImportValidationError) -> tuple[str, str]:
            if on_error == "skip":
                return "aborted", str(err)
            if Path(err.file).stem not in bad:
                return "mismatch", f"error names a good file: {err}"
            return "documented", ""

        modalities = {"b": ["pdc", "tac"]}
        imported = _attempt(
            tally,
            lambda: import_csv(folder, modalities=modalities, time="t", object="o", on_error=on_error, **kw),
            refusal,
        )
        if imported is None:
            return
        trials, report = imported
    breaks = [(f["break"], f["where"], f["data"].shape, f["junk"]) for f in files]
    _compare(
        trials,
        report,
        good,
        bad,
        on_error,
        tally,
        lambda t: np.hstack([s["b"].data for s in t.signals.values()]),
        breaks,
    )


def _compare(trials, report, good, bad, on_error, tally: Tally, values: Callable, extra: Any = "") -> None:
    """Good trials all out bit-exact, bad ones all in the report (never imported)."""
    got = {t.trial_id: t for t in trials}
    if bad & got.keys():
        tally.add("silent", f"bad trials imported: {sorted(bad & got.keys())} {extra}")
        return
    if on_error == "raise" and bad:
        tally.add("silent", f"raise mode imported with bad trials {sorted(bad)}")
        return
    if not bad <= set(report.skipped_trials):
        tally.add("silent", f"bad trials not in the report: {sorted(bad - set(report.skipped_trials))}")
        return
    rows_in = sum(x.shape[1] for x in good.values())
    rows_out = 0
    for trial_id, x in good.items():
        if trial_id not in got:
            tally.add("mismatch", f"good trial {trial_id} missing; report {report.to_frame().to_dict('records')}")
            return
        y = values(got[trial_id])
        if y.shape != x.shape or not np.array_equal(_bits(y), _bits(x)):
            tally.add("mismatch", f"good trial {trial_id} differs")
            return
        rows_out += x.shape[1]
    if on_error == "skip":
        tally.counts["rows_in"] += rows_in
        tally.counts["rows_out"] += rows_out
    tally.add("documented" if bad else "accepted")


def test_fuzzed_csv_folders():
    Tally("csv").run(csv_cases(), _check_csv)


# -- NPZ archives ----------------------------------------------------------------------------------------
NPZ_BREAKS = [
    "huge shape", "short body", "corrupt header", "unknown version", "random bytes", "pickled", "complex",
    "3-D", "nan", "parent path", "absolute path", "missing file", "no samples", "strings", "npy file", "bad index",
]  # fmt: skip


def _npy(header: str, body: bytes = b"") -> bytes:
    raw = header.encode("latin-1")
    pad = 64 - (10 + len(raw) + 1) % 64
    raw += b" " * pad + b"\n"
    return b"\x93NUMPY\x01\x00" + len(raw).to_bytes(2, "little") + raw + body


@st.composite
def npz_cases(draw) -> dict[str, Any]:
    n = draw(st.integers(1, 4))
    rows = []
    for _ in range(n):
        width = draw(st.integers(1, 8))
        data = np.array(draw(st.lists(st.lists(finite, min_size=width, max_size=width), min_size=2, max_size=2)))
        rows.append({"data": data, "break": draw(st.one_of(st.none(), st.sampled_from(NPZ_BREAKS)))})
    return {"rows": rows, "on_error": draw(st.sampled_from(["raise", "skip"])), "raw": draw(st.binary(max_size=64))}


def _write_npz(folder: Path, i: int, row: dict[str, Any], raw: bytes) -> str:
    import zipfile

    brk, data = row["break"], row["data"]
    name = f"a{i}.npz"
    members: dict[str, bytes] = {}
    good = _npy(
        f"{{'descr': '<f8', 'fortran_order': False, 'shape': {data.shape}, }}", np.ascontiguousarray(data).tobytes()
    )
    members["pdc.npy"] = good
    if brk == "huge shape":
        members["pdc.npy"] = _npy("{'descr': '<f8', 'fortran_order': False, 'shape': (8796093022208,), }")
    elif brk == "short body":
        members["pdc.npy"] = good[:-8]
    elif brk == "corrupt header":
        members["pdc.npy"] = _npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, " + raw.hex()[:6])
    elif brk == "unknown version":
        members["pdc.npy"] = b"\x93NUMPY\x07\x00" + raw
    elif brk == "pickled":
        members["pdc.npy"] = _npy("{'descr': '|O', 'fortran_order': False, 'shape': (1,), }", b"\x80\x04N.\0\0\0\0")
    elif brk == "complex":
        members["pdc.npy"] = _npy(
            f"{{'descr': '<c16', 'fortran_order': False, 'shape': (2, {data.shape[1] // 2 or 1}), }}"
        )
    elif brk == "3-D":
        members["pdc.npy"] = _npy(
            f"{{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2, {data.shape[1]}), }}", data.tobytes()
        )
    elif brk == "nan":
        bad = data.copy()
        bad[0, -1] = np.nan
        members["pdc.npy"] = _npy(f"{{'descr': '<f8', 'fortran_order': False, 'shape': {bad.shape}, }}", bad.tobytes())
    elif brk == "no samples":
        members["pdc.npy"] = _npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 0), }")
    elif brk == "strings":
        members["pdc.npy"] = _npy("{'descr': '<U3', 'fortran_order': False, 'shape': (2,), }", b"\0" * 24)
    if brk == "random bytes":
        (folder / name).write_bytes(raw)
    elif brk == "npy file":
        (folder / name).write_bytes(good)
    elif brk != "missing file":
        with zipfile.ZipFile(folder / name, "w") as zf:
            for key, value in members.items():
                zf.writestr(key, value)
    if brk == "parent path":  # a real archive, outside the folder
        with zipfile.ZipFile(folder.parent / name, "w") as zf:
            zf.writestr("pdc.npy", good)
        return f"../{name}"
    if brk == "absolute path":
        return str(Path(tempfile.gettempdir()) / "hapticlearn-fuzz-outside.npz")
    return name


def _check_npz(case: dict[str, Any], tally: Tally) -> None:
    rows, on_error = case["rows"], case["on_error"]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "data"
        folder.mkdir()
        meta = []
        for i, row in enumerate(rows):
            name = _write_npz(folder, i, row, case["raw"])
            meta.append(
                {
                    "file": name,
                    "trial": f"t{i}",
                    "object": "o",
                    "ep": "tap",
                    "i": "x" if row["break"] == "bad index" else "",
                }
            )
        pd.DataFrame(meta).to_csv(folder / "meta.csv", index=False)
        bad = {f"t{i}" for i, r in enumerate(rows) if r["break"] is not None}
        good = {f"t{i}": r["data"] for i, r in enumerate(rows) if r["break"] is None}
        index = any(r["break"] == "bad index" for r in rows)
        imported = _attempt(
            tally,
            lambda: import_npz(
                folder / "meta.csv",
                modalities={"b": {"key": "pdc", "sfreq": 100}},
                on_error=on_error,
                ignore=None if index else ["i"],
                index_column="i" if index else None,
            ),
            lambda err: ("aborted", str(err)) if on_error == "skip" and not index else ("documented", ""),
        )
        if imported is None:
            return
        trials, report = imported
    if index:  # every row is refused: an index column of text
        tally.add("silent" if len(trials) else "documented", "index column of text accepted")
        return
    _compare(trials, report, good, bad, on_error, tally, lambda t: t.signal("tap", "b").data)


def test_fuzzed_npz_archives():
    Tally("npz").run(npz_cases(), _check_npz)


# -- long tables (CSV and Parquet, vector columns) -------------------------------------------------------
TABLE_BREAKS = [
    "bad number", "nan", "repeated time", "ragged vector", "null vector", "object changes", "string cell", "inf",
]  # fmt: skip


@st.composite
def table_cases(draw) -> dict[str, Any]:
    n = draw(st.integers(1, 4))
    width = draw(st.integers(1, 4))
    trials = []
    for _ in range(n):
        length = draw(st.integers(2, 8))
        data = np.array(
            draw(st.lists(st.lists(finite, min_size=length, max_size=length), min_size=width, max_size=width))
        )
        trials.append(
            {
                "data": data,
                "break": draw(st.one_of(st.none(), st.sampled_from(TABLE_BREAKS))),
                "k": draw(st.integers(0, length - 1)),
            }
        )
    return {
        "trials": trials,
        "parquet": draw(st.booleans()),
        "vector": draw(st.booleans()),
        "on_error": draw(st.sampled_from(["raise", "skip"])),
        "junk": draw(st.sampled_from(BAD_NUMBERS)),
        "raw": draw(st.one_of(st.none(), st.binary(max_size=80))),
    }


def _check_table(case: dict[str, Any], tally: Tally) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    parquet, vector, on_error = case["parquet"], case["vector"] and case["parquet"], case["on_error"]
    width = case["trials"][0]["data"].shape[0]
    records = []
    bad: set[str] = set()
    good: dict[str, np.ndarray] = {}
    for i, tr in enumerate(case["trials"]):
        data, brk, k = tr["data"], tr["break"], tr["k"]
        if brk in ("ragged vector", "null vector") and not vector:
            brk = None
        if brk == "bad number" and parquet:
            brk = "string cell"
        if brk == "string cell" and vector:  # a list<double> column holds no text
            brk = None
        if brk:
            bad.add(f"t{i}")
        else:
            good[f"t{i}"] = data
        for j in range(data.shape[1]):
            values: list[Any] = data[:, j].tolist()
            rec = {"trial": f"t{i}", "object": "o", "time": j / 10}
            if j == k:
                if brk == "nan":
                    values[0] = float("nan")
                elif brk == "inf":
                    values[-1] = float("inf")
                elif brk == "repeated time" and j > 0:
                    rec["time"] = (j - 1) / 10
                elif brk == "object changes":
                    rec["object"] = "p"
                elif brk in ("bad number", "string cell"):
                    values[0] = case["junk"]
                elif brk == "ragged vector":
                    values = [*values, 1.0]
                elif brk == "null vector":
                    values = None
            if brk == "repeated time" and k == 0 and j == 1:
                rec["time"] = 0.0
            if vector:
                rec["x"] = values
            else:
                rec.update({f"c{c}": v for c, v in enumerate(values)} if values is not None else {})
            records.append(rec)
    columns = ["x"] if vector else [f"c{c}" for c in range(width)]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / ("t.parquet" if parquet else "t.csv")
        if parquet and vector:
            table = {
                "trial": pa.array([r["trial"] for r in records]),
                "object": pa.array([r["object"] for r in records]),
                "time": pa.array([r["time"] for r in records], type=pa.float64()),
                "x": pa.array([r["x"] for r in records], type=pa.list_(pa.float64())),
            }
            pq.write_table(pa.table(table), path)
        elif parquet:
            frame = pd.DataFrame(records)
            for c in columns:
                if frame[c].map(lambda v: isinstance(v, str)).any():
                    frame[c] = frame[c].astype(object)
            try:
                frame.to_parquet(path)
            except (pa.ArrowInvalid, pa.ArrowTypeError):  # a string among floats: write it as text
                frame.astype({c: str for c in columns}).to_parquet(path)
        else:
            frame = pd.DataFrame(records)
            frame.astype(object).map(lambda v: repr(v) if isinstance(v, float) else v).to_csv(path, index=False)
        corrupt = case["raw"] is not None and not good
        if corrupt:
            path.write_bytes(case["raw"])

        def refusal(err: ImportValidationError) -> tuple[str, str]:
            if on_error == "skip" and good and not corrupt:
                return "aborted", str(err)
            if on_error == "raise" and not bad and not corrupt:
                return "mismatch", f"a good table refused: {err}"
            return "documented", ""

        imported = _attempt(
            tally,
            lambda: import_table(path, modalities={"m": columns}, time="time", ep="tap", on_error=on_error),
            refusal,
        )
        if imported is None:
            return
        trials, report = imported
    if corrupt:
        tally.add("silent", "random bytes read as a table")
        return
    _compare(trials, report, good, bad, on_error, tally, lambda t: t.signal("tap", "m").data)


def test_fuzzed_tables():
    Tally("table").run(table_cases(), _check_table)
