"""Architectures of papers 000, 001, 003: shapes, hand-counted parameters, overfitting, determinism, round trips."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("skorch")

from hapticlearn.models.torch import (  # noqa: E402
    EfficientNetLite0,
    HapticImageCNN,
    HapticImageCNNClassifier,
    MultitaskClassifier,
    MultitaskNet,
    NicoCNN,
    NicoCNNClassifier,
    NicoLSTM,
    NicoLSTMClassifier,
    NicoMLP,
    NicoMLPClassifier,
    OnnxModel,
    SmallVisualCNN,
    TactileCNN,
    TactileCNNClassifier,
    VisualClassifier,
    count_parameters,
    export_onnx,
    load_efficientnet_lite0,
    load_model,
    save_model,
)


@pytest.fixture(autouse=True)
def _one_thread():
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)


def _linear(n_in, n_out):
    return n_in * n_out + n_out


def _conv(n_in, n_out, k, groups=1):
    return n_out * (n_in // groups) * k + n_out


# ----------------------------------------------------------------------------- shapes and hand counts
def test_tactile_cnn_phac_and_vhac_shapes_and_parameters():
    net = TactileCNN((32, 150), (5,))
    # three convs (32->64 k8, 64->64 k8, 64->32 k4), stride 2: 150 -> 72 -> 33 -> 15, d_t = 32 * 15
    assert net.feature_dim == 480
    expected = _conv(32, 64, 8) + _conv(64, 64, 8) + _conv(64, 32, 4) + _linear(480, 5)
    assert count_parameters(net) == expected == 59909
    assert net(torch.zeros(3, 32, 150)).shape == (3, 5)
    vhac = TactileCNN((4, 300), ())
    assert vhac.feature_dim == 32 * 34  # 300 -> 147 -> 70 -> 34
    assert vhac(torch.zeros(2, 4, 300)).shape == (2, 1088)


def test_haptic_image_cnn_heads_and_parameters():
    net = HapticImageCNN((32, 32), (6, 6, 4, 3, 6))
    # grouped conv 32 -> 128 (k5, groups 32), pool, grouped conv 128 -> 256 (k3, groups 32), pool: 32->28->14->12->6
    expected = (
        _conv(32, 128, 5, groups=32)
        + _conv(128, 256, 3, groups=32)
        + _linear(256 * 6, 64)
        + sum(_linear(64, n) for n in (6, 6, 4, 3))
        + _linear(6 + 6 + 4 + 3, 6)  # Fc_object on Haptic_all
    )
    assert count_parameters(net) == expected == 103819
    assert net(torch.zeros(2, 32, 32)).shape == (2, 25)
    assert net.features[0].groups == 32 and net.features[2].groups == 32
    single = HapticImageCNN((4, 32), (6,))
    assert not single.category_from_heads and single(torch.zeros(2, 4, 32)).shape == (2, 6)


def test_haptic_image_category_reads_only_the_feature_heads():
    net = HapticImageCNN((8, 32), (3, 2, 4)).eval()
    x = torch.randn(4, 8, 32)
    out = net(x)
    feature_logits = torch.cat([head(net.features(x)) for head in net.heads], dim=1)
    torch.testing.assert_close(out[:, 5:], net.category(feature_logits))


def test_nico_parameter_counts_match_the_paper_architectures():
    cnn = NicoCNN((8, 52), (16,))
    # 160 filters of 7 x 4 over 52 x 8 -> 46 x 5 x 160 = 36800, dense 192, 16-way output
    assert count_parameters(cnn) == (160 * 7 * 4 + 160) + _linear(36800, 192) + _linear(192, 16) == 7073520
    lstm = NicoLSTM((8, 52), (16,))
    assert count_parameters(lstm) == 4 * 52 * (8 + 52) + 2 * 4 * 52 + _linear(52, 16) == 13744
    mlp = NicoMLP((8, 52), (16,))
    assert count_parameters(mlp) == _linear(8, 644) + _linear(644, 358) + _linear(358, 16) == 242450
    for net in (cnn, lstm, mlp):
        assert net(torch.zeros(3, 8, 52)).shape == (3, 16)


def test_nico_channel_groups_select_their_channels():
    pos = NicoCNN((8, 52), (16,), channels="position")
    # kernel width clipped to the 2 channels: 46 x 1 x 160
    assert count_parameters(pos) == (160 * 7 * 2 + 160) + _linear(46 * 160, 192) + _linear(192, 16)
    tactile = NicoMLP((8, 52), (16,), channels="tactile").eval()
    x = torch.randn(2, 8, 52)
    y = x.clone()
    y[:, :4] = 0  # position and current do not reach the tactile model
    torch.testing.assert_close(tactile(x), tactile(y))
    with pytest.raises(ValueError, match="channel group"):
        NicoCNN((8, 52), (16,), channels="smell")


def test_visual_branches():
    small = SmallVisualCNN()
    assert count_parameters(small) == _conv(3, 16, 9) + _conv(16, 32, 9) + _conv(32, 64, 9) == 23584
    assert small(torch.zeros(2, 3, 32, 32)).shape == (2, 64)
    eff = load_efficientnet_lite0(pretrained=True)  # loads the wheel's ImageNet weights strictly, offline
    assert isinstance(eff, EfficientNetLite0) and eff.feature_dim == 1280
    assert count_parameters(eff) == 4652008 - _linear(1280, 1000)  # EfficientNet-Lite0 minus its top
    assert eff.eval()(torch.zeros(1, 3, 64, 64)).shape == (1, 1280)


def test_multitask_parameter_counts_by_hand():
    kw = {"tactile_channels": (4, 4, 4), "tactile_kernels": (3, 3, 3), "tactile_strides": (1, 1, 1), "n_hidden": 8}
    extractor = _conv(2, 4, 3) + 2 * _conv(4, 4, 3)  # 10 -> 8 -> 6 -> 4, d_f = 16
    fc = _linear(16, 8) + 2 * 8  # + batch norm
    outs = _linear(8, 3) + _linear(8, 2)
    counts = {
        m: count_parameters(MultitaskNet((2, 10), (3, 2), method=m, **kw))
        for m in ("mmm", "hard", "soft", "cross_stitch", "separate")
    }
    assert counts["mmm"] == extractor + fc + _linear(8, 5) == 329
    assert counts["hard"] == extractor + fc + outs == 329
    assert counts["soft"] == extractor + 2 * fc + outs
    assert counts["cross_stitch"] == counts["soft"] + 2 * 2  # the 2 x 2 cross-stitch matrix
    assert counts["separate"] == 2 * extractor + 2 * fc + outs
    for m in counts:
        net = MultitaskNet({"tactile": (2, 10), "image": (3, 16, 16)}, (3, 2), method=m, **kw).eval()
        assert net(torch.zeros(2, 2, 10), torch.zeros(2, 3, 16, 16)).shape == (2, 5)


TINY_TACTILE = {"tactile_channels": (2, 2, 2), "tactile_kernels": (3, 3, 3), "tactile_strides": (1, 1, 1)}


def test_soft_sharing_penalty_is_l2_between_towers():
    net = MultitaskNet(
        (2, 10),
        (3, 2),
        method="soft",
        soft_penalty=0.5,
        **TINY_TACTILE,
    )
    w0, w1 = net.towers[0][0].weight, net.towers[1][0].weight
    torch.testing.assert_close(net.penalty(), 0.5 * (w0 - w1).pow(2).sum())
    hard = MultitaskNet(
        (2, 10),
        (3, 2),
        method="hard",
        **TINY_TACTILE,
    )
    assert float(hard.penalty()) == 0.0


# ----------------------------------------------------------------------------- estimators on tiny data
def _tiny_series(n=8, shape=(4, 20), seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, *shape)).astype(np.float32)
    y = np.array([0, 1] * (n // 2))
    X[y == 1] += 0.5
    return X, y


SMALL = {
    "tactile": (TactileCNNClassifier, {"channels": (8, 8, 8), "kernels": (3, 3, 3), "strides": (1, 1, 1)}, (4, 20)),
    "haptic_image": (HapticImageCNNClassifier, {"filters": (2, 2), "n_hidden": 16, "dropout": 0.0}, (4, 20)),
    "nico_cnn": (NicoCNNClassifier, {"n_filters": 8, "n_dense": 16, "kernel_size": (3, 2)}, (8, 12)),
    "nico_lstm": (NicoLSTMClassifier, {"n_units": 8, "dropout": 0.0}, (8, 12)),
    "nico_mlp": (NicoMLPClassifier, {"n_units": (16, 16), "dropout": (0.0, 0.0)}, (8, 12)),
    "visual": (VisualClassifier, {"dropout": 0.0}, (3, 8, 8)),
}


def _make(name, **extra):
    cls, params, shape = SMALL[name]
    common = {"validation_fraction": 0, "random_state": 0, "batch_size": 8, "optimizer": "adam", "lr": 1e-2}
    return cls(**{**common, **params, **extra}), shape


@pytest.mark.parametrize("name", list(SMALL))
def test_overfits_a_tiny_batch(name):
    est, shape = _make(name, max_epochs=60)
    X, y = _tiny_series(8, shape)
    rng = np.random.default_rng(1)
    y = rng.permutation(y)  # labels unrelated to the input: only memorising drives the loss down
    est.fit(X, y)
    assert est.history_[-1]["train_loss"] < 0.05
    assert (est.predict(X) == y).all()


@pytest.mark.parametrize("name", list(SMALL))
def test_same_seed_same_weights_and_round_trips(name, tmp_path):
    X, y = _tiny_series(8, _make(name)[1])
    a = _make(name, max_epochs=2)[0].fit(X, y)
    b = _make(name, max_epochs=2)[0].fit(X, y)
    for (ka, va), (kb, vb) in zip(a.module_.state_dict().items(), b.module_.state_dict().items()):
        assert ka == kb and torch.equal(va, vb), ka
    c = _make(name, max_epochs=2, random_state=1)[0].fit(X, y)
    assert any(
        not torch.equal(va, vc) for va, vc in zip(a.module_.state_dict().values(), c.module_.state_dict().values())
    )
    # save / load without pickle
    save_model(a, tmp_path / "model")
    loaded = load_model(tmp_path / "model")
    np.testing.assert_array_equal(loaded.decision_function(X), a.decision_function(X))
    np.testing.assert_array_equal(loaded.predict(X), a.predict(X))
    assert loaded.get_params(deep=False) == a.get_params(deep=False)
    with pytest.raises(FileExistsError):
        save_model(a, tmp_path / "model")
    # ONNX within 1e-5, decoded the same way
    onnx_model = OnnxModel(export_onnx(a, tmp_path / "model.onnx"))
    np.testing.assert_allclose(onnx_model.decision_function(X), a.decision_function(X), atol=1e-5, rtol=0)
    np.testing.assert_array_equal(onnx_model.predict(X), a.predict(X))


def _multitask_data(n=12, seed=0):
    rng = np.random.default_rng(seed)
    cat = np.arange(n) % 3
    Y = np.hstack([(rng.random((n, 4)) < 0.5).astype(int), np.eye(3, dtype=int)[cat]])
    X = {
        "tactile": rng.normal(size=(n, 2, 16)).astype(np.float32),
        "image": rng.normal(size=(n, 3, 8, 8)).astype(np.float32),
    }
    return X, Y, [("colour", 4), ("category", 3, "multiclass")]


@pytest.mark.parametrize("method", ["mmm", "hard", "soft", "cross_stitch", "separate"])
def test_multitask_methods_overfit_round_trip_and_export(method, tmp_path):
    X, Y, tasks = _multitask_data()
    kw = {
        "method": method,
        "tasks": tasks,
        "n_hidden": 16,
        "dropout": 0.0,
        "tactile_channels": (4, 4, 4),
        "tactile_kernels": (3, 3, 3),
        "tactile_strides": (1, 1, 1),
        "validation_fraction": 0,
        "lr": 3e-2,
        "batch_size": 12,
        "random_state": 0,
    }
    est = MultitaskClassifier(max_epochs=60, **kw).fit(X, Y)
    assert est.history_[-1]["train_loss"] < 0.05
    assert est.score(X, Y) == 1.0  # exact match of every label
    pred = est.predict(X)
    assert pred.shape == Y.shape and (pred[:, 4:].sum(axis=1) == 1).all() | (method == "mmm")
    two = [MultitaskClassifier(max_epochs=2, **kw).fit(X, Y) for _ in range(2)]
    for va, vb in zip(two[0].module_.state_dict().values(), two[1].module_.state_dict().values()):
        assert torch.equal(va, vb)
    save_model(two[0], tmp_path / "m")
    np.testing.assert_array_equal(load_model(tmp_path / "m").decision_function(X), two[0].decision_function(X))
    onnx_model = OnnxModel(export_onnx(two[0], tmp_path / "m.onnx"))
    np.testing.assert_allclose(onnx_model.decision_function(X), two[0].decision_function(X), atol=1e-5, rtol=0)


def test_efficientnet_classifier_exports_within_tolerance(tmp_path):
    rng = np.random.default_rng(0)
    X = rng.normal(size=(4, 3, 32, 32)).astype(np.float32)
    est = VisualClassifier(backbone="efficientnet_lite0", max_epochs=1, validation_fraction=0, random_state=0)
    est.fit(X, [0, 1, 0, 1])
    onnx_model = OnnxModel(export_onnx(est, tmp_path / "eff.onnx"))
    np.testing.assert_allclose(onnx_model.decision_function(X), est.decision_function(X), atol=1e-5, rtol=0)


def test_visual_classifier_takes_the_image_augmentation(tmp_path):
    from hapticlearn.preprocessing import ImageAugmentation

    rng = np.random.default_rng(0)
    X = rng.random((8, 3, 20, 20)).astype(np.float32)
    y = np.arange(8) % 2
    kw = {
        "augmentation": ImageAugmentation(resize=18, crop=16, random_state=0),
        "max_epochs": 2,
        "lr": 1e-3,
        "validation_fraction": 0.25,
        "random_state": 0,
    }
    a, b = VisualClassifier(**kw).fit(X, y), VisualClassifier(**kw).fit(X, y)
    assert a.raw_input_shape_ == (3, 20, 20) and a.input_shape_ == (3, 16, 16)  # the module sees the crop
    for va, vb in zip(a.module_.state_dict().values(), b.module_.state_dict().values()):
        assert torch.equal(va, vb)  # the random draws are seeded
    save_model(a, tmp_path / "aug")
    loaded = load_model(tmp_path / "aug")
    assert loaded.augmentation.get_params() == a.augmentation.get_params()
    np.testing.assert_array_equal(loaded.decision_function(X), a.decision_function(X))
    onnx_model = OnnxModel(export_onnx(a, tmp_path / "aug.onnx"))  # the graph takes the centre-cropped view
    np.testing.assert_allclose(onnx_model.decision_function(X), a.decision_function(X), atol=1e-5, rtol=0)
