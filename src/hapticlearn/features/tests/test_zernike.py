"""Zernike moments and the Zernike–PCA touch descriptor of paper 002."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage
from sklearn.base import clone
from sklearn.pipeline import make_pipeline

from hapticlearn import Signal, Trial, TrialSet
from hapticlearn.features import ZernikeMoments, zernike_pca
from hapticlearn.features._zernike import _cached_basis, _zernike_naive, zernike_orders


def _blobs(size=129, seed=0):
    """A smooth positive test image: two Gaussian blobs off the centre on a floor."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[:size, :size].astype(float)
    img = np.full((size, size), 0.1)
    for _ in range(2):
        cy, cx = rng.uniform(0.25 * size, 0.75 * size, 2)
        img += rng.uniform(0.5, 1.0) * np.exp(-((yy - cy) ** 2 + (xx - cx) ** 2) / rng.uniform(100, 300))
    return img


def test_orders_and_feature_names():
    assert zernike_orders(2) == [(0, 0), (1, 1), (2, 0), (2, 2)]
    z = ZernikeMoments(degree=15)
    names = z.get_feature_names_out()
    assert len(names) == 72 and names[0] == "zernike_n0_m0" and names[-1] == "zernike_n15_m15"
    assert z.fit_transform(np.ones((2, 33, 33))).shape == (2, 72)
    assert ZernikeMoments(degree=8).fit_transform([np.ones((21, 21))]).shape == (1, 25)  # mahotas' count


def test_constant_disc_golden_values():
    z = ZernikeMoments(degree=8, normalise="sum").transform(np.ones((1, 101, 101)))[0]
    orders = zernike_orders(8)
    assert z[0] * np.pi == pytest.approx(1.0, abs=1e-12)  # A_00 = 1/pi for any mass-normalised image
    for (n, m), value in zip(orders[1:], z[1:]):
        if m % 4:  # cancels exactly on a symmetric pixel grid
            assert value < 1e-12, (n, m)
        else:  # orthogonal to the constant: zero up to discretisation of the disc edge
            assert value < 0.01, (n, m)


def test_analytic_moment_of_rho2_cos2theta():
    # f = rho^2 cos(2 theta) = Re V_22: A_22 = (3/pi) * integral(rho^5 cos(2 theta) e^{-2i theta}) = 1/2
    size, radius = 201, 100.0
    yy, xx = np.mgrid[:size, :size]
    y, x = (yy - 100) / radius, (xx - 100) / radius
    f = (x**2 + y**2) * np.cos(2 * np.arctan2(y, x))
    z = ZernikeMoments(degree=4, radius=radius, normalise=None).transform([f])[0]
    values = dict(zip(zernike_orders(4), z))
    assert values[(2, 2)] == pytest.approx(0.5, abs=0.005)
    assert values[(0, 0)] < 1e-10 and values[(2, 0)] < 1e-10 and values[(4, 4)] < 1e-10


def test_matches_naive_loop_and_mahotas():
    mahotas = pytest.importorskip("mahotas")
    img = np.random.default_rng(0).random((23, 27)) + 0.1
    center, radius = (11.3, 12.8), 10.5
    ours = ZernikeMoments(degree=8, radius=radius, center=center, normalise="sum").transform([img])[0]
    np.testing.assert_allclose(ours, _zernike_naive(img, 8, radius, center), rtol=1e-9, atol=1e-12)
    ref = mahotas.features.zernike_moments(img, radius, degree=8, cm=center)
    np.testing.assert_allclose(ours, ref, rtol=1e-6, atol=1e-9)
    # mahotas' default centre is the centre of mass: center="mass"
    mass = ZernikeMoments(degree=6, radius=9, center="mass", normalise="sum").transform([img])[0]
    np.testing.assert_allclose(mass, mahotas.features.zernike_moments(img, 9, degree=6), rtol=1e-6, atol=1e-9)


