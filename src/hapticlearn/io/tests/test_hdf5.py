"""The HDF5 format: exact round-trips (property-based), lazy reading, atomic writes, every validation error."""

from __future__ import annotations

import h5py
import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hapticlearn import Signal, Trial, TrialSet, read_trialset
from hapticlearn.io import FormatError, H5LazyArray, write_trialset
from hapticlearn.sim import make_demo_trials

names = st.text(st.characters(codec="utf-8", exclude_characters="/\x00"), min_size=1, max_size=8).filter(
    lambda s: s not in (".", "..")
)
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
meta_values = st.one_of(st.integers(-(2**31), 2**31), finite, st.booleans(), st.text(max_size=10))


@st.composite
def trialsets(draw) -> TrialSet:
    n_objects = draw(st.integers(1, 3))
    object_ids = draw(st.lists(names, min_size=n_objects, max_size=n_objects, unique=True))
    eps = draw(st.lists(names, min_size=1, max_size=2, unique=True))
    mods = draw(st.lists(names, min_size=1, max_size=2, unique=True))
    trials = []
    for i in range(draw(st.integers(1, 4))):
        signals = {}
        for ep in eps:
            signals[ep] = {}
            for mod in mods:
                n_ch = draw(st.integers(1, 3))
                data = draw(arrays(np.float64, (n_ch, draw(st.integers(1, 6))), elements=finite))
                ch = draw(st.lists(names, min_size=n_ch, max_size=n_ch, unique=True))
                sfreq = draw(st.sampled_from([1.0, 100.0, 2200.0, 33.3]))
                signals[ep][mod] = Signal(
                    data, sfreq, ch, units=["u"] * n_ch, sensor=draw(st.sampled_from(["", "biotac"]))
                )
        images = {}
        if draw(st.booleans()):
            images["tactile"] = draw(arrays(np.uint8, (3, 4)))
        meta = draw(
            st.dictionaries(names.filter(lambda k: k not in ("trial_id", "object_id")), meta_values, max_size=3)
        )
        trials.append(
            Trial(signals, trial_id=f"trial/{i}", object_id=draw(st.sampled_from(object_ids)), images=images, meta=meta)
        )
    present = list(dict.fromkeys(t.object_id for t in trials))
    objects = pd.DataFrame(
        {
            "category": draw(
                st.lists(st.one_of(st.none(), st.text(max_size=5)), min_size=len(present), max_size=len(present))
            ),
            "hardness": draw(st.lists(st.integers(1, 6), min_size=len(present), max_size=len(present))),
            "stiffness": draw(st.lists(finite, min_size=len(present), max_size=len(present))),
        },
        index=present,
    )
    adjectives = pd.DataFrame(
        draw(arrays(np.int8, (len(present), 2), elements=st.integers(0, 1))), index=present, columns=["soft", "cool"]
    )
    photos = {present[0]: {"view0": draw(arrays(np.uint8, (2, 2, 3)))}} if draw(st.booleans()) else {}
    return TrialSet(
        trials,
        objects=objects,
        multilabels={"adjectives": adjectives},
        object_images=photos,
        provenance={"source": draw(st.text(max_size=10))},
    )


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow]
)
@given(ts=trialsets())
def test_save_load_round_trip_is_exact(ts, tmp_path_factory):
    path = tmp_path_factory.mktemp("rt") / "data.h5"
    ts.save(path)
    loaded = read_trialset(path)
    assert loaded == ts
    assert loaded.objects["category"].isna().tolist() == ts.objects["category"].isna().tolist()
    assert loaded.objects["hardness"].dtype == ts.objects["hardness"].dtype
    for a, b in zip(loaded, ts):
        assert a.meta == b.meta and all(type(a.meta[k]) is type(b.meta[k]) for k in a.meta)
    assert read_trialset(path, preload=False) == ts


def test_lazy_reading_keeps_data_on_disk_until_accessed(tmp_path):
    ts = make_demo_trials(n_objects=3, n_trials=2)
    path = ts.save(tmp_path / "demo.h5")
    lazy = read_trialset(path, preload=False)
    sig = lazy[0].signal("slide", "biotac0_pac")
    assert isinstance(sig._data, H5LazyArray) and not sig.is_loaded
    assert sig.shape == (1, 6600)
    np.testing.assert_array_equal(sig.data, ts[0].signal("slide", "biotac0_pac").data)
    np.testing.assert_array_equal(lazy.to_array(n_timepoints=30), ts.to_array(n_timepoints=30))
    assert all(s.is_loaded for t in lazy.load() for m in t.signals.values() for s in m.values())


def test_save_refuses_to_overwrite_and_checks_suffix(tmp_path):
    ts = make_demo_trials(n_objects=2, n_trials=1)
    path = ts.save(tmp_path / "a.h5")
    before = path.read_bytes()
    with pytest.raises(FileExistsError, match="overwrite=True"):
        make_demo_trials(n_objects=2, n_trials=2).save(path)
    assert path.read_bytes() == before
    make_demo_trials(n_objects=2, n_trials=2).save(path, overwrite=True)
    assert len(read_trialset(path)) == 4
    with pytest.raises(ValueError, match="must end in .h5 or .hdf5"):
        ts.save(tmp_path / "a.txt")


