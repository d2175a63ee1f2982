"""Property tests: fuzzed CSV / NPZ / long tables never raise anything but ImportValidationError,
nothing is dropped silently in skip mode, and good data round-trips exactly."""

from __future__ import annotations

import csv
import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes, arrays

from hapticlearn.io import ImportValidationError, import_csv, import_npz, import_table

#: ``HAPTICLEARN_FUZZ_EXAMPLES=1000 pytest ...`` fuzzes harder than the quick default.
FUZZ = settings(
    max_examples=int(os.environ.get("HAPTICLEARN_FUZZ_EXAMPLES", "40")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
junk = st.text(max_size=6)
cells = st.one_of(
    finite.map(repr),
    st.sampled_from(["", "nan", "inf", "-inf", "NaN", "1e400", " 1.5 ", "0x10", "1_0"]),
    st.integers(-(10**20), 10**20).map(str),
    junk,
)
time_cells = st.one_of(
    st.integers(0, 30).map(lambda i: repr(i / 100)), finite.map(repr), st.sampled_from(["", "x", "nan"])
)
header_pool = ["t", "phase", "pdc", "tac", "extra", "", "pdc"]


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


@st.composite
def csv_files(draw) -> list[list[str]] | bytes:
    """A CSV as rows of cells (header first), sometimes ragged, sometimes raw bytes."""
    if draw(st.integers(0, 9)) == 0:
        return draw(st.binary(max_size=60))
    if draw(st.booleans()):
        header = ["t", "phase", "pdc", "tac"]
    else:
        header = draw(st.lists(st.sampled_from(header_pool), min_size=0, max_size=5))
    n = draw(st.integers(0, 12))
    eps = st.sampled_from(["squeeze", "hold", "", "a/b", ".", "squeeze"])
    rows = [header]
    for _ in range(n):
        row = []
        for h in header:
            if h == "t":
                row.append(draw(time_cells))
            elif h == "phase":
                row.append(draw(eps))
            else:
                row.append(draw(cells))
        if draw(st.integers(0, 15)) == 0:
            row = row[:-1] if row and draw(st.booleans()) else [*row, "1"]
        rows.append(row)
    if rows[1:] and draw(st.booleans()):  # a mostly regular, sorted time column
        for i, row in enumerate(rows[1:]):
            if header and header[0] == "t" and row:
                row[0] = repr(i / 100)
    return rows


def _write(path: Path, content) -> None:
    if isinstance(content, bytes):
        path.write_bytes(content)
        return
    with open(path, "w", newline="", encoding="utf-8") as f:
        csv.writer(f).writerows(content)


@FUZZ
@given(
    files=st.lists(csv_files(), min_size=1, max_size=3),
    on_error=st.sampled_from(["raise", "skip"]),
    use_time=st.booleans(),
    labels=st.one_of(st.none(), st.lists(st.lists(junk, min_size=2, max_size=2), max_size=3)),
)
def test_fuzzed_csv_folders_raise_only_documented_errors(files, on_error, use_time, labels):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for i, content in enumerate(files):
            _write(folder / f"f{i}.csv", content)
        kw = {"time": "t"} if use_time else {"sfreq": 100.0, "ignore": ["t"]}
        if labels is not None:
            _write(folder / "labels.txt", [["object_id", "colour"], *labels, ["o", "red"]])
            kw["labels"] = folder / "labels.txt"
        try:
            trials, report = import_csv(
                folder, modalities={"b": ["pdc", "tac"]}, ep_column="phase", object="o", on_error=on_error, **kw
            )
        except ImportValidationError as err:
            assert str(err).startswith(err.file)
            if on_error == "skip":  # only labels-file structure or an unreadable labels file may stop a skip
                assert Path(err.file).name == "labels.txt", err
            return
        # nothing is dropped silently: every file is either a trial or in the report
        stems = {f"f{i}" for i in range(len(files))}
        assert set(trials.trial_ids) | set(report.skipped_trials) == stems
        assert not set(trials.trial_ids) & set(report.skipped_trials)
        if on_error == "raise":
            assert report.skipped == []
        for t in trials:
            for mods in t.signals.values():
                assert np.isfinite(mods["b"].data).all() and mods["b"].n_samples >= 1


@FUZZ
@given(
    data=st.lists(
        arrays(np.float64, st.tuples(st.just(2), st.integers(2, 12)), elements=finite), min_size=1, max_size=3
    ),
    sfreq=st.sampled_from([1.0, 100.0, 2200.0, 0.5]),
    with_time=st.booleans(),
)
def test_good_csv_round_trips_exactly(data, sfreq, with_time):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for i, x in enumerate(data):
            rows = [["t", "pdc", "tac"]] + [
                [repr(k / sfreq), repr(float(a)), repr(float(b))] for k, (a, b) in enumerate(x.T)
            ]
            _write(folder / f"obj{i}_r.csv", rows)
        kw = {"time": "t"} if with_time else {"sfreq": sfreq, "ignore": ["t"]}
        trials, report = import_csv(
            folder, modalities={"b": ["pdc", "tac"]}, ep="tap", pattern=r"(?P<object>obj\d)_r\.csv", **kw
        )
    assert report.skipped == [] and len(trials) == len(data)
    for t, x in zip(trials, data):
        sig = t.signal("tap", "b")
        np.testing.assert_array_equal(_bits(sig.data), _bits(x))  # bit for bit, -0.0 included
        assert sig.sfreq == sfreq


npz_arrays = st.one_of(
    arrays(
        st.sampled_from([np.float64, np.float32, np.int16, np.bool_, np.complex64]),
        array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4),
        elements=None,
    ),
    arrays(st.just("<U3"), array_shapes(max_dims=2, max_side=3)),
)


@FUZZ
@given(
    archives=st.lists(
        st.dictionaries(st.sampled_from(["pdc", "pac", "t", "junk"]), npz_arrays, max_size=4), max_size=3
    ),
    rows=st.lists(
        st.tuples(st.integers(-1, 3), st.sampled_from(["a", "b", ""]), st.sampled_from(["tap", "", "hold"])),
        min_size=1,
        max_size=4,
    ),
    index=st.booleans(),
    on_error=st.sampled_from(["raise", "skip"]),
    raw=st.one_of(st.none(), st.binary(max_size=30)),
)
def test_fuzzed_npz_raise_only_documented_errors(archives, rows, index, on_error, raw):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for i, arrays_ in enumerate(archives):
            np.savez(folder / f"a{i}.npz", **arrays_)
        if raw is not None:
            (folder / "a0.npz").write_bytes(raw)
        meta = [{"file": f"a{max(f, 0)}.npz", "trial": t, "object": "o", "ep": e, "idx": f} for f, t, e in rows]
        pd.DataFrame(meta).to_csv(folder / "meta.csv", index=False)
        mods = {"biotac0": {"key": "pdc", "sfreq": 100}, "pac": {"time": "t"}}
        try:
            trials, report = import_npz(
                folder / "meta.csv",
                modalities=mods,
                index_column="idx" if index else None,
                meta_columns=[] if index else None,
                ignore=None if index else ["idx"],
                on_error=on_error,
            )
        except ImportValidationError as err:
            assert on_error == "raise", err
            return
    named = {t for _, t, _ in rows if t}
    assert set(trials.trial_ids) | set(report.skipped_trials) == named


@FUZZ
@given(
    data=arrays(np.float64, st.tuples(st.integers(1, 3), st.integers(1, 3), st.integers(1, 10)), elements=finite),
    samples_first=st.booleans(),
)
def test_good_npz_round_trips_exactly(data, samples_first):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        stored = np.swapaxes(data, 1, 2) if samples_first else data
        np.savez(folder / "all.npz", x=stored)
        pd.DataFrame({"file": "all.npz", "i": range(len(data)), "trial": [f"t{i}" for i in range(len(data))]}).assign(
            object="o", ep="tap"
        ).to_csv(folder / "meta.csv", index=False)
        trials, _ = import_npz(
            folder / "meta.csv",
            modalities={"x": {"sfreq": 10, "samples_first": samples_first}},
            index_column="i",
        )
    for t, x in zip(trials, data):
        np.testing.assert_array_equal(_bits(t.signal("tap", "x").data), _bits(x))


@FUZZ
@given(
    rows=st.lists(
        st.tuples(
            st.sampled_from(["a", "b", "c", ""]),
            st.sampled_from(["tap", "hold", ""]),
            st.one_of(st.integers(0, 8).map(lambda i: i / 10), finite, st.just(float("nan"))),
            st.one_of(finite, st.just(float("nan")), st.just(float("inf"))),
            st.sampled_from(["o1", "o2", ""]),
        ),
        max_size=25,
    ),
    parquet=st.booleans(),
    junk_cell=st.one_of(st.none(), junk),
    on_error=st.sampled_from(["raise", "skip"]),
)
def test_fuzzed_tables_raise_only_documented_errors(rows, parquet, junk_cell, on_error):
    frame = pd.DataFrame(rows, columns=["trial", "ep", "time", "x", "object"])
    if junk_cell is not None and len(frame) and not parquet:
        frame["x"] = frame["x"].astype(object)
        frame.loc[0, "x"] = junk_cell
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / ("t.parquet" if parquet else "t.csv")
        frame.to_parquet(path) if parquet else frame.to_csv(path, index=False)
        try:
            trials, report = import_table(path, modalities={"m": ["x"]}, time="time", on_error=on_error)
        except ImportValidationError as err:
            assert on_error == "raise" or len(frame) == 0, err
            return
    named = {r[0] for r in rows if r[0]}
    assert set(trials.trial_ids) | set(report.skipped_trials) == named
    if any(not r[0] for r in rows):
        assert any(s.field == "trial" and s.trial_id == "" for s in report.skipped)


@FUZZ
@given(
    x=arrays(np.float64, st.tuples(st.integers(1, 3), st.integers(2, 9)), elements=finite),
    parquet=st.booleans(),
)
def test_good_tables_round_trip_exactly(x, parquet):
    frame = pd.DataFrame({"trial": "t", "ep": "tap", "object": "o", "time": np.arange(x.shape[1]) / 4.0})
    for j, row in enumerate(x):
        frame[f"c{j}"] = row
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / ("t.parquet" if parquet else "t.csv")
        if parquet:
            frame.to_parquet(path)
        else:
            frame.astype({f"c{j}": object for j in range(len(x))}).map(
                lambda v: repr(float(v)) if isinstance(v, float) else v
            ).to_csv(path, index=False)
        trials, _ = import_table(path, modalities={"m": [f"c{j}" for j in range(len(x))]}, time="time")
    sig = trials[0].signal("tap", "m")
    assert sig.sfreq == 4.0
    np.testing.assert_array_equal(_bits(sig.data), _bits(x))
