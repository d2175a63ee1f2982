"""aeon arrays from ``TrialSet.to_array``: anti-aliased down-sampling, one warning per call, up-sampling unchanged."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from hapticlearn import Signal, Trial, TrialSet


def _tones(freqs: dict[str, float], *, sfreq: float = 2200.0, seconds: float = 3.0) -> TrialSet:
    """One trial per modality name -> a unit sine of that frequency on a 2048-count offset."""
    t = np.arange(int(sfreq * seconds)) / sfreq
    signals = {m: Signal(2048 + np.sin(2 * np.pi * f * t), sfreq, ["PAC"]) for m, f in freqs.items()}
    return TrialSet([Trial({"slide": signals}, trial_id="t0", object_id="o")])


def test_a_tone_above_the_new_nyquist_is_filtered_out_not_aliased():
    # 6600 samples over 3 s -> 1000 points: a rate of 333 Hz, Nyquist 167 Hz; a 1000 Hz tone must vanish
    ts = _tones({"pac": 1000.0})
    filtered = ts.to_array(n_timepoints=1000, antialias=True)[0, 0]
    linear = ts.to_array(n_timepoints=1000, antialias=False)[0, 0]
    assert np.ptp(filtered[20:-20] - 2048) < 0.05  # < 5 % of the tone's 2-count swing survives
    assert np.ptp(linear - 2048) > 1.0  # plain interpolation folds it down to a strong alias
    np.testing.assert_allclose(filtered.mean(), 2048, atol=1e-3)


def test_a_tone_below_the_new_nyquist_is_kept_on_the_same_grid_as_linear_interpolation():
    ts = _tones({"pac": 10.0})
    out = ts.to_array(n_timepoints=1000, antialias=True)[0, 0]
    grid = np.linspace(0.0, 6599 / 2200, 1000)  # first to last sample, as for up-sampling
    np.testing.assert_allclose(out[5:-5], 2048 + np.sin(2 * np.pi * 10 * grid[5:-5]), atol=0.01)


def test_constants_and_ramps_keep_their_edges():
    ramp = 100 + 0.5 * np.arange(450.0)
    ts = TrialSet([Trial({"e": {"m": Signal(np.vstack([ramp, np.full(450, 7.0)]), 100.0, ["a", "b"])}},
                         trial_id="t", object_id="o")])
    out = ts.to_array(n_timepoints=37, antialias=True)[0]
    np.testing.assert_allclose(out[0], np.linspace(100, 100 + 0.5 * 449, 37), atol=1e-9)
    np.testing.assert_allclose(out[1], 7.0, atol=1e-12)


def test_one_warning_per_call_naming_blocks_and_rates():
    ts = TrialSet.concatenate([_tones({"pac": 50.0}), TrialSet([Trial(
        {"slide": {"pac": Signal(np.zeros(4400), 2200.0, ["PAC"])}}, trial_id="t1", object_id="o")])])
    with pytest.warns(UserWarning) as record:
        ts.to_array(n_timepoints=300)
    assert len(record) == 1
    message = str(record[0].message)
    assert "EP 'slide', modality 'pac' (2200 Hz, 4400-6600 samples in 2 trials)" in message
    assert "antialias=True" in message and "resample_poly" in message
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ts.to_array(n_timepoints=300, antialias=True)
        ts.to_array(n_timepoints=300, antialias=False)
        ts.to_array(n_timepoints=300, align="truncate")  # no resampling at all


def test_up_sampling_and_antialias_false_are_plain_linear_interpolation():
    x = np.array([[0.0, 1.0, 4.0, 9.0]])
    ts = TrialSet([Trial({"e": {"m": Signal(x, 4.0, ["a"])}}, trial_id="t", object_id="o")])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # up-sampling never warns
        up = ts.to_array(n_timepoints=7)[0, 0]
    np.testing.assert_allclose(up, np.interp(np.linspace(0, 3, 7), np.arange(4), x[0]))
    long = np.sin(np.arange(100.0))
    ts = TrialSet([Trial({"e": {"m": Signal(long, 4.0, ["a"])}}, trial_id="t", object_id="o")])
    np.testing.assert_allclose(ts.to_array(n_timepoints=9, antialias=False)[0, 0],
                               np.interp(np.linspace(0, 99, 9), np.arange(100), long), rtol=0, atol=1e-12)


def test_awkward_ratios_give_exact_lengths():
    for n_in, n_out in [(1001, 1000), (22000, 7), (6600, 1), (13, 12), (997, 331)]:
        x = np.linspace(0.0, 1.0, n_in)
        ts = TrialSet([Trial({"e": {"m": Signal(x, 100.0, ["a"])}}, trial_id="t", object_id="o")])
        out = ts.to_array(n_timepoints=n_out, antialias=True)
        assert out.shape == (1, 1, n_out)
        assert np.isfinite(out).all()
        if n_out > 1:
            np.testing.assert_allclose(out[0, 0], np.linspace(0, 1, n_out), atol=1e-6)


@pytest.mark.realdata
def test_real_pac_down_sampling_warns_once_and_follows_the_band_limited_signal(shared_datasets):
    """Real PAC (2200 Hz, 10 s) to 1000 points (100 Hz): compared with the same signal band-limited to 45 Hz
    by FFT, the anti-aliased output is closer than linear interpolation in every trial (measured: median
    mean-absolute error 0.47 vs 1.60 counts over the 59 trials of 22000 samples)."""
    from hapticlearn.datasets import load_pr2_biotac_hold

    ts = load_pr2_biotac_hold(shared_datasets)
    with pytest.warns(UserWarning) as record:
        ts.to_array(modalities=["biotac0_pac"], n_timepoints=1000)
    assert len(record) == 1 and "(2200 Hz, 22000-22022 samples in 60 trials)" in str(record[0].message)
    ts = ts[[t.signal("hold", "biotac0_pac").n_samples == 22000 for t in ts]]
    assert len(ts) == 59
    filtered = ts.to_array(modalities=["biotac0_pac"], n_timepoints=1000, antialias=True)[:, 0]
    linear = ts.to_array(modalities=["biotac0_pac"], n_timepoints=1000, antialias=False)[:, 0]
    raw = np.stack([t.signal("hold", "biotac0_pac").data[0] for t in ts])
    level = raw.mean(axis=1, keepdims=True)
    spectrum = np.fft.rfft(raw - level, axis=1)
    spectrum[:, np.fft.rfftfreq(22000, 1 / 2200) > 45] = 0
    band = np.fft.irfft(spectrum, n=22000, axis=1) + level
    grid = np.linspace(0, 21999, 1000)
    reference = np.stack([np.interp(grid, np.arange(22000), row) for row in band])
    err_filtered = np.abs(filtered - reference)[:, 10:-10].mean(axis=1)
    err_linear = np.abs(linear - reference)[:, 10:-10].mean(axis=1)
    assert (err_filtered < err_linear).all()
    assert np.median(err_filtered) < 0.5 * np.median(err_linear)