def test_failed_save_leaves_no_file_behind(tmp_path):
    good = Signal(np.zeros((1, 4)), 10.0, ["a"])
    bad = Signal(np.array([[0.0, np.nan, 1.0, 2.0]]), 10.0, ["a"])
    ts = TrialSet(
        [
            Trial({"squeeze": {"m": good}}, trial_id="ok", object_id="o"),
            Trial({"squeeze": {"m": bad}}, trial_id="broken", object_id="o"),
        ]
    )
    with pytest.raises(ValueError, match="trial 'broken', EP 'squeeze', modality 'm' contains NaN or inf.*\\(0, 1\\)"):
        ts.save(tmp_path / "x.h5")
    assert list(tmp_path.iterdir()) == []


# -- validation at load -------------------------------------------------------------------------
@pytest.fixture
def saved(tmp_path):
    return make_demo_trials(n_objects=2, n_trials=2).save(tmp_path / "d.h5")


def _edit(path, func):
    with h5py.File(path, "r+") as f:
        func(f)


def test_wrong_format_and_schema_version(saved, tmp_path):
    _edit(saved, lambda f: f.attrs.__setitem__("schema_version", 99))
    with pytest.raises(FormatError, match="schema version 99 is not supported"):
        read_trialset(saved)
    _edit(saved, lambda f: f.attrs.__setitem__("format", "something.else"))
    with pytest.raises(FormatError, match="format is 'something.else'"):
        read_trialset(saved)
    junk = tmp_path / "junk.h5"
    junk.write_text("not hdf5")
    with pytest.raises(FormatError, match="not an HDF5 file"):
        read_trialset(junk)
    with pytest.raises(FileNotFoundError):
        read_trialset(tmp_path / "missing.h5")


def test_missing_dataset_names_file_group_and_field(saved):
    _edit(saved, lambda f: f["signals"].__delitem__("sfreq"))
    with pytest.raises(FormatError, match="d.h5: signals/sfreq: missing dataset"):
        read_trialset(saved)


def test_mismatched_shape_names_trial(saved):
    def shrink(f):
        del f["arrays/s0000000"]
        f["arrays"].create_dataset("s0000000", data=np.zeros((1, 200)))

    _edit(saved, shrink)
    for preload in (True, False):
        with pytest.raises(FormatError, match="trial 'foam_00_t00', EP 'squeeze', modality 'biotac0'.*\\(1, 200\\)"):
            ts = read_trialset(saved, preload=preload)
            _ = ts[0].signal("squeeze", "biotac0").data


def test_nan_samples_in_file_are_refused(saved):
    lazy_before = read_trialset(saved, preload=False)
    name = lazy_before[2].signal("slide", "biotac0")._data.name

    def poison(f):
        data = f[name][()]
        data[3, 7] = np.inf
        del f[name]
        f.create_dataset(name, data=data)

    _edit(saved, poison)
    with pytest.raises(FormatError, match="trial 'fabric_01_t00', EP 'slide', modality 'biotac0'.* NaN or inf"):
        read_trialset(saved)
    lazy = read_trialset(saved, preload=False)  # lazy: detected when read
    with pytest.raises(FormatError, match="contains NaN or inf"):
        _ = lazy[2].signal("slide", "biotac0").data


def test_duplicate_trial_ids_in_file(saved):
    def dup(f):
        ids = f["trials/trial_id"][()]
        ids[1] = ids[0]
        f["trials/trial_id"][...] = ids

    _edit(saved, dup)
    with pytest.raises(FormatError, match="trials/trial_id: duplicate values \\['foam_00_t00'\\]"):
        read_trialset(saved)


def test_labels_for_unknown_objects_in_file(saved):
    def rename(f):
        index = f["objects/object_id"][()].astype("S16")
        index[0] = b"ghost"
        del f["objects/object_id"]
        f["objects"].create_dataset("object_id", data=index)

    _edit(saved, rename)
    with pytest.raises(FormatError, match="objects/object_id: one row per explored object.*'ghost'"):
        read_trialset(saved)


def test_missing_group(saved):
    _edit(saved, lambda f: f.__delitem__("multilabels"))
    with pytest.raises(FormatError, match="multilabels: missing group"):
        read_trialset(saved)


def test_write_trialset_function_matches_method(tmp_path):
    ts = make_demo_trials(n_objects=2, n_trials=1)
    write_trialset(ts, tmp_path / "f.hdf5")
    assert read_trialset(tmp_path / "f.hdf5") == ts


def test_empty_trialset_round_trips(tmp_path):
    empty = TrialSet([])
    assert read_trialset(empty.save(tmp_path / "empty.h5")) == empty


def test_text_with_nul_characters_round_trips_in_label_tables(tmp_path):
    ts = TrialSet(
        [Trial({}, trial_id="t", object_id="o")],
        objects=pd.DataFrame({"category": ["a\x00b"], "name": ['"quoted" \\ text']}, index=["o"]),
    )
    back = read_trialset(ts.save(tmp_path / "nul.h5"))
    assert back.objects.loc["o", "category"] == "a\x00b" and back.objects.loc["o", "name"] == '"quoted" \\ text'
    with pytest.raises(ValueError, match="without NUL"):
        Trial({}, trial_id="t\x00", object_id="o")
