"""The HDF5 format: exact round-trips (property-based), lazy reading, atomic writes, every validation error."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hapticlearn import Signal, Trial, TrialSet, read_trialset
from hapticlearn.io import DEFAULT_COMPRESSION, SCHEMA_VERSION, FormatError, H5LazyArray, write_trialset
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
        f.create_dataset(name, data=data, chunks=data.shape, fletcher32=True)  # a valid checksum of bad data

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
        f["objects"].create_dataset("object_id", data=index, chunks=index.shape, fletcher32=True)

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


# -- version 1 files, plain-h5py layout, compression, checksums ----------------------------------
V1_FIXTURE = Path(__file__).parent / "data" / "v1_small.h5"


def _v1_fixture_contents() -> TrialSet:
    """The TrialSet that the schema-1 writer saved as ``data/v1_small.h5`` (same seed, same code)."""
    rng = np.random.default_rng(0)
    trials = []
    for i, obj in enumerate(["cork", "foam", "cork"]):
        sig = {
            "squeeze": {
                "biotac0": Signal(
                    rng.integers(0, 4000, (3, 20)).astype(float), 100.0, ["PDC", "TDC", "E1"], ["counts"] * 3, "biotac"
                ),
                "biotac0_pac": Signal(rng.normal(size=(1, 40)), 2200.0, ["PAC"], ["counts"], "biotac"),
            },
            "slide": {"gripper": Signal(rng.normal(size=(2, 10)), 50.0, ["width", "force"], ["m", "N"], "")},
        }
        images = {"tactile": rng.integers(0, 255, (4, 5), dtype=np.uint8)} if i == 0 else {}
        meta = {"trial_index": i, "speed": 0.5 * i, "finger": "index", "ok": bool(i % 2)}
        trials.append(Trial(sig, trial_id=f"{obj}_t{i:02d}", object_id=obj, images=images, meta=meta))
    objects = pd.DataFrame(
        {"category": ["natural", None], "hardness": [2, 5], "stiffness": [0.25, 1.5]}, index=["cork", "foam"]
    )
    adjectives = pd.DataFrame({"soft": [0, 1], "porous": [1, 1]}, index=["cork", "foam"], dtype=np.int8)
    return TrialSet(
        trials,
        objects=objects,
        multilabels={"adjectives": adjectives},
        object_images={"foam": {"front": rng.integers(0, 255, (3, 3, 3), dtype=np.uint8)}},
        provenance={"source": "hapticlearn v1 fixture", "licence": "CC0"},
    )


def _assert_same(a: TrialSet, b: TrialSet) -> None:
    assert a == b
    pd.testing.assert_frame_equal(a.objects, b.objects)
    assert a.multilabels.keys() == b.multilabels.keys()
    for task in a.multilabels:
        pd.testing.assert_frame_equal(a.multilabels[task], b.multilabels[task])
    assert a.provenance == b.provenance
    assert [t.meta for t in a] == [t.meta for t in b]
    assert all(type(x.meta[k]) is type(y.meta[k]) for x, y in zip(a, b) for k in x.meta)


@pytest.mark.parametrize("preload", [True, False])
def test_version_1_file_reads_identically(preload, tmp_path):
    with h5py.File(V1_FIXTURE) as f:
        assert int(f.attrs["schema_version"]) == 1
    expected = _v1_fixture_contents()
    v1 = read_trialset(V1_FIXTURE, preload=preload)
    _assert_same(v1.load(), expected)
    np.testing.assert_array_equal(v1.object_image("foam", "front"), expected.object_image("foam", "front"))
    again = read_trialset(v1.save(tmp_path / "v2.h5"), preload=preload)  # and converts to version 2 exactly
    _assert_same(again.load(), expected)
    with h5py.File(tmp_path / "v2.h5") as f:
        assert f.attrs["schema_version"] == SCHEMA_VERSION == 2


def test_version_2_is_readable_with_plain_h5py(tmp_path):
    ts = _v1_fixture_contents()
    path = ts.save(tmp_path / "plain.h5")
    with h5py.File(path) as f:
        assert f["trials/trial_id"].asstr()[()].tolist() == ["cork_t00", "foam_t01", "cork_t02"]
        assert f["objects/object_id"].asstr()[()].tolist() == ["cork", "foam"]
        assert f["objects/columns/hardness"][()].tolist() == [2, 5]
        assert f["objects/columns/category"].asstr()[()].tolist() == ["natural", ""]
        assert f["objects/columns/category"].attrs["missing"].tolist() == [False, True]
        assert f["multilabels/adjectives/columns/porous"][()].tolist() == [1, 1]
        assert f["signals/modality"].asstr()[()].tolist()[:3] == ["biotac0", "biotac0_pac", "gripper"]
        assert len(f["channel_sets/ch_names"]) == 3  # deduplicated: 9 signals, 3 distinct channel lists
        np.testing.assert_array_equal(f["arrays/s0000001"][()], ts[0].signal("squeeze", "biotac0_pac").data)
        assert all(f["arrays"][k].fletcher32 for k in f["arrays"])
        assert len(f.attrs) == 3  # format, schema_version, hapticlearn_version: no per-trial attributes


@pytest.mark.parametrize("compression", ["gzip", "lzf", "none", None])
def test_every_compression_round_trips(compression, tmp_path):
    ts = _v1_fixture_contents()
    path = ts.save(tmp_path / "c.h5", compression=compression)
    with h5py.File(path) as f:
        assert f["arrays/s0000000"].compression == (None if compression in ("none", None) else compression)
    _assert_same(read_trialset(path), ts)


def test_default_compression_and_bad_filter(tmp_path):
    ts = _v1_fixture_contents()
    with h5py.File(ts.save(tmp_path / "d.h5")) as f:
        assert f["arrays/s0000000"].compression == DEFAULT_COMPRESSION == "lzf"
    with pytest.raises(ValueError, match="compression must be one of"):
        ts.save(tmp_path / "e.h5", compression="zstd")
    assert not (tmp_path / "e.h5").exists()


def _flip_byte_in_chunk(path, name: str, position: int) -> None:
    with h5py.File(path) as f:
        offset = f[name].id.get_chunk_info(0).byte_offset
    with open(path, "r+b") as fh:
        fh.seek(offset + position)
        byte = fh.read(1)
        fh.seek(offset + position)
        fh.write(bytes([byte[0] ^ 0x01]))


@pytest.mark.parametrize("preload", [True, False])
def test_flipped_sample_byte_is_caught_by_the_checksum(preload, tmp_path):
    path = _v1_fixture_contents().save(tmp_path / "f.h5", compression="none")
    _flip_byte_in_chunk(path, "arrays/s0000001", 100)  # a finite sample stays finite: only the checksum sees it
    message = "f.h5: trial 'cork_t00', EP 'squeeze', modality 'biotac0_pac'.*Fletcher32 checksum"
    with pytest.raises(FormatError, match=message):
        _ = read_trialset(path, preload=preload)[0].signal("squeeze", "biotac0_pac").data


def test_flipped_metadata_byte_is_caught_by_the_checksum(tmp_path):
    path = _v1_fixture_contents().save(tmp_path / "m.h5")
    _flip_byte_in_chunk(path, "trials/meta", 3)
    with pytest.raises(FormatError, match="m.h5: trials/meta: OSError.*Fletcher32 checksum"):
        read_trialset(path, preload=False)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda f: f.attrs.__setitem__("schema_version", 1.9), "'schema_version' must be an integer"),
        (lambda f: f.attrs.__setitem__("schema_version", "2"), "'schema_version' must be an integer"),
        (lambda f: f["trials/meta"].__setitem__(0, b"[" * 60), "trials/meta: JSON nested 6. deep, at most 2"),
        (lambda f: f["channel_sets/ch_names"].__setitem__(0, b'["a","a","b"]'), "channel names must be unique"),
        (lambda f: f["signals/sfreq"].__setitem__(0, np.nan), "sfreq must be a positive number"),
        (lambda f: f["signals/trial"].__setitem__(0, 99), "signals/trial: row numbers must lie in"),
        (lambda f: f["images/dtype"].__setitem__(0, b"|b1"), "images/dtype: row 0: '|b1' is not an int"),
    ],
)
def test_schema_violations_are_format_errors(edit, message, tmp_path):
    path = _v1_fixture_contents().save(tmp_path / "s.h5")
    _edit(path, edit)
    with pytest.raises(FormatError, match=message):
        read_trialset(path)


def test_dangling_link_and_duplicate_column_name(tmp_path):
    path = _v1_fixture_contents().save(tmp_path / "l.h5")

    def dangle(f):
        del f["arrays/s0000002"]
        f["arrays/s0000002"] = h5py.SoftLink("/nowhere")

    _edit(path, dangle)
    message = "l.h5: trial 'cork_t00', EP 'slide', modality 'gripper' \\[arrays/s0000002\\]: missing"
    with pytest.raises(FormatError, match=message):
        read_trialset(path)
    path = _v1_fixture_contents().save(tmp_path / "c.h5")
    _edit(path, lambda f: f["objects/column_names"].__setitem__(1, b"category"))
    with pytest.raises(FormatError, match="objects/column_names: a column is listed twice"):
        read_trialset(path)


# -- atomic and exclusive saves ------------------------------------------------------------------
_SAVE_SCRIPT = """
import sys, time
from hapticlearn.sim import make_demo_trials
ts = make_demo_trials(n_objects=int(sys.argv[2]), n_trials=2, random_state=0)
start = float(sys.argv[3])
while time.time() < start:
    time.sleep(0.001)
