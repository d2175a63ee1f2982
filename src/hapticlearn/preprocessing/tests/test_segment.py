"""ContactSegmenter: golden cuts on synthetic steps, hysteresis, label streams, learned thresholds, real data."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone

from hapticlearn import Signal, Trial, TrialSet
from hapticlearn.preprocessing import ContactSegmenter, hysteresis_runs, label_runs


def _log(pdc: np.ndarray, *, pac_factor: int = 22, trial_id: str = "r0", extra: dict | None = None) -> Trial:
    """A continuous recording: PDC at 100 Hz, a PAC at 2200 Hz whose value is its own sample index."""
    signals = {
        "biotac0": Signal(np.vstack([pdc, np.arange(pdc.size)]), 100.0, ["PDC", "frame"], ["counts", ""], "biotac"),
        "biotac0_pac": Signal(np.arange(pdc.size * pac_factor, dtype=float), 100.0 * pac_factor, ["PAC"]),
        **(extra or {}),
    }
    return Trial({"log": signals}, trial_id=trial_id, object_id="cork", meta={"session": 3})


def _steps() -> np.ndarray:
    """Rest at 1000 for 1 s, contact (+100) for 2 s, rest 1 s, contact 0.5 s, rest 0.5 s: 500 frames."""
    x = np.full(500, 1000.0)
    x[100:300] += 100
    x[400:450] += 100
    return x


def test_golden_cuts_on_steps_with_baseline_and_every_modality_cut_alike():
    ts = TrialSet([_log(_steps())])
    seg = ContactSegmenter(threshold=50.0, baseline=0.5).fit(ts)
    table = seg.segments(ts)
    assert table[["onset_sample", "offset_sample", "baseline_samples", "kept"]].values.tolist() == [
        [100, 300, 50, True],
        [400, 450, 50, True],
    ]
    assert table["onset_time"].tolist() == [1.0, 4.0]
    out = seg.transform(ts)
    assert out.trial_ids.tolist() == ["r0_c00", "r0_c01"]
    assert out.groups.tolist() == ["cork", "cork"]
    first = out[0]
    assert first.eps == ["baseline", "contact"]
    np.testing.assert_array_equal(first.signal("contact", "biotac0").data[1], np.arange(100, 300))
    np.testing.assert_array_equal(first.signal("baseline", "biotac0").data[1], np.arange(50, 100))
    np.testing.assert_array_equal(first.signal("contact", "biotac0_pac").data[0], np.arange(2200, 6600))
    np.testing.assert_array_equal(first.signal("baseline", "biotac0_pac").data[0], np.arange(1100, 2200))
    assert first.signal("contact", "biotac0").units == ("counts", "")
    assert first.meta == {"session": 3, "source_trial": "r0", "episode": 0, "onset_sample": 100,
                          "offset_sample": 300, "onset_time": 1.0, "baseline_samples": 50}
    assert out.provenance["segmented_by"].startswith("ContactSegmenter(")


def test_hysteresis_ignores_chatter_and_baseline_stops_at_the_previous_episode():
    x = np.full(300, 1000.0)
    x[50:200] += 100
    x[120:125] = 1035  # dips to +35: below the threshold (50) but above the release (20): still in contact
    x[205:250] += 100  # a second touch only 5 frames after the first ends
    seg = ContactSegmenter(threshold=50.0, release=20.0, baseline=0.3).fit(TrialSet([_log(x)]))
    table = seg.segments(TrialSet([_log(x)]))
    assert table[["onset_sample", "offset_sample", "baseline_samples"]].values.tolist() == [[50, 200, 30],
                                                                                           [205, 250, 5]]
    no_hyst = ContactSegmenter(threshold=50.0, release=50.0).fit(TrialSet([_log(x)]))
    assert len(no_hyst.segments(TrialSet([_log(x)]))) == 3  # the dip splits the first touch


def test_short_episodes_are_listed_not_silently_dropped():
    x = np.full(200, 0.0)
    x[20:22] = 100  # 20 ms spike
    x[100:180] = 100
    ts = TrialSet([_log(x)])
    seg = ContactSegmenter(threshold=50.0, reference=0.0, min_duration=0.05).fit(ts)
    table = seg.segments(ts)
    assert table["kept"].tolist() == [False, True]
    assert table["reason"][0] == "shorter than min_duration=0.05 s"
    out = seg.transform(ts)
    assert out.trial_ids.tolist() == ["r0_c01"]
    assert out[0].meta["baseline_samples"] == 50  # the spike left out does not shorten the baseline


def test_contact_from_the_first_sample_has_no_baseline(caplog):
    x = np.r_[np.full(100, 900.0), np.full(20, 800.0)]
    ts = TrialSet([_log(x)])
    seg = ContactSegmenter(threshold=50.0, reference=800.0).fit(ts)
    out = seg.transform(ts)
    assert out[0].eps == ["contact"] and out[0].meta["baseline_samples"] == 0
    assert "no room for a baseline" in caplog.text


def test_threshold_learned_from_training_recordings_only():
    rng = np.random.default_rng(0)
    train = TrialSet([_log(1000 + rng.normal(0, 2.0, 500) + 100 * (np.arange(500) >= 200), trial_id=f"r{i}")
                      for i in range(3)])
    seg = ContactSegmenter(n_sigmas=5.0).fit(train)
    assert 7.0 < seg.threshold_ < 13.0  # 5 x sigma (2 counts), robustly estimated
    assert seg.release_ == seg.threshold_ / 2
    assert seg.segments(train)["onset_sample"].tolist() == [200, 200, 200]
    noisy = TrialSet([_log(1000 + rng.normal(0, 20.0, 500), trial_id="other")])
    assert clone(seg).fit(train).threshold_ == seg.threshold_  # what is learned depends on the training set only
    assert ContactSegmenter().fit(noisy).threshold_ > 5 * seg.threshold_
    with pytest.raises(ValueError, match="flat"):
        ContactSegmenter().fit(TrialSet([_log(np.full(100, 5.0))]))


def test_label_stream_cuts_eps_in_order_with_a_baseline():
    codes = np.r_[np.zeros(60), np.full(40, 1), np.full(30, 2), np.zeros(10), np.full(20, 1), np.zeros(40)]
    state = Signal(codes, 100.0, ["state"])
    ts = TrialSet([_log(np.zeros(codes.size), extra={"state": state})])
    seg = ContactSegmenter(method="labels", modality="state", channel="state", labels={1: "squeeze", 2: "hold"},
                           baseline=0.5).fit(ts)
    table = seg.segments(ts)
    assert table[["ep", "onset_sample", "offset_sample", "baseline_samples"]].values.tolist() == [
        ["squeeze", 60, 100, 50], ["hold", 100, 130, 0], ["squeeze_2", 140, 160, 0]]
    out = seg.transform(ts)
    assert len(out) == 1 and out[0].trial_id == "r0"
    assert out[0].eps == ["baseline", "squeeze", "hold", "squeeze_2"]
    np.testing.assert_array_equal(out[0].signal("hold", "biotac0").data[1], np.arange(100, 130))
    np.testing.assert_array_equal(out[0].signal("baseline", "biotac0_pac").data[0], np.arange(220, 1320))
    with pytest.raises(ValueError, match="integer codes"):
        bad = TrialSet([_log(np.zeros(10), extra={"state": Signal(np.full(10, 0.5), 100.0, ["state"])})])
        seg.fit(bad).segments(bad)
    with pytest.raises(ValueError, match="needs labels"):
        ContactSegmenter(method="labels").fit(ts)


def test_helpers_and_errors():
    assert hysteresis_runs(np.array([0, 5, 11, 9, 6, 4, 12, 0]), on=10, off=5) == [(2, 5), (6, 7)]
    assert hysteresis_runs(np.array([11, 11]), on=10, off=5) == [(0, 2)]
    assert hysteresis_runs(np.zeros(5), on=10, off=5) == []
    assert label_runs(np.array([3, 3, 1])) == [(3, 0, 2), (1, 2, 3)]
    with pytest.raises(ValueError, match="must not exceed"):
        hysteresis_runs(np.zeros(3), on=1, off=2)
    ts = TrialSet([_log(np.zeros(50))])
    with pytest.raises(KeyError, match="no channel 'Fz'"):
        ContactSegmenter(channel="Fz", threshold=1.0).fit(ts).segments(ts)
    with pytest.raises(TypeError, match="needs a TrialSet"):
        ContactSegmenter(threshold=1.0).fit(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="release=5.0 must not exceed threshold=1.0"):
        ContactSegmenter(threshold=1.0, release=5.0).fit(ts)
    two = TrialSet([Trial({"a": {"biotac0": Signal(np.zeros(5), 1.0, ["PDC"])},
                           "b": {"biotac0": Signal(np.zeros(5), 1.0, ["PDC"])}}, trial_id="t", object_id="o")])
    with pytest.raises(ValueError, match="pass ep=..."):
        ContactSegmenter(threshold=1.0).fit(two).segments(two)


# -- real data -------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def hold(shared_datasets):
    from hapticlearn.datasets import load_pr2_biotac_hold

    return load_pr2_biotac_hold(shared_datasets)


@pytest.mark.realdata
def test_real_hold_trials_are_in_contact_from_frame_0_to_the_end(hold):
    """PROVENANCE: every HOLD file starts already in contact (F0pdc 962-1365, F1pdc 915-1341) and holds still.

    Against the untouched level of the Penn pilot logs (~850 counts) and a 50-count threshold, each of
    the 60 trials is one contact episode from frame 0 to its last frame (1000, or 1001 for
    black_foam_110_08), with no room for a baseline: what the data says.
    """
    for modality in ("biotac0", "biotac1"):
        seg = ContactSegmenter(modality=modality, threshold=50.0, reference=850.0).fit(hold)
        table = seg.segments(hold)
        assert len(table) == 60 and table["kept"].all()
        assert (table["onset_sample"] == 0).all() and (table["baseline_samples"] == 0).all()
        assert table["offset_sample"].tolist() == [t.meta["n_frames"] for t in hold]
        assert (table["offset_sample"] == 1001).sum() == 1
    out = ContactSegmenter(threshold=50.0, reference=850.0).fit(hold).transform(hold)
    assert len(out) == 60 and out.multilabels["adjectives"].shape == (6, 24)
    first = out[out.metadata["source_trial"].to_numpy() == "acrylic_211_01"][0]
    assert first.signal("contact", "biotac0").data[0].sum() == 1196537  # the whole PDC, unchanged
    assert first.signal("contact", "biotac0_pac").n_samples == 22000


@pytest.mark.realdata
def test_real_hold_onsets_after_a_rest_are_found_to_the_frame(hold):
    """Each real HOLD trial behind 1 s of rest at the pilot level (850 counts + 3-count noise, seeded).

    The onset is the first real frame (100) in all 60 trials, the baseline is the 0.5 s of rest, and the
    episode runs to the trial's end; PAC is cut at frame x 22.
    """
    rng = np.random.default_rng(0)
    trials = []
    for t in hold:
        sig = t.signal("hold", "biotac0")
        rest = 850 + rng.normal(0, 3.0, (1, 100))
        data = np.hstack([np.vstack([rest, np.repeat(sig.data[1:, :1], 100, axis=1)]), sig.data])
        pac = t.signal("hold", "biotac0_pac")
        pac_data = np.hstack([np.full((1, 2200), pac.data[0, 0]), pac.data])
        trials.append(Trial({"log": {"biotac0": Signal(data, sig.sfreq, sig.ch_names, sig.units),
                                     "biotac0_pac": Signal(pac_data, pac.sfreq, pac.ch_names)}},
                            trial_id=t.trial_id, object_id=t.object_id))
    logs = TrialSet(trials)
    seg = ContactSegmenter(threshold=50.0, baseline=0.5).fit(logs)
    table = seg.segments(logs)
    assert len(table) == 60
    assert (table["onset_sample"] == 100).all() and (table["baseline_samples"] == 50).all()
    assert table["offset_sample"].tolist() == [100 + t.meta["n_frames"] for t in hold]
    out = seg.transform(logs)
    for t, episode in zip(hold, out):
        np.testing.assert_array_equal(episode.signal("contact", "biotac0").data, t.signal("hold", "biotac0").data)
        np.testing.assert_array_equal(episode.signal("contact", "biotac0_pac").data,
                                      t.signal("hold", "biotac0_pac").data)


@pytest.mark.realdata
def test_real_slides_start_in_contact_and_golden_release(shared_datasets):
    """PROVENANCE: slide rows are |raw - baseline| and row 0 is already in contact (median row-0 PDC 63).

    With the rest level 0, a 20-count threshold and a 10-count release, every trial 1 of the 20
    materials starts in contact at row 0; mat1_1 (PDC 62 at row 0) loses contact at row 513, the first
    row whose PDC falls below 10 (golden, checked by hand against the CSV).
    """
    from hapticlearn.datasets import load_biotac_slide

    slides = load_biotac_slide(shared_datasets, trials=[1])
    seg = ContactSegmenter(threshold=20.0, release=10.0, reference=0.0, min_duration=0.1).fit(slides)
    table = seg.segments(slides)
    firsts = table[table["kept"]].groupby("trial_id", sort=False).first()
    assert len(firsts) == 20
    pdc0 = {t.trial_id: t.signal("slide", "biotac0").data[0, 0] for t in slides}
    assert all(pdc0[tid] > 20 for tid in firsts.index)
    assert (firsts["onset_sample"] == 0).all()
    mat1 = table[table["trial_id"] == "mat1_1"].iloc[0]
    assert (mat1["onset_sample"], mat1["offset_sample"]) == (0, 513)


# -- the command ---------------------------------------------------------------------------------------------
def test_cli_mirrors_the_python_api_and_refuses_to_overwrite(tmp_path):
    from typer.testing import CliRunner

    from hapticlearn.cli import app
    from hapticlearn.io import read_trialset

    ts = TrialSet([_log(_steps())])
    src, out = tmp_path / "log.h5", tmp_path / "episodes.h5"
    ts.save(src)
    runner = CliRunner()
    args = ["segment", str(src), str(out), "--threshold", "50", "--baseline", "0.5"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "1 recordings -> 2 trials, 2 episodes (threshold 50, release 25)" in result.output
    expected = ContactSegmenter(threshold=50.0, baseline=0.5).fit(ts).transform(ts)
    written = read_trialset(out).load()
    assert written.trial_ids.tolist() == expected.trial_ids.tolist()
    assert [t.signals for t in written] == [t.signals for t in expected]
    again = runner.invoke(app, args)
    assert again.exit_code == 1 and "exists; pass --overwrite" in again.output
    assert runner.invoke(app, [*args, "--overwrite", "--json"]).exit_code == 0
    bad = runner.invoke(app, ["segment", str(src), str(tmp_path / "x.h5"), "--channel", "Fz", "--threshold", "5"])
    assert bad.exit_code == 1 and "no channel 'Fz'" in bad.output
    labels = runner.invoke(app, ["segment", str(src), str(tmp_path / "y.h5"), "--labels", "1squeeze"])
    assert labels.exit_code == 1 and "is not CODE=EP" in labels.output
    assert not (tmp_path / "x.h5").exists() and not (tmp_path / "y.h5").exists()


def test_falling_channels_such_as_electrodes():
    e1 = np.full(300, 3000.0)
    e1[100:220] -= 200  # impedance drops while in contact
    trial = Trial({"log": {"biotac0": Signal(np.vstack([np.zeros(300), e1]), 100.0, ["PDC", "E1"])}},
                  trial_id="r0", object_id="cork")
    ts = TrialSet([trial])
    seg = ContactSegmenter(channel="E1", direction="fall", threshold=100.0).fit(ts)
    assert seg.segments(ts)[["onset_sample", "offset_sample"]].values.tolist() == [[100, 220]]
    assert ContactSegmenter(channel="E1", threshold=100.0).fit(ts).segments(ts).empty  # it never rises
