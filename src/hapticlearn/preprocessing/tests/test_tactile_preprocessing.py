"""Tactile preprocessing: golden values, invariants, shapes and names, and train-only statistics."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.pipeline import make_pipeline

from hapticlearn import TrialSet
from hapticlearn._trial import Signal, Trial
from hapticlearn.preprocessing import (
    HAPTIC_IMAGE_LAYOUTS,
    BaselineZeroing,
    ElectrodePCA,
    FingerConcatenation,
    FixedLengthResampler,
    ForceNorm,
    HapticImage,
    PACDownsampler,
    PACStableCrop,
    SignalMinMaxScaler,
    SignalStandardScaler,
    SubsampleAugmenter,
    TrimCompress,
    resample_signal,
    subsample_augment,
    subsample_to,
    unroll_pac,
)

EPS = ("squeeze", "hold", "slow_slide", "fast_slide")
DC = ("PDC", "TDC", "TAC") + tuple(f"E{i}" for i in range(1, 20))


def _phac_like(n_trials=8, seed=0, fingers=("biotac0",)):
    """Trials with the four PHAC EPs; squeeze length varies per trial, PAC at 22 x the frame rate."""
    rng = np.random.default_rng(seed)
    trials = []
    for i in range(n_trials):
        signals = {}
        for j, ep in enumerate(EPS):
            n = 150 + 10 * i if ep == "squeeze" else 200 + 20 * j
            signals[ep] = {}
            for f in fingers:
                base = np.r_[900.0, 2000.0, 2100.0, np.full(19, 3000.0)][:, None]
                latent = np.cumsum(rng.normal(size=(2, n)), axis=1)
                mix = np.outer(np.linspace(1, 2, 19), [1, 0]) + np.outer(np.linspace(-1, 1, 19), [0, 1])
                elec = mix @ latent + rng.normal(0, 0.1, (19, n))
                dc = base + np.vstack([10 * latent[:1], rng.normal(0, 1, (2, n)), elec]) + 5 * i
                signals[ep][f] = Signal(dc, 100.0, DC)
                signals[ep][f"{f}_pac"] = Signal(1700 + rng.normal(0, 5, (1, 22 * n)), 2200.0, ("PAC",))
        trials.append(Trial(signals, trial_id=f"t{i}", object_id=f"o{i // 2}"))
    return TrialSet(trials)


@pytest.fixture(scope="module")
def ts():
    return _phac_like()


# -- baseline zeroing ---------------------------------------------------------------------------
def test_baseline_zeroing_golden_and_offset_invariance(ts):
    X = np.array([[[3.0, 5.0, 9.0, 1.0]]])
    np.testing.assert_allclose(BaselineZeroing(n_samples=2).fit_transform(X), [[[-1.0, 1.0, 5.0, -3.0]]])
    out = BaselineZeroing(n_samples=5).fit_transform(ts)
    again = BaselineZeroing(n_samples=5).fit_transform(
        BaselineZeroing(n_samples=5).fit(ts).transform(ts)
    )  # idempotent: the start is already zero
    s0, s1 = out[0].signal("hold", "biotac0"), again[0].signal("hold", "biotac0")
    np.testing.assert_allclose(s0.data[:, :5].mean(axis=1), 0, atol=1e-9)
    np.testing.assert_allclose(s0.data, s1.data, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(st.floats(-1e4, 1e4), st.integers(1, 6))
def test_baseline_zeroing_removes_any_offset(offset, k):
    rng = np.random.default_rng(1)
    X = rng.normal(size=(2, 3, 12))
    z = BaselineZeroing(n_samples=k)
    np.testing.assert_allclose(z.fit_transform(X + offset), z.fit_transform(X), atol=1e-7)


# -- scalers -------------------------------------------------------------------------------------
def test_standard_scaler_pools_signal_types_per_ep(ts):
    sc = SignalStandardScaler().fit(ts)
    assert {"hold/PDC", "hold/electrodes", "squeeze/PAC"} <= set(sc.stats_)
    out = sc.transform(ts)
    pooled = np.concatenate(
        [t.signal("hold", "biotac0").pick([f"E{i}" for i in range(1, 20)]).data.ravel() for t in out]
    )
    assert pooled.mean() == pytest.approx(0, abs=1e-9) and pooled.std() == pytest.approx(1, rel=1e-9)
    # affine invariance: scaling and shifting the raw data leaves the output unchanged
    X = ts.to_array(eps=["hold"], modalities=["biotac0"])
    a = SignalStandardScaler(per="channel").fit_transform(X)
    b = SignalStandardScaler(per="channel").fit_transform(7 * X - 300)
    np.testing.assert_allclose(a, b, atol=1e-9)
    names = SignalStandardScaler(per="channel").fit(ts).get_feature_names_out()
    assert names[0] == "squeeze__biotac0__PDC"


def test_scalers_learn_from_training_trials_only(ts):
    cases = [
        (SignalStandardScaler(), "stats_", "hold/PDC"),
        (SignalMinMaxScaler(), "stats_", "hold/biotac0/PDC"),
        (ElectrodePCA(n_components=2), "mean_", "hold/biotac0"),
        (TrimCompress(n_timepoints=None), "lengths_", "squeeze"),
    ]
    for est, attr, key in cases:
        sub = clone(est).fit(ts[2:5])
        full = clone(est).fit(ts)
        assert not np.allclose(getattr(sub, attr)[key], getattr(full, attr)[key]), type(est).__name__


def test_minmax_scaler_golden_and_range():
    X = np.array([[[0.0, 5.0, 10.0]], [[2.0, 4.0, 6.0]]])
    sc = SignalMinMaxScaler(per="channel").fit(X)
    np.testing.assert_allclose(sc.transform(X)[0, 0], [-1.0, 0.0, 1.0])
    np.testing.assert_allclose(sc.transform(np.array([[[20.0]]]))[0, 0], [3.0])  # no clipping by default
    np.testing.assert_allclose(SignalMinMaxScaler(clip=True).fit(X).transform(np.array([[[20.0]]]))[0, 0], [1.0])
    with pytest.raises(ValueError, match="feature_range"):
        SignalMinMaxScaler(feature_range=(1, -1)).fit(X)


# -- electrode PCA --------------------------------------------------------------------------------
def test_electrode_pca_replaces_electrodes(ts):
    pca = ElectrodePCA(n_components=4).fit(ts)
    out = pca.transform(ts)
    sig = out[0].signal("hold", "biotac0")
    assert sig.ch_names == ("PDC", "TDC", "TAC", "PC1", "PC2", "PC3", "PC4")
    ratio = pca.explained_variance_ratio_["hold/biotac0"]
    assert ratio[:2].sum() > 0.95  # two latent sources generate the electrodes
    comps = pca.components_["hold/biotac0"]
    assert (comps[np.arange(4), np.abs(comps).argmax(axis=1)] > 0).all()  # sign convention
    shared = ElectrodePCA(per_ep=False).fit(ts)
    assert list(shared.components_) == ["*/biotac0"]
    assert shared.transform(ts)[0].signal("squeeze", "biotac0").ch_names[-1] == "PC4"


def test_electrode_pca_on_arrays_golden():
    t = np.linspace(0, 1, 50)
    X = np.stack([np.outer([3.0, 4.0], np.sin(6 * t))])  # one source on two channels
    Z = ElectrodePCA(n_components=1).fit_transform(X)
    np.testing.assert_allclose(np.abs(Z[0, 0]), np.abs(5 * (np.sin(6 * t) - np.sin(6 * t).mean())), atol=1e-9)


# -- PAC -------------------------------------------------------------------------------------------
def test_unroll_pac_golden():
    packed = np.arange(44).reshape(2, 22).T  # 22 slots x 2 frames
    np.testing.assert_array_equal(unroll_pac(packed), np.arange(44))


@pytest.mark.parametrize("method", ["polyphase", "mean", "rms", "first"])
def test_pac_downsampler_to_frame_rate(ts, method):
    out = PACDownsampler(method=method).fit_transform(ts)
    pac = out[0].signal("hold", "biotac0_pac")
    assert pac.sfreq == 100.0 and pac.n_samples == ts[0].signal("hold", "biotac0").n_samples
    assert out[0].signal("hold", "biotac0") == ts[0].signal("hold", "biotac0")  # DC untouched


def test_pac_downsampler_golden_mean():
    X = np.arange(44, dtype=float)[None, None, :]
    np.testing.assert_allclose(PACDownsampler(method="mean").fit_transform(X)[0, 0], [10.5, 32.5])
    np.testing.assert_allclose(PACDownsampler(method="first").fit_transform(X)[0, 0], [0.0, 22.0])


def test_pac_stable_crop(ts):
    out = PACStableCrop(start=0.25, end=0.25).fit_transform(ts)
    n = ts[0].signal("hold", "biotac0_pac").n_samples
    assert out[0].signal("hold", "biotac0_pac").n_samples == n - 2 * int(0.25 * n)
    X = np.arange(10.0)[None, None]
    np.testing.assert_array_equal(PACStableCrop(start=0.2, end=0.3).fit_transform(X)[0, 0], np.arange(2.0, 7.0))
    with pytest.raises(ValueError, match="< 1"):
        PACStableCrop(start=0.6, end=0.5).fit(X)


# -- resampling, trimming ----------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["linear", "cubic", "spline", "nearest"])
def test_resample_kinds_keep_end_points_and_lines(kind):
    x = np.linspace(0, 9, 10)[None]
    y = resample_signal(x, 19, kind)
    assert y.shape == (1, 19) and y[0, 0] == pytest.approx(0) and y[0, -1] == pytest.approx(9)
    if kind != "nearest":
        np.testing.assert_allclose(y[0], np.linspace(0, 9, 19), atol=1e-9)  # exact on a line
    else:
        assert set(np.round(y[0], 9)) <= set(x[0])


def test_fixed_length_resampler_on_trials_and_arrays(ts):
    out = FixedLengthResampler(64, kind="cubic").fit_transform(ts)
    assert {out[i].signal(ep, "biotac0").n_samples for i in range(len(out)) for ep in EPS} == {64}
    assert FixedLengthResampler(5).fit_transform(np.zeros((2, 3, 9))).shape == (2, 3, 5)


def test_subsample_to_golden():
    np.testing.assert_array_equal(subsample_to(np.arange(10), 3), [0, 3, 6])
    with pytest.raises(ValueError, match="cannot sub-sample"):
        subsample_to(np.arange(2), 3)
    np.testing.assert_array_equal(subsample_to(np.arange(10), 3, offset=3), [3, 6, 9])
    with pytest.raises(ValueError, match="offset 4"):
        subsample_to(np.arange(10), 3, offset=4)
    with pytest.raises(ValueError, match="offset -1"):  # regression: used to wrap round to the last sample
        subsample_to(np.arange(10), 3, offset=-1)


def test_trim_compress_uses_training_minimum(ts):
    tc = TrimCompress(n_timepoints=None).fit(ts[2:])
    assert tc.lengths_["squeeze"] == 170  # the shortest squeeze among trials 2..7
    assert TrimCompress(n_timepoints=None).fit(ts).lengths_["squeeze"] == 150  # differs when fit on all
    out = tc.transform(ts)
    assert out[0].signal("squeeze", "biotac0").n_samples == 170 and tc.n_padded_ == 2
    short = TrimCompress(n_timepoints=32).fit_transform(ts)
    sig = short[3].signal("squeeze", "biotac0_pac")
    assert sig.n_samples == 32 and short[3].signal("hold", "biotac0").n_samples == 32


# -- augmentation -------------------------------------------------------------------------------------
def test_subsample_augment_golden_and_origin():
    X = np.arange(10.0)[None, None, :]
    X_aug, y_aug, _, origin = subsample_augment(X, [7], factor=5)
    assert X_aug.shape == (5, 1, 2)
    np.testing.assert_array_equal(X_aug[:, 0], [[0, 5], [1, 6], [2, 7], [3, 8], [4, 9]])
    np.testing.assert_array_equal(y_aug, [7] * 5)
    np.testing.assert_array_equal(origin, [0] * 5)


def test_augmenter_multiplies_training_but_never_test(ts):
    aug = SubsampleAugmenter(factor=5)
    X_aug, y_aug, g_aug = aug.fit_resample(ts, np.arange(len(ts)), groups=ts.groups)
    assert len(X_aug) == 5 * len(ts) and len(y_aug) == len(X_aug)
    assert list(g_aug[:5]) == [ts.groups[0]] * 5 and X_aug.trial_ids[1] == "t0#1"
    test = aug.transform(ts)  # what a Pipeline calls on test data: one copy per trial
    assert len(test) == len(ts)
    assert test[0].signal("hold", "biotac0").n_samples == ts[0].signal("hold", "biotac0").n_samples // 5
    pipe = make_pipeline(SubsampleAugmenter(factor=5), FixedLengthResampler(10))
    assert len(pipe.fit_transform(ts)) == len(ts)


def test_subsample_augment_trialset_copies_have_equal_length_like_arrays():
    # regression: offsets past n % factor used to give TrialSet copies one sample fewer than offset 0
    sig = Signal(np.arange(12.0)[None], 100.0, ("PDC",))
    one = TrialSet([Trial({"squeeze": {"biotac0": sig}}, trial_id="t0", object_id="o0")])
    X_aug, _, _, origin = subsample_augment(one, factor=5)
    lengths = [t.signal("squeeze", "biotac0").n_samples for t in X_aug]
    assert lengths == [2] * 5
    np.testing.assert_array_equal(X_aug[4].signal("squeeze", "biotac0").data, [[4.0, 9.0]])
    arrays, _, _, _ = subsample_augment(sig.data[None], factor=5)
    np.testing.assert_array_equal(np.stack([t.signal("squeeze", "biotac0").data for t in X_aug]), arrays)
    assert SubsampleAugmenter(factor=5).fit(one).transform(one)[0].signal("squeeze", "biotac0").n_samples == 2
    with pytest.raises(ValueError, match="trial 't0', EP 'squeeze'"):
        subsample_augment(one, factor=13)


# -- haptic images -------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def prepared(ts):
    # PAC stays at 2200 Hz: TrimCompress crops its stable part and sub-samples it to the EP length
    steps = make_pipeline(SignalStandardScaler(), ElectrodePCA(n_components=4), TrimCompress(n_timepoints=None))
    return steps.fit_transform(ts)


@pytest.mark.parametrize(
    "layout, shape",
    [
        ("32x32", (32, 32)),
        ("32x16", (32, 16)),
        ("32x8", (32, 8)),
        ("16x32", (16, 32)),
        ("8x32", (8, 32)),
        ("pac_4x32", (4, 32)),
        ("electrodes_16x32", (16, 32)),
        ("32x150", (32, 150)),
    ],
)
def test_haptic_image_layouts(prepared, layout, shape):
    img = HapticImage(layout=layout, resample="linear" if layout == "32x150" else "subsample").fit(prepared)
    X = img.transform(prepared)
    assert X.shape == (len(prepared), *shape)
    names = img.get_feature_names_out()
    assert len(names) == shape[0]
    rows = HAPTIC_IMAGE_LAYOUTS[layout][0]
    assert names[0] == f"squeeze__biotac0{'_pac' if rows[0] == 'PAC' else ''}__{rows[0]}"
    assert names[len(rows)].startswith("hold__")  # EP-major rows


def test_haptic_image_rows_are_the_signals(prepared):
    X = HapticImage(layout="32x32").fit_transform(prepared)
    pdc = prepared[1].signal("slow_slide", "biotac0").pick(["PDC"]).data[0]
    np.testing.assert_array_equal(X[1, 2 * 8 + 1], subsample_to(pdc, 32))
    with pytest.raises(KeyError, match="ElectrodePCA"):
        HapticImage().fit(_phac_like(2)).transform(_phac_like(2))


def test_haptic_image_pipeline_is_paper_001_processing_fitted_on_training_trials(ts):
    from hapticlearn.preprocessing import haptic_image_pipeline

    train, test = ts[2:], ts[:2]  # squeezes of 150 + 10 i samples: the test trials are the shortest
    pipeline = haptic_image_pipeline("32x32").fit(train)
    assert [name for name, _ in pipeline.steps] == ["normalise", "electrode_pca", "trim", "image"]  # 001's order
    assert pipeline.named_steps["trim"].lengths_["squeeze"] == 170  # the shortest *training* squeeze
    assert list(pipeline.named_steps["electrode_pca"].components_) == ["*/biotac0"]  # one basis for all EPs
    X = pipeline.transform(test)
    assert X.shape == (2, 32, 32) and np.isfinite(X).all()
    assert pipeline.named_steps["trim"].n_padded_ > 0  # shorter test squeezes are padded, never refitted
    normalised = pipeline[:1].transform(train)
    pdc = np.concatenate([t.signal("hold", "biotac0").pick(["PDC"]).data[0] for t in normalised])
    assert abs(pdc.mean()) < 1e-9 and abs(pdc.std() - 1) < 1e-9  # eq. 1 on the training trials
    learned = pipeline[:-1].transform(test)
    assert learned[0].signal("hold", "biotac0").ch_names[-4:] == ("PC1", "PC2", "PC3", "PC4")
    np.testing.assert_allclose(X, HapticImage(layout="32x32").fit_transform(learned))


# -- derived channels ---------------------------------------------------------------------------------------
def test_force_norm_golden_and_scaling():
    X = np.array([[[3.0, 0.0], [4.0, 0.0], [0.0, 2.0]]])
    out = ForceNorm(channels=(0, 1, 2)).fit_transform(X)
    np.testing.assert_allclose(out[0, 3], [5.0, 2.0])
    nico = ("finger_pos", "thumb_pos", "finger_current", "thumb_current", "force_x", "force_y", "force_z")
    trials = TrialSet(
        [
            Trial(
                {"grasp": {"nico_hand": Signal(np.random.default_rng(i).normal(size=(7, 52)), 1.0, nico)}},
                trial_id=f"g{i}",
                object_id="ball",
            )
            for i in range(3)
        ]
    )
    fn = ForceNorm().fit(trials)
    assert fn.get_feature_names_out()[-1] == "force_norm"
    scaled = SignalMinMaxScaler().fit_transform(fn.transform(trials))
    values = np.concatenate([t.signal("grasp", "nico_hand").data for t in scaled], axis=1)
    np.testing.assert_allclose(values.min(axis=1), -1)
    np.testing.assert_allclose(values.max(axis=1), 1)
    odd = Trial(
        {"grasp": {"nico_hand": Signal(np.zeros((2, 52)), 1.0, ("force_x", "force_y"))}},
        trial_id="odd",
        object_id="ball",
    )
    with pytest.raises(ValueError, match=r"trial 'odd', EP 'grasp', 'nico_hand' lacks channels \['force_z'\]"):
        fn.transform(TrialSet([*trials, odd]))


def test_finger_concatenation():
    ts2 = _phac_like(2, fingers=("biotac0", "biotac1"))
    out = FingerConcatenation().fit_transform(ts2)
    sig = out[0].signal("hold", "fingers")
    assert sig.n_channels == 44 and sig.ch_names[0] == "biotac0:PDC" and sig.ch_names[22] == "biotac1:PDC"
    assert "biotac0" not in out[0].signals["hold"] and "biotac0_pac" in out[0].signals["hold"]


def test_finger_concatenation_keeps_a_lone_finger():
    # regression: an EP with only one of the fingers used to lose that finger without any merged signal
    t = _phac_like(1, fingers=("biotac0", "biotac1"))[0]
    signals = {ep: dict(mods) for ep, mods in t.signals.items()}
    del signals["hold"]["biotac1"]
    one = TrialSet([Trial(signals, trial_id=t.trial_id, object_id=t.object_id)])
    out = FingerConcatenation().fit_transform(one)[0]
    assert "fingers" not in out.signals["hold"]
    np.testing.assert_array_equal(out.signal("hold", "biotac0").data, t.signal("hold", "biotac0").data)
    assert "fingers" in out.signals["squeeze"] and "biotac0" not in out.signals["squeeze"]


@pytest.mark.parametrize(
    "est",
    [
        BaselineZeroing(n_samples=3),
        SignalStandardScaler(per="channel"),
        SignalMinMaxScaler(feature_range=(0, 1)),
        ElectrodePCA(n_components=2, per_ep=False),
        PACDownsampler(method="mean"),
        PACStableCrop(start=0.1),
        FixedLengthResampler(20, kind="spline"),
        TrimCompress(n_timepoints=16),
        SubsampleAugmenter(factor=2),
        HapticImage(layout="8x32"),
        ForceNorm(),
        FingerConcatenation(),
    ],
)
def test_estimator_contract(est):
    # parameters are stored untouched, clone rebuilds an equal unfitted estimator
    twin = clone(est)
    assert twin.get_params() == est.get_params()
    assert not any(k.endswith("_") and not k.startswith("_") for k in vars(twin))


@pytest.mark.parametrize(
    "est",
    [BaselineZeroing(), PACDownsampler(), PACStableCrop(), FixedLengthResampler(30), SubsampleAugmenter(factor=3)],
)
def test_stateless_transformers_ignore_the_fit_data(ts, est):
    # nothing is learned: transforming test trials gives the same result whatever the fit saw
    a = clone(est).fit(ts[:2]).transform(ts[5:])
    b = clone(est).fit(ts).transform(ts[5:])
    for ta, tb in zip(a, b):
        assert ta == tb


@settings(max_examples=20, deadline=None)
@given(st.integers(2, 40), st.integers(2, 60), st.sampled_from(["linear", "cubic", "spline", "nearest"]))
def test_resampling_keeps_constants(n_in, n_out, kind):
    out = resample_signal(np.full((2, n_in), 3.25), n_out, kind)
    np.testing.assert_allclose(out, 3.25, atol=1e-9)
