"""Regression tests for bugs found in review: TrialSet.copy, concatenate, from_arrays, split, HDF5 reading."""

from __future__ import annotations

import json
import os

import h5py
import numpy as np
import pandas as pd
import pytest

from hapticlearn import Signal, Trial, TrialSet, read_trialset
from hapticlearn.io import FormatError, write_trialset
from hapticlearn.utils import to_jsonable, write_json


def _trial(tid: str, obj: str, value: float = 0.0, **meta) -> Trial:
    return Trial(
        {"squeeze": {"biotac0": Signal(np.full((1, 5), value), 100.0, ["PDC"])}},
        trial_id=tid,
        object_id=obj,
        meta=meta,
    )


def _set(ids: list[tuple[str, str]], **columns) -> TrialSet:
    trials = [_trial(t, o, value=i) for i, (t, o) in enumerate(ids)]
    objs = list(dict.fromkeys(o for _, o in ids))
    return TrialSet(trials, objects=pd.DataFrame(columns, index=objs) if columns else None)


# -- TrialSet ---------------------------------------------------------------------------------
def test_copy_does_not_share_tables():
    ts = _set([("t0", "o0"), ("t1", "o1")], category=["foam", "metal"])
    new = ts.copy()
    new.objects.loc["o0", "category"] = "wood"
    new.provenance["source"] = "x"
    new.multilabels["extra"] = pd.DataFrame()
    assert ts.objects.loc["o0", "category"] == "foam"
    assert ts.provenance == {} and "extra" not in ts.multilabels


def test_concatenate_refuses_conflicting_labels():
    a = _set([("t0", "o0")], category=["foam"])
    b = _set([("t1", "o0")], category=["metal"])
    with pytest.raises(ValueError, match=r"object 'o0' has different values of \['category'\]"):
        TrialSet.concatenate([a, b])


def test_concatenate_merges_complementary_columns_and_views():
    a = _set([("t0", "o0"), ("t1", "o1")], category=["foam", "metal"])
    b = _set([("t2", "o0")], material=["pu"])
    a.object_images["o0"] = {"front": np.zeros((2, 2))}
    b.object_images["o0"] = {"side": np.ones((2, 2))}
    joined = TrialSet.concatenate([a, b])
    assert joined.objects.loc["o0", "category"] == "foam"
    assert joined.objects.loc["o0", "material"] == "pu"  # was dropped: only the first row was kept
    assert pd.isna(joined.objects.loc["o1", "material"])
    assert set(joined.object_images["o0"]) == {"front", "side"}


def test_concatenate_merges_provenance_and_refuses_clashing_images():
    a = _set([("t0", "o0")], category=["foam"])
    b = _set([("t1", "o1")], category=["metal"])
    a.provenance.update(source="lab A", licence="CC-BY-4.0")
    b.provenance.update(source="lab B", licence="CC-BY-4.0", robot="PR2")
    c = _set([("t2", "o2")], category=["cork"])
    c.provenance.update(source="lab A")
    joined = TrialSet.concatenate([a, b, c])
    assert joined.provenance == {"source": "lab A | lab B", "licence": "CC-BY-4.0", "robot": "PR2"}
    a.object_images["o0"] = {"front": np.zeros((2, 2))}
    b.object_images["o0"] = {"front": np.zeros((2, 2))}
    assert TrialSet.concatenate([a, b]).object_images["o0"]["front"].shape == (2, 2)  # equal images are fine
    b.object_images["o0"] = {"front": np.ones((2, 2))}
    with pytest.raises(ValueError, match="object 'o0' has two different images named 'front'"):
        TrialSet.concatenate([a, b])


def test_from_arrays_refuses_too_few_trial_ids():
    arrays = {"squeeze/biotac0": np.zeros((3, 1, 4))}
    with pytest.raises(ValueError, match="2 trial_ids for 3 object_ids"):
        TrialSet.from_arrays(arrays, sfreq={"squeeze/biotac0": 10.0}, object_ids=["a", "b", "c"], trial_ids=["x", "y"])


