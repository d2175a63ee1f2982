"""The long-table bridge: exact round trips (hypothesis), golden rows, clear errors, real data counts."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hapticlearn import Signal, Trial, TrialSet
from hapticlearn.io import DATAFRAME_COLUMNS, from_dataframe, to_dataframe
from hapticlearn.sim import make_demo_trials

names = st.text(st.characters(codec="utf-8", exclude_characters="/\x00"), min_size=1, max_size=6).filter(
    lambda s: s not in {".", ".."}
)
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@st.composite
def small_trialsets(draw) -> TrialSet:
    """1-4 trials, 1-2 EPs x 1-2 modalities each (not all trials have all), 1-3 channels, 1-6 samples."""
    eps = draw(st.lists(names, min_size=1, max_size=2, unique=True))
    mods = draw(st.lists(names, min_size=1, max_size=2, unique=True))
    layout = {m: draw(st.lists(names, min_size=1, max_size=3, unique=True)) for m in mods}
    units = {m: draw(st.lists(st.sampled_from(["", "counts", "N", "mm"]), min_size=len(c), max_size=len(c)))
             for m, c in layout.items()}
    trials = []
    for i in range(draw(st.integers(1, 4))):
        signals = {}
        for ep in draw(st.lists(st.sampled_from(eps), min_size=1, max_size=len(eps), unique=True)):
            for mod in draw(st.lists(st.sampled_from(mods), min_size=1, max_size=len(mods), unique=True)):
                data = draw(arrays(np.float64, (len(layout[mod]), draw(st.integers(1, 6))), elements=finite))
                sfreq = draw(st.sampled_from([1.0, 100.0, 2200.0, 33.3]))
                sensor = draw(st.sampled_from(["", "biotac"]))
                signals.setdefault(ep, {})[mod] = Signal(data, sfreq, layout[mod], units[mod], sensor)
        trials.append(Trial(signals, trial_id=f"t{i}", object_id=draw(st.sampled_from(["a", "b/c", "é"]))))
    return TrialSet(trials)


@settings(max_examples=25, deadline=None)
@given(ts=small_trialsets())
def test_round_trip_is_exact_on_generated_trialsets(ts):
    df = to_dataframe(ts)
    assert list(df.columns) == list(DATAFRAME_COLUMNS)
    assert len(df) == sum(s.n_channels * s.n_samples for t in ts for m in t.signals.values() for s in m.values())
    back = from_dataframe(df, objects=ts.objects)
    assert back == ts
    # EP and modality order survive too (Trial equality compares dicts, not their order)
    assert [t.eps for t in back] == [t.eps for t in ts]
    assert [[list(m) for m in t.signals.values()] for t in back] == [[list(m) for m in t.signals.values()] for t in ts]


@settings(max_examples=10, deadline=None)
@given(ts=small_trialsets(), seed=st.integers(0, 2**32 - 1))
def test_sample_order_within_a_channel_does_not_matter(ts, seed):
    df = to_dataframe(ts)
    block = (df["sample"].to_numpy() == 0).cumsum()  # one block per (trial, EP, modality, channel), in order
    perm = np.random.default_rng(seed).permutation(len(df))
    shuffled = df.iloc[perm].iloc[np.argsort(block[perm], kind="stable")]
    assert from_dataframe(shuffled) == ts


def test_golden_rows():
    ts = TrialSet([Trial({"hold": {"f": Signal([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], 2.0, ["x", "y"], ["N", "m"])}},
                         trial_id="t0", object_id="o")])
    df = ts.to_dataframe()
    assert df["channel"].tolist() == ["x"] * 3 + ["y"] * 3
    assert df["unit"].tolist() == ["N"] * 3 + ["m"] * 3
    assert df["sample"].tolist() == [0, 1, 2, 0, 1, 2]
    assert df["time"].tolist() == [0.0, 0.5, 1.0, 0.0, 0.5, 1.0]
    assert df["value"].tolist() == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    assert isinstance(df["ep"].dtype, pd.CategoricalDtype)


def test_metadata_objects_and_selection_come_back():
    ts = make_demo_trials(n_objects=3, n_trials=2, random_state=1)
    df = ts.to_dataframe(eps="slide", modalities=["biotac0"])
    assert set(df["ep"]) == {"slide"} and set(df["modality"]) == {"biotac0"}
    assert len(df) == 6 * 22 * 300
    full = from_dataframe(ts.to_dataframe(), metadata=ts.metadata, objects=ts.objects, provenance=ts.provenance)
    assert full == ts
    assert full.metadata.equals(ts.metadata)


def test_bad_tables_are_refused_with_the_place():
    ts = make_demo_trials(n_objects=1, n_trials=1, random_state=0)
    df = ts.to_dataframe(eps="squeeze")
    with pytest.raises(ValueError, match=r"missing columns \['sfreq'\]"):
        from_dataframe(df.drop(columns="sfreq"))
    gap = df[~((df["channel"] == "TDC") & (df["sample"] == 5))]
    with pytest.raises(ValueError, match="EP 'squeeze', modality 'biotac0': channels have different numbers"):
        from_dataframe(gap)
    dup = df.copy()
    dup.loc[(dup["channel"] == "PDC") & (dup["sample"] == 5), "sample"] = 6
    with pytest.raises(ValueError, match="channel 'PDC': samples must be 0..199 once each, got 6 at position 5"):
        from_dataframe(dup)
    rate = df.copy()
    rate.loc[rate.index[3], "sfreq"] = 50.0
    with pytest.raises(ValueError, match="column 'sfreq' must have one value"):
        from_dataframe(rate)
    with pytest.raises(TypeError, match="needs a TrialSet"):
        to_dataframe(df)


@pytest.mark.realdata
def test_real_hold_trials_long_table_counts(shared_datasets):
    from hapticlearn.datasets import load_pr2_biotac_hold

    full = load_pr2_biotac_hold(shared_datasets)
    ts = full[np.isin(full.trial_ids, ["acrylic_211_01", "acrylic_211_02", "acrylic_211_03"])]
    df = ts.to_dataframe(modalities=["biotac0", "biotac0_pac"])
    # acrylic_211_01..03: 22 channels x 1000 frames at 100 Hz + 22000 PAC samples, each
    assert len(df) == 3 * (22 * 1000 + 22000)
    first = df[(df["trial_id"] == "acrylic_211_01") & (df["channel"] == "PDC")]
    assert first["value"].iloc[0] == 1170 and first["value"].iloc[-1] == 1195 and first["value"].sum() == 1196537
    back = from_dataframe(df)
    assert back.trial_ids.tolist() == ts.trial_ids.tolist()
    for t, b in zip(ts, back):
        assert b.signals == {"hold": {m: t.signal("hold", m) for m in ("biotac0", "biotac0_pac")}}
