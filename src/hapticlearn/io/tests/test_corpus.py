"""Sharded corpora: round trips (property-based), agreement checks, laziness, features by shard, simulation."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.exceptions import NotFittedError

from hapticlearn import TrialSet, read_trialset
from hapticlearn.features import ChannelStatistics
from hapticlearn.io import FormatError, H5LazyArray, ShardedTrialSet, open_corpus, transform_by_shard, write_corpus
from hapticlearn.io._corpus import MANIFEST_NAME, shard_name
from hapticlearn.sim import iter_simulated_shards, make_demo_trials, simulate, simulate_corpus


def _arrays_trialset(n_trials: int, *, n_objects: int = 3, seed: int = 0, prefix: str = "t", **kwargs) -> TrialSet:
    """A small TrialSet with two blocks at two rates, labels and a multilabel task; ``kwargs`` override parts."""
    rng = np.random.default_rng(seed)
    objects_ids = [f"obj{i % n_objects}" for i in range(n_trials)]
    present = list(dict.fromkeys(objects_ids))
    objects = pd.DataFrame(
        {"material": [f"m{int(o[3:]) % 2}" for o in present], "hardness": [float(o[3:]) for o in present]},
        index=pd.Index(present, name="object_id"),
    )
    adjectives = pd.DataFrame({"soft": [int(o[3:]) % 2 for o in present], "rough": 1}, index=objects.index)
    arrays = {
        "squeeze/biotac": rng.normal(size=(n_trials, 3, 20)),
        "slide/pac": rng.normal(size=(n_trials, 1, 44)),
    }
    options = dict(
        sfreq={"squeeze/biotac": 100.0, "slide/pac": 2200.0},
        ch_names={"squeeze/biotac": ["pdc", "tac", "tdc"], "slide/pac": ["pac"]},
        objects=objects,
        multilabels={"adjectives": adjectives},
    )
    options.update(kwargs)
    return TrialSet.from_arrays(
        arrays, object_ids=objects_ids, trial_ids=[f"{prefix}{i:03d}" for i in range(n_trials)], **options
    )


def _same_content(a: TrialSet, b: TrialSet) -> None:
    """Arrays, labels, groups and order are equal (and the whole TrialSets compare equal)."""
    assert list(a.trial_ids) == list(b.trial_ids)
    assert list(a.groups) == list(b.groups)
    for ep in a.eps:
        np.testing.assert_array_equal(a.to_array(eps=ep, antialias=True), b.to_array(eps=ep, antialias=True))
    for task in a.tasks:
        ya, ca = a.labels(task)
        yb, cb = b.labels(task)
        np.testing.assert_array_equal(ya, yb)
        np.testing.assert_array_equal(ca, cb)
    pd.testing.assert_frame_equal(a.metadata, b.metadata)
    assert a == b


# -- round trips -----------------------------------------------------------------------------------
def test_round_trip_demo_trials(tmp_path):
    trials = make_demo_trials(n_objects=5, n_trials=3, random_state=0)
    manifest = write_corpus(trials, tmp_path / "corpus", n_shards=4)
    assert manifest == tmp_path / "corpus" / MANIFEST_NAME
    assert sorted(p.name for p in (tmp_path / "corpus").iterdir()) == [MANIFEST_NAME] + [
        shard_name(k) for k in range(4)
    ]
    corpus = open_corpus(tmp_path / "corpus")
    assert isinstance(corpus, ShardedTrialSet)
    assert corpus.n_shards == 4
    assert corpus.shard_bounds == [(0, 4), (4, 8), (8, 12), (12, 15)]  # np.array_split of 15 trials
    _same_content(trials, corpus)
    info = json.loads(manifest.read_text())
    assert [e["n_trials"] for e in info["shards"]] == [4, 4, 4, 3]
    assert info["n_trials"] == 15
    assert all(len(e["sha256"]) == 64 for e in info["shards"])
    # the object photos/labels of an object cut across two shards are merged, not doubled
    assert corpus.n_objects == trials.n_objects == 5


@settings(max_examples=8, suppress_health_check=[HealthCheck.too_slow], deadline=None)
@given(n_trials=st.integers(1, 8), n_shards=st.integers(1, 6), batch=st.integers(1, 9), seed=st.integers(0, 3))
def test_round_trip_any_shard_count(n_trials, n_shards, batch, seed):
    n_shards = min(n_shards, n_trials)
    trials = _arrays_trialset(n_trials, seed=seed)
    with tempfile.TemporaryDirectory() as tmp:
        write_corpus(trials, Path(tmp) / "c", n_shards=n_shards, compression="none")
        corpus = read_trialset(Path(tmp) / "c")
        sizes = [len(p) for p in np.array_split(np.arange(n_trials), n_shards)]
        assert [b - a for a, b in corpus.shard_bounds] == sizes
        assert [len(part) for _, part in corpus.iter_shards()] == sizes
        _same_content(trials, corpus)
        stats = ChannelStatistics().fit(trials)
        expected = stats.transform(trials)
        np.testing.assert_array_equal(transform_by_shard(stats, corpus), expected)
        np.testing.assert_array_equal(transform_by_shard(stats, corpus, batch=batch), expected)


def test_iterable_of_trialsets_is_one_shard_each(tmp_path):
    parts = [_arrays_trialset(4, prefix="a"), _arrays_trialset(2, prefix="b", seed=1)]
    write_corpus(iter(parts), tmp_path / "c")
    corpus = read_trialset(tmp_path / "c")
    assert corpus.shard_bounds == [(0, 4), (4, 6)]
    assert list(corpus.trial_ids) == ["a000", "a001", "a002", "a003", "b000", "b001"]
    with pytest.raises(ValueError, match="n_shards applies to a TrialSet"):
        write_corpus(iter(parts), tmp_path / "d", n_shards=2)


def test_shards_without_manifest_in_name_order(tmp_path):
    folder = tmp_path / "c"
    _arrays_trialset(2, prefix="z").save(folder / "b.h5")
    _arrays_trialset(3, prefix="y").save(folder / "a.h5")
    corpus = read_trialset(folder)
    assert [p.name for p in corpus.shard_paths] == ["a.h5", "b.h5"]
    assert list(corpus.trial_ids) == ["y000", "y001", "y002", "z000", "z001"]
    explicit = open_corpus([folder / "b.h5", folder / "a.h5"])  # an explicit list keeps its order
    assert list(explicit.trial_ids) == ["z000", "z001", "y000", "y001", "y002"]


# -- laziness ----------------------------------------------------------------------------------------
def test_opening_reads_no_signal(tmp_path, monkeypatch):
    write_corpus(_arrays_trialset(6), tmp_path / "c", n_shards=3)
    loads = []
    original = H5LazyArray.load
    monkeypatch.setattr(H5LazyArray, "load", lambda self: loads.append(self.name) or original(self))
    corpus = read_trialset(tmp_path / "c")
    assert loads == []
    assert not any(sig.is_loaded for t in corpus for mods in t.signals.values() for sig in mods.values())
    # tables, labels and groups come without reading a signal either
    corpus.labels("material"), corpus.labels("adjectives"), corpus.groups, corpus[2:5], corpus.metadata
    assert loads == []
    corpus.to_array(eps=["squeeze"])
    assert len(loads) == 6  # one squeeze block per trial, read when asked for
    assert read_trialset(tmp_path / "c", preload=True)[0].signal("squeeze", "biotac").is_loaded


# -- writer rules ---------------------------------------------------------------------------------------
def test_write_never_overwrites_unless_asked(tmp_path):
    folder = tmp_path / "c"
    write_corpus(_arrays_trialset(6), folder, n_shards=3)
    before = {p.name: p.stat().st_mtime_ns for p in folder.iterdir()}
    with pytest.raises(FileExistsError, match="pass overwrite=True"):
        write_corpus(_arrays_trialset(4, prefix="n"), folder, n_shards=2)
    assert {p.name: p.stat().st_mtime_ns for p in folder.iterdir()} == before
    write_corpus(_arrays_trialset(4, prefix="n"), folder, n_shards=2, overwrite=True)
    assert sorted(p.name for p in folder.iterdir()) == [MANIFEST_NAME, shard_name(0), shard_name(1)]
    assert list(read_trialset(folder).trial_ids) == ["n000", "n001", "n002", "n003"]


@pytest.mark.parametrize("n_shards", [0, 7, 2.0, True])
def test_write_rejects_bad_shard_counts(tmp_path, n_shards):
    with pytest.raises(ValueError, match="n_shards"):
        write_corpus(_arrays_trialset(6), tmp_path / "c", n_shards=n_shards)
    assert not (tmp_path / "c").exists()


def test_write_rejects_duplicate_ids_across_parts(tmp_path):
    with pytest.raises(ValueError, match=r"trial id 't000' is in two shards: shard-00000.h5 and shard-00001.h5"):
        write_corpus([_arrays_trialset(2), _arrays_trialset(2)], tmp_path / "c")
    assert not (tmp_path / "c" / MANIFEST_NAME).exists()  # no manifest: the corpus does not look complete


# -- shards that disagree, damaged manifests -----------------------------------------------------------
def _two_shards(tmp_path: Path, second: TrialSet) -> Path:
    folder = tmp_path / "c"
    _arrays_trialset(3, prefix="a").save(folder / "s0.h5")
    second.save(folder / "s1.h5")
    return folder


def test_mismatched_channels_name_shard_and_field(tmp_path):
    other = _arrays_trialset(2, prefix="b", ch_names={"squeeze/biotac": ["pdc", "tac", "e1"], "slide/pac": ["pac"]})
    folder = _two_shards(tmp_path, other)
    with pytest.raises(FormatError, match=r"s1\.h5: EP 'squeeze', modality 'biotac': channels \['pdc', 'tac', 'e1'\]"):
        read_trialset(folder)


def test_mismatched_rates_name_shard_and_field(tmp_path):
    other = _arrays_trialset(2, prefix="b", sfreq={"squeeze/biotac": 50.0, "slide/pac": 2200.0})
    with pytest.raises(FormatError, match=r"s1\.h5: EP 'squeeze', modality 'biotac': sampling rates \[50\.0\] Hz"):
        read_trialset(_two_shards(tmp_path, other))


def test_mismatched_labels_name_shard_and_field(tmp_path):
    other = _arrays_trialset(2, prefix="b")
    other.objects = other.objects.rename(columns={"hardness": "stiffness"})
    with pytest.raises(FormatError, match=r"s1\.h5: label columns \['material', 'stiffness'\] differ"):
        read_trialset(_two_shards(tmp_path, other))
    other = _arrays_trialset(2, prefix="b")
    other.multilabels["adjectives"] = other.multilabels["adjectives"].rename(columns={"rough": "smooth"})
    with pytest.raises(FormatError, match=r"s1\.h5: multilabel task 'adjectives': labels \['soft', 'smooth'\]"):
        read_trialset(_two_shards(tmp_path / "x", other))
    other = _arrays_trialset(2, prefix="b")
    other.objects.loc["obj0", "material"] = "glass"  # obj0 is in both shards, with different labels
    with pytest.raises(
        FormatError, match=r"s1\.h5: objects table: object 'obj0' has different values of \['material'\]"
    ):
        read_trialset(_two_shards(tmp_path / "y", other))


def test_duplicate_trial_ids_name_both_shards(tmp_path):
    folder = _two_shards(tmp_path, _arrays_trialset(2, prefix="a"))
    with pytest.raises(ValueError, match=r"trial id 'a000' is in two shards: .*s0\.h5 and .*s1\.h5"):
        read_trialset(folder)


def test_missing_shard_listed_in_manifest(tmp_path):
    write_corpus(_arrays_trialset(6), tmp_path / "c", n_shards=3)
    (tmp_path / "c" / shard_name(1)).unlink()
    with pytest.raises(FileNotFoundError, match=r"corpus\.json lists shard 'shard-00001\.h5', which is missing"):
        read_trialset(tmp_path / "c")


def test_manifest_checks_size_count_and_checksum(tmp_path):
    folder = tmp_path / "c"
    write_corpus(_arrays_trialset(6), folder, n_shards=2)
    manifest = json.loads((folder / MANIFEST_NAME).read_text())
    manifest["shards"][1]["n_trials"] = 4
    (folder / MANIFEST_NAME).write_text(json.dumps(manifest))
    with pytest.raises(FormatError, match=r"shard-00001\.h5: 3 trials, but corpus\.json records 4"):
        open_corpus(folder)
    manifest["shards"][1]["n_trials"] = 3
    manifest["shards"][0]["sha256"] = "0" * 64
    (folder / MANIFEST_NAME).write_text(json.dumps(manifest))
    assert len(open_corpus(folder)) == 6  # checksums are only read when asked for
    with pytest.raises(FormatError, match=r"shard-00000\.h5: SHA-256 differs"):
        open_corpus(folder, verify=True)
    with open(folder / shard_name(0), "ab") as f:
        f.write(b"\0")
    with pytest.raises(FormatError, match=r"shard-00000\.h5: \d+ bytes, but corpus\.json records \d+"):
        open_corpus(folder)
    (folder / MANIFEST_NAME).write_text('{"format": "something else"}')
    with pytest.raises(FormatError, match=r"corpus\.json: field 'format' must be 'hapticlearn.corpus'"):
        open_corpus(folder)


def test_empty_folder_and_missing_paths(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="no corpus.json and no shard files"):
        read_trialset(tmp_path / "empty")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        open_corpus(tmp_path / "nothing")
    with pytest.raises(ValueError, match="empty list"):
        open_corpus([])


def test_unlisted_shard_is_ignored_with_a_warning(tmp_path):
    write_corpus(_arrays_trialset(4), tmp_path / "c", n_shards=2)
    _arrays_trialset(1, prefix="x").save(tmp_path / "c" / "stray.h5")
    with pytest.warns(UserWarning, match=r"not in corpus\.json are ignored: \['stray\.h5'\]"):
        assert len(read_trialset(tmp_path / "c")) == 4


# -- features shard by shard -----------------------------------------------------------------------------
def test_transform_by_shard_paths_dataframes_and_unfitted(tmp_path):
    trials = _arrays_trialset(7)
    write_corpus(trials, tmp_path / "c", n_shards=3)
    stats = ChannelStatistics().fit(trials)
    np.testing.assert_array_equal(transform_by_shard(stats, tmp_path / "c"), stats.transform(trials))
    np.testing.assert_array_equal(transform_by_shard(stats, trials, batch=2), stats.transform(trials))
    frame = transform_by_shard(ChannelStatistics().set_output(transform="pandas").fit(trials), tmp_path / "c")
    assert isinstance(frame, pd.DataFrame) and frame.shape == (7, 24) and list(frame.index) == list(range(7))
    with pytest.raises(NotFittedError):
        transform_by_shard(ChannelStatistics(), tmp_path / "c")
    np.testing.assert_array_equal(transform_by_shard(stats, tmp_path / "c", batch=2), stats.transform(trials))
    with pytest.raises(ValueError, match="batch must be an integer >= 1"):
        transform_by_shard(stats, trials, batch=0)
    # given paths, shards are opened one at a time and still checked against each other
    folder = _two_shards(tmp_path / "dup", _arrays_trialset(2, prefix="a"))
    with pytest.raises(ValueError, match=r"trial id 'a000' is in two shards"):
        transform_by_shard(stats, folder)


# -- simulated corpora -------------------------------------------------------------------------------------
def _sorted(ts: TrialSet) -> TrialSet:
    return ts[np.argsort(ts.trial_ids.astype(str), kind="stable")]


@pytest.mark.parametrize(
    "preset",
    [
        "nico",
        pytest.param("phac", marks=pytest.mark.slow),
        pytest.param("vhac", marks=pytest.mark.slow),
        pytest.param("vt", marks=pytest.mark.slow),
    ],
)
def test_simulate_corpus_equals_simulate(tmp_path, preset):
    whole = simulate(preset, size="tiny", random_state=3)
    simulate_corpus(preset, tmp_path / "c", 3, size="tiny", random_state=3)
    corpus = read_trialset(tmp_path / "c")
    assert corpus.n_shards == 3 and corpus.provenance["n_shards"] == "3"
    corpus.provenance.pop("n_shards")
    assert _sorted(corpus) == _sorted(whole)  # the same trials, labels and photos; only the order differs
    pd.testing.assert_frame_equal(corpus.objects, whole.objects)
    shard_objects = [set(part.groups) for _, part in corpus.iter_shards()]
    assert sum(len(s) for s in shard_objects) == len(set().union(*shard_objects))  # disjoint objects


def test_simulated_shards_are_generated_one_at_a_time():
    shards = iter_simulated_shards("nico", 4, n_objects=8, n_trials=2, random_state=1)
    first = next(shards)  # only the first shard exists so far
    assert len(first) == 4 and sorted(set(first.groups)) == sorted(first.objects.index)
    rest = list(shards)
    assert [len(s) for s in rest] == [4, 4, 4]
    again = list(iter_simulated_shards("nico", 2, n_objects=8, n_trials=2, random_state=1))
    assert _sorted(TrialSet.concatenate([first, *rest])).to_array().tobytes() == (
        _sorted(TrialSet.concatenate(again)).to_array().tobytes()
    )  # same seed, another shard count: the same numbers
    with pytest.raises(ValueError, match="n_shards=9 is more than n_objects=8"):
        iter_simulated_shards("nico", 9, n_objects=8, n_trials=2)
    with pytest.raises(ValueError, match="preset must be one of"):
        iter_simulated_shards("nope", 2)


# -- docs/corpora.md runs as written ---------------------------------------------------------------------
DOC = Path(__file__).resolve().parents[4] / "docs" / "corpora.md"


@pytest.mark.skipif(not DOC.is_file(), reason=f"{DOC} not found (tests run from a source checkout)")
def test_corpora_doc_runs_as_written(tmp_path, monkeypatch, capsys):
    import re

    text = DOC.read_text(encoding="utf-8")
    example = text[text.index("## A worked example") :]
    code, printed = re.findall(r"```python\n(.*?)```.*?It prints:\n\n```text\n(.*?)```", example, re.S)[0]
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(tempfile, "mkdtemp", lambda *a, **k: str(tmp_path / "home"))
    exec(compile(code, str(DOC), "exec"), {})
    assert capsys.readouterr().out == printed
