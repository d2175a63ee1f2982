"""The NWB bridge: TimeSeries per modality, EPs as intervals, labels as tables; exact round trips (memory, disk)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

pynwb = pytest.importorskip("pynwb", reason="the NWB bridge needs pynwb (the [nwb] extra)")

from hapticlearn import Signal, Trial, TrialSet  # noqa: E402
from hapticlearn.io import from_nwb, to_nwb  # noqa: E402
from hapticlearn.sim import make_demo_trials  # noqa: E402


@pytest.fixture(scope="module")
def labelled() -> TrialSet:
    demo = make_demo_trials(n_objects=3, n_trials=2, random_state=0)
    objects = demo.objects.copy()
    objects.loc[objects.index[1], "material"] = None  # a missing string
    objects["hardness"] = [1, 5, 3]
    adjectives = pd.DataFrame({"soft": [1, 0, 0], "cool": [0, 1, 1]}, index=objects.index)
    trials = [Trial(t.signals, trial_id=t.trial_id, object_id=t.object_id,
                    meta={**t.meta, "score": 0.5 * i, "ok": i % 2 == 0}) for i, t in enumerate(demo)]
    rng = np.random.default_rng(0)
    trials[0] = Trial(trials[0].signals, trial_id=trials[0].trial_id, object_id=trials[0].object_id,
                      meta=trials[0].meta, images={"gel": rng.integers(0, 255, (5, 4, 3), dtype=np.uint8),
                                                   "depth": rng.normal(size=(3, 2)).astype(np.float32)})
    photos = {objects.index[2]: {"top": rng.integers(0, 255, (6, 6, 4), dtype=np.uint8)}}
    return TrialSet(trials, objects=objects, multilabels={"adjectives": adjectives}, object_images=photos,
                    provenance={"source": "hapticlearn.sim.make_demo_trials", "licence": "CC0"})


def test_layout_time_series_intervals_and_tables(labelled):
    nwb = labelled.to_nwb()
    assert isinstance(nwb, pynwb.NWBFile)
    assert list(nwb.acquisition) == ["biotac0", "biotac0_pac"]
    dc = nwb.acquisition["biotac0"]
    # 6 trials x (squeeze 200 + slide 300) samples, channels on the second axis
    assert dc.data.shape == (6 * 500, 22) and dc.unit == "counts"
    eps = nwb.intervals["eps"].to_dataframe()
    assert len(eps) == 12 and eps["ep"].tolist()[:2] == ["squeeze", "slide"]
    # first trial: squeeze 0-2 s, 1 s gap, slide 3-6 s (PAC 3 s, DC 3 s)
    assert eps["start_time"].tolist()[:2] == [0.0, 3.0] and eps["stop_time"].tolist()[:2] == [2.0, 6.0]
    slide_refs = nwb.intervals["eps"]["timeseries"][1]
    assert [(r.timeseries.name, r.idx_start, r.count) for r in slide_refs] == [("biotac0", 200, 300),
                                                                                 ("biotac0_pac", 0, 6600)]
    assert len(nwb.trials) == 6 and nwb.trials["trial_id"][0] == "foam_00_t00"
    module = nwb.processing["hapticlearn"]
    assert sorted(module.data_interfaces) == ["multilabel_adjectives", "object_images_0000000", "objects",
                                              "trial_images_0000000"]
    np.testing.assert_array_equal(dc.data[200:500].T, labelled[0].signal("slide", "biotac0").data)


def test_round_trip_in_memory_is_exact(labelled):
    back = from_nwb(labelled.to_nwb())
    assert back == labelled
    assert back.objects.equals(labelled.objects) and pd.isna(back.objects["material"].iloc[1])
    assert [type(v) for v in back[1].meta.values()] == [type(v) for v in labelled[1].meta.values()]
    assert list(back[0].images) == ["gel", "depth"] and back[0].image("depth").dtype == np.float32
    np.testing.assert_array_equal(back.object_image(labelled.objects.index[2], "top"),
                                  labelled.object_image(labelled.objects.index[2], "top"))


def test_round_trip_on_disk_is_exact_atomic_and_never_overwrites(labelled, tmp_path):
    path = labelled.to_nwb(tmp_path / "set.nwb")
    assert path == tmp_path / "set.nwb" and sorted(p.name for p in tmp_path.iterdir()) == ["set.nwb"]
    assert TrialSet.from_nwb(path) == labelled
    with pytest.raises(FileExistsError, match="pass overwrite=True"):
        labelled.to_nwb(path)
    labelled[:2].to_nwb(path, overwrite=True)
    assert len(from_nwb(path)) == 2
    with pytest.raises(ValueError, match="must end in .nwb"):
        to_nwb(labelled, tmp_path / "set.h5")


def test_ragged_sets_and_what_nwb_cannot_hold(tmp_path):
    t0 = Trial({"tap": {"f": Signal([[1.0, 2.0, 3.0]], 10.0, ["Fz"], ["N"]),
                        "g": Signal([[0.1, 0.2], [0.3, 0.4]], 10.0, ["x", "y"], ["m", "m/s"])}},
               trial_id="a", object_id="o1", images={"photo": np.zeros((2, 2, 2), dtype=np.uint8)})
    t1 = Trial({"press": {"g": Signal([[5.0], [6.0]], 10.0, ["x", "y"], ["m", "m/s"])},
                "tap": {"f": Signal([[7.0]], 10.0, ["Fz"], ["N"])}}, trial_id="b", object_id="o2")
    ts = TrialSet([t0, t1])
    with pytest.raises(ValueError, match=r"trial 'a', image 'photo': NWB holds .* got \(2, 2, 2\)"):
        ts.to_nwb()
    ts = TrialSet([Trial(t0.signals, trial_id="a", object_id="o1"), t1])
    back = from_nwb(ts.to_nwb())
    assert back[1].eps == ["press", "tap"] and back[0].modalities("tap") == ["f", "g"]
    assert back.trial_ids.tolist() == ["a", "b"]
    assert back[0].signals == t0.signals and back[1] == t1
    assert ts.to_nwb().acquisition["g"].unit == "mixed"
    other = TrialSet([t1, Trial({"tap": {"f": Signal([[1.0]], 20.0, ["Fz"], ["N"])}}, trial_id="c", object_id="o")])
    with pytest.raises(ValueError, match="trial 'c', EP 'tap', modality 'f': rate, channels"):
        other.to_nwb()
    foreign = pynwb.NWBFile(session_description="x", identifier="x", session_start_time=pd.Timestamp.now("UTC"))
    with pytest.raises(ValueError, match="not written by hapticlearn"):
        from_nwb(foreign)
    with pytest.raises(FileNotFoundError):
        from_nwb(tmp_path / "missing.nwb")


@pytest.mark.realdata
def test_real_hold_trials_round_trip(shared_datasets, tmp_path):
    from hapticlearn.datasets import load_pr2_biotac_hold

    full = load_pr2_biotac_hold(shared_datasets)
    ts = full[np.isin(full.trial_ids, ["acrylic_211_01", "black_foam_110_08", "steel_vase_702_01"])]
    path = ts.to_nwb(tmp_path / "hold.nwb")
    back = from_nwb(path)
    assert back == ts
    by_id = {t.trial_id: t for t in back}
    assert by_id["black_foam_110_08"].signal("hold", "biotac0").n_samples == 1001  # the one 1001-frame trial
    assert by_id["acrylic_211_01"].signal("hold", "biotac0").data[0].sum() == 1196537
    assert back.multilabels["adjectives"].loc["211"].sum() == 5