def test_rotation_invariance():
    img = _blobs()
    z = ZernikeMoments(degree=10)
    ref = z.transform([img])[0]
    # quarter turns map the pixel grid onto itself: exact
    np.testing.assert_allclose(z.transform([np.rot90(img), np.rot90(img, 2)]), [ref, ref], rtol=1e-9, atol=1e-12)
    # any angle (cubic interpolation): within 1 % of the largest moment
    for angle in (17, 45, 130):
        rotated = ndimage.rotate(img, angle, reshape=False, order=3, mode="nearest")
        assert np.abs(z.transform([rotated])[0] - ref).max() < 0.01 * ref.max()
    # and the moments do see the image: a translation changes them
    assert np.abs(z.transform([np.roll(img, 20, axis=1)])[0] - ref).max() > 0.05 * ref.max()


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**16), size=st.integers(9, 40), quarter_turns=st.integers(1, 3), mirror=st.booleans())
def test_magnitudes_invariant_under_grid_symmetries(seed, size, quarter_turns, mirror):
    """Quarter turns and mirror images map the pixel grid onto itself: |A_nm| must not change at all."""
    img = np.random.default_rng(seed).random((size, size)) + 0.01
    moved = np.rot90(img, quarter_turns)
    moved = moved[:, ::-1] if mirror else moved
    for normalise in ("standardise", "sum"):
        z = ZernikeMoments(degree=7, normalise=normalise)
        np.testing.assert_allclose(z.transform([moved]), z.transform([img]), rtol=1e-9, atol=1e-12)


def test_intensity_invariance_of_the_normalisations():
    img = _blobs(65)
    for normalise in ("sum", "standardise"):
        z = ZernikeMoments(degree=6, normalise=normalise)
        np.testing.assert_allclose(z.transform([3.0 * img]), z.transform([img]), rtol=1e-9, atol=1e-12)
    z = ZernikeMoments(degree=6, normalise="standardise")
    np.testing.assert_allclose(z.transform([0.5 * img + 0.2]), z.transform([img]), rtol=1e-9, atol=1e-12)
    raw = ZernikeMoments(degree=6, normalise=None)
    np.testing.assert_allclose(raw.transform([3.0 * img]), 3.0 * raw.transform([img]), rtol=1e-9)


def test_resolution_independence_with_area_element():
    small, large = _blobs(65, seed=3), ndimage.zoom(_blobs(65, seed=3), 2, order=3)
    z = ZernikeMoments(degree=6, normalise="standardise")
    a, b = z.transform([small])[0], z.transform([large])[0]
    assert np.abs(a - b).max() < 0.05 * a.max()


def test_colour_uint8_and_float_inputs_agree():
    grey = (_blobs(41) / 1.7 * 255).astype(np.uint8)
    rgb = np.repeat(grey[..., None], 3, axis=2)
    z = ZernikeMoments(degree=5)
    np.testing.assert_allclose(z.transform([rgb]), z.transform([grey.astype(float) / 255]), rtol=1e-5, atol=1e-12)


def test_basis_is_cached_per_geometry():
    _cached_basis.cache_clear()
    z = ZernikeMoments(degree=4)
    z.transform(np.ones((3, 31, 31)))
    z.transform(np.ones((2, 31, 31)))
    info = _cached_basis.cache_info()
    assert info.misses == 1 and info.hits == 1
    z.transform([np.ones((31, 31)), np.ones((21, 25))])  # two shapes: one new basis
    assert _cached_basis.cache_info().misses == 2


def test_bad_geometry_and_degenerate_images():
    with pytest.raises(ValueError, match="does not fit"):
        ZernikeMoments(radius=40).transform(np.ones((1, 30, 30)))
    with pytest.raises(ValueError, match="sums to 0"):
        ZernikeMoments(normalise="sum").transform(np.zeros((1, 9, 9)))
    z = ZernikeMoments(degree=3).transform(np.full((1, 9, 9), 4.0))  # constant disc standardises to zeros
    assert np.all(z == 0)