def test_split_refuses_missing_values_instead_of_dropping_trials():
    ts = _set([("t0", "o0"), ("t1", "o1"), ("t2", "o2")], category=["foam", np.nan, "foam"])
    with pytest.raises(ValueError, match=r"1 trials have no value \(first: \['t1'\]\)"):
        ts.split("category")
    parts = ts[[0, 2]].split("category")
    assert list(parts) == ["foam"] and len(parts["foam"]) == 2


# -- JSON -------------------------------------------------------------------------------------
def test_to_jsonable_turns_numpy_nan_into_null(tmp_path):
    assert to_jsonable({"a": np.float64("nan"), "b": np.float32("inf"), "c": np.int64(3)}) == {
        "a": None,
        "b": None,
        "c": 3,
    }
    path = write_json(tmp_path / "r.json", {"score": np.float64("nan")})
    assert json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}")) == {
        "score": None
    }


# -- HDF5 -------------------------------------------------------------------------------------
def test_write_refuses_nan_object_image(tmp_path):
    ts = _set([("t0", "o0")])
    ts.object_images["o0"] = {"front": np.array([[0.0, np.nan]])}
    with pytest.raises(ValueError, match="object 'o0', image 'front' contains NaN"):
        write_trialset(ts, tmp_path / "x.h5")
    assert not list(tmp_path.iterdir())  # no file, no temporary left behind


def test_lazy_read_refuses_a_rewritten_file(tmp_path):
    path = tmp_path / "x.h5"
    ts = _set([("t0", "o0"), ("t1", "o1")])
    ts.save(path)
    lazy = read_trialset(path, preload=False)
    ts[[1]].save(path, overwrite=True)  # now /trials/t0000000 holds trial t1's samples
    with pytest.raises(FormatError, match="changed after it was opened"):
        lazy.load()
    assert read_trialset(path, preload=False)[0].trial_id == "t1"


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda f: f["signals"].pop("sfreq"), r"signals/sfreq: missing dataset"),
        (lambda f: f["trials/meta"].__setitem__(0, b"{not json"), r"trials/meta: not valid JSON"),
        (lambda f: f["arrays"].pop("s0000000"), r"arrays: \d+ datasets, the tables list \d+"),
    ],
)
def test_damaged_file_raises_format_error_naming_the_field(tmp_path, damage, message):
    path = tmp_path / "x.h5"
    _set([("t0", "o0")]).save(path)
    with h5py.File(path, "a") as f:
        damage(f)
    with pytest.raises(FormatError, match=message):
        read_trialset(path)
    os.remove(path)


def test_query_refuses_non_boolean_expression():
    ts = _set([("t0", "o0"), ("t1", "o1")], category=["foam", "metal"])
    assert ts.query("category == 'foam'").trial_ids.tolist() == ["t0"]
    with pytest.raises(ValueError, match="must give one True/False per trial"):
        ts.query("category")  # was: every non-empty string counted as True, so every trial was kept


def test_multilabel_error_names_object_and_label():
    table = pd.DataFrame({"soft": [1, 2]}, index=["o0", "o1"])
    with pytest.raises(ValueError, match=r"got 2 for object 'o1', label 'soft'"):
        TrialSet([_trial("t0", "o0"), _trial("t1", "o1")], multilabels={"adjectives": table})


def test_import_report_csv_gets_normal_permissions(tmp_path):
    from hapticlearn.io import ImportReport, SkippedItem

    report = ImportReport("src", skipped=[SkippedItem("a.csv", 2, "pdc", "bad")])
    umask = os.umask(0)
    os.umask(umask)
    path = report.to_csv(tmp_path / "skipped.csv")
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask  # mkstemp's 0600 was kept before
    with pytest.raises(FileExistsError):
        report.to_csv(path)


def test_multilabel_table_refuses_duplicate_objects():
    # was accepted, and labels() then returned more rows than there are trials
    table = pd.DataFrame({"soft": [1, 0]}, index=["o0", "o0"])
    with pytest.raises(ValueError, match=r"duplicate object ids \['o0'\]"):
        TrialSet([_trial("t0", "o0")], multilabels={"adjectives": table})