try:
    ts.save(sys.argv[1], compression="none")
    print("saved")
except FileExistsError as err:
    print("refused", err)
"""


def test_concurrent_exclusive_saves_one_wins_the_other_is_refused(tmp_path):
    target = tmp_path / "race.h5"
    start = time.time() + 3.0
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _SAVE_SCRIPT, str(target), str(n), str(start)], stdout=subprocess.PIPE, text=True
        )
        for n in (2, 3)
    ]
    outs = [p.communicate(timeout=120)[0].strip() for p in procs]
    assert sorted(o.split()[0] for o in outs) == ["refused", "saved"], outs
    assert all("race.h5" in o for o in outs if o.startswith("refused"))
    winner = (2, 3)[[o.startswith("saved") for o in outs].index(True)]
    assert read_trialset(target).n_objects == winner
    assert [p.name for p in tmp_path.iterdir()] == ["race.h5"]  # no temp file left by the loser


def test_killed_save_leaves_old_file_and_next_save_cleans_its_temp_file(tmp_path):
    target = make_demo_trials(n_objects=2, n_trials=1).save(tmp_path / "k.h5")
    before = target.read_bytes()
    script = (
        "import sys; from hapticlearn.sim import make_demo_trials;"
        "make_demo_trials(n_objects=60, n_trials=40, random_state=0).save(sys.argv[1], overwrite=True)"
    )
    proc = subprocess.Popen([sys.executable, "-c", script, str(target)])
    deadline = time.time() + 120
    while not list(tmp_path.glob(".k.h5.*.tmp")) and time.time() < deadline and proc.poll() is None:
        time.sleep(0.01)
    time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    stale = list(tmp_path.glob(".k.h5.*.tmp"))
    assert len(stale) == 1 and f".{proc.pid}." in stale[0].name
    assert target.read_bytes() == before
    make_demo_trials(n_objects=2, n_trials=2).save(target, overwrite=True)
    assert [p.name for p in tmp_path.iterdir()] == ["k.h5"]
    assert len(read_trialset(target)) == 4