def test_trialset_input():
    sig = Signal(np.zeros((1, 4)), 10.0, ["x"])
    imgs = [_blobs(33, seed=i) for i in range(3)]
    ts = TrialSet(
        [
            Trial({"tap": {"s": sig}}, trial_id=f"t{i}", object_id="o", images={"tactile": im})
            for i, im in enumerate(imgs)
        ]
    )
    z = ZernikeMoments(degree=4, image="tactile")
    np.testing.assert_allclose(z.fit_transform(ts), ZernikeMoments(degree=4).transform(imgs))


def test_zernike_pca_is_fit_on_training_images_only():
    rng = np.random.default_rng(0)
    images = np.stack([_blobs(33, seed=s) for s in range(40)]) + 0.05 * rng.random((40, 33, 33))
    pipe = zernike_pca(5, degree=8)
    out = pipe.fit_transform(images)
    assert out.shape == (40, 5)
    assert list(pipe.get_feature_names_out()) == [f"pca{i}" for i in range(5)]
    subset = clone(pipe).fit(images[:20])
    assert not np.allclose(subset.named_steps["pca"].mean_, pipe.named_steps["pca"].mean_)
    assert not np.allclose(subset.transform(images[20:]), pipe.transform(images[20:]))
    # the test projection is the training PCA applied to the test moments
    expected = subset.named_steps["pca"].transform(ZernikeMoments(degree=8).transform(images[20:]))
    np.testing.assert_allclose(subset.transform(images[20:]), expected)


@pytest.mark.realdata
def test_vt60_touches_zernike_pca_recognises_classes(shared_datasets):
    """Corradi's touch descriptor on real BathTip images: far above chance (10 %), near the paper's 0.43."""
    from sklearn.neighbors import KNeighborsClassifier

    from hapticlearn.datasets import load_vt60
    from hapticlearn.preprocessing import ImageResize

    ts = load_vt60(data_home=shared_datasets)
    assert len(ts) == 660
    # quarter resolution; the source's disc (centre (214, 214), radius 205 px) scales with it
    small = ImageResize(size=(120, 160), image="tactile").fit_transform(ts)
    assert small.shape == (660, 120, 160)
    # rotation about the disc centre leaves real touches' moments unchanged
    crop = small[0, 2:105, 2:105]
    np.testing.assert_allclose(
        ZernikeMoments(degree=15).transform([np.rot90(crop)]),
        ZernikeMoments(degree=15).transform([crop]),
        rtol=1e-8,
        atol=1e-12,
    )
    y, _ = ts.labels("category")
    touch = ts.metadata["touch"].to_numpy()
    train = touch < 80  # 8 touches of every object for training, the last 3 (89, 100, 111) for testing
    assert (~train).sum() == 180
    pipe = zernike_pca(20, degree=15, center=(53.5, 53.5), radius=51.0)
    model = make_pipeline(pipe, KNeighborsClassifier(n_neighbors=1)).fit(small[train], y[train])
    accuracy = (model.predict(small[~train]) == y[~train]).mean()
    assert accuracy > 0.3, accuracy


@pytest.mark.parametrize(
    "name, bad",
    [
        ("ZernikeMoments", {"degree": -1}),
        ("ColourHistogram", {"colour_space": "lab"}),
        ("BagOfVisualWords", {"descriptor": "surf"}),
    ],
)
def test_vision_feature_estimator_contract(name, bad):
    """Every vision feature extractor clones and refuses a bad parameter with sklearn's worded error."""
    from sklearn.utils._param_validation import InvalidParameterError

    import hapticlearn.features as features

    estimator = getattr(features, name)()
    assert clone(estimator).get_params() == estimator.get_params()
    with pytest.raises(InvalidParameterError, match=next(iter(bad))):
        clone(estimator).set_params(**bad).fit(np.ones((2, 16, 16), np.uint8))
