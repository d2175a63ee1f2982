"""The one engine: skorch subclass, presets, groups to the validation split, pickling, clone and set_params."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("skorch")

import joblib  # noqa: E402
import sklearn  # noqa: E402
from sklearn.base import clone  # noqa: E402
from sklearn.model_selection import GroupKFold, cross_validate  # noqa: E402

from hapticlearn import MultimodalArrays  # noqa: E402
from hapticlearn.fusion import DeepFusionClassifier  # noqa: E402
from hapticlearn.model_selection import check_object_disjoint  # noqa: E402
from hapticlearn.models.torch import (  # noqa: E402
    HapticImageCNNClassifier,
    MultitaskClassifier,
    NicoCNNClassifier,
    NicoLSTMClassifier,
    NicoMLPClassifier,
    TactileCNN,
    TactileCNNClassifier,
    TorchClassifier,
    VisualClassifier,
)

TINY_TACTILE = {"channels": (4, 4, 4), "kernels": (3, 3, 3), "strides": (1, 1, 1)}
COMMON = {"max_epochs": 1, "batch_size": 8, "lr": 1e-2, "random_state": 0}


@pytest.fixture(autouse=True)
def _one_thread():
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)


def _series(shape, n_objects=6, per_object=2, seed=0):
    rng = np.random.default_rng(seed)
    groups = np.repeat(np.arange(n_objects), per_object)
    y = groups % 2
    return rng.normal(size=(len(y), *shape)).astype(np.float32), y, groups


def _multitask_data():
    rng = np.random.default_rng(0)
    groups = np.repeat(np.arange(6), 2)
    Y = np.hstack([(rng.random((12, 3)) < 0.5).astype(int), np.eye(2, dtype=int)[groups % 2]])
    X = MultimodalArrays(
        {"tactile": rng.normal(size=(12, 2, 10)).astype(np.float32), "image": rng.random((12, 3, 8, 8), np.float32)}
    )
    return X, Y, groups


def _fusion_data():
    rng = np.random.default_rng(0)
    groups = np.repeat(np.arange(6), 2)
    y = groups % 3
    X = MultimodalArrays(
        {"vision": rng.normal(y[:, None], 1.0, (12, 4)), "touch": rng.normal(y[:, None], 1.0, (12, 2))}
    )
    X["vision"][:2] = np.nan  # two cases without a photo
    return X, y, groups


# every public torch estimator: (estimator, data, a module parameter and a new value for set_params)
ESTIMATORS = {
    "TorchClassifier": (
        lambda: TorchClassifier(module=TactileCNN, **{f"module__{k}": v for k, v in TINY_TACTILE.items()}, **COMMON),
        lambda: _series((3, 12)),
        ("module__dropout", 0.5),
    ),
    "TactileCNNClassifier": (
        lambda: TactileCNNClassifier(**TINY_TACTILE, **COMMON),
        lambda: _series((3, 12)),
        ("module__channels", (2, 2, 2)),
    ),
    "HapticImageCNNClassifier": (
        lambda: HapticImageCNNClassifier(filters=(2, 2), n_hidden=8, **COMMON),
        lambda: _series((4, 20)),
        ("module__n_hidden", 4),
    ),
    "NicoCNNClassifier": (
        lambda: NicoCNNClassifier(n_filters=4, n_dense=8, kernel_size=(3, 2), **COMMON),
        lambda: _series((8, 12)),
        ("module__channels", "tactile"),
    ),
    "NicoLSTMClassifier": (
        lambda: NicoLSTMClassifier(n_units=4, **COMMON),
        lambda: _series((8, 12)),
        ("module__n_units", 6),
    ),
    "NicoMLPClassifier": (
        lambda: NicoMLPClassifier(n_units=(8, 8), **COMMON),
        lambda: _series((8, 12)),
        ("module__dropout", (0.1, 0.1)),
    ),
    "VisualClassifier": (
        lambda: VisualClassifier(**COMMON),
        lambda: _series((3, 8, 8)),
        ("module__dropout", 0.0),
    ),
    "MultitaskClassifier": (
        lambda: MultitaskClassifier(
            method="cross_stitch",
            tasks=[("colour", 3), ("category", 2, "multiclass")],
            n_hidden=8,
            tactile_channels=(2, 2, 2),
            tactile_kernels=(3, 3, 3),
            tactile_strides=(1, 1, 1),
            **COMMON,
        ),
        _multitask_data,
        ("module__n_hidden", 4),
    ),
    "DeepFusionClassifier": (
        lambda: DeepFusionClassifier(kind="lowrank", hidden=8, validation_fraction=0.34, **COMMON),
        _fusion_data,
        ("module__rank", 2),
    ),
}


@pytest.mark.parametrize("name", list(ESTIMATORS))
def test_fitted_estimator_survives_pickle_and_joblib(name, tmp_path):
    make, data, _ = ESTIMATORS[name]
    X, y, groups = data()
    est = make().fit(X, y, groups=groups)
    assert est.n_epochs_ == 1 and est.validation_split_ is not None
    expected = est.predict_proba(X)
    for copy in (pickle.loads(pickle.dumps(est)), joblib.load(joblib.dump(est, tmp_path / f"{name}.joblib")[0])):
        assert type(copy) is type(est) and copy is not est
        np.testing.assert_array_equal(copy.predict_proba(X), expected)
        np.testing.assert_array_equal(copy.predict(X), est.predict(X))


@pytest.mark.parametrize("name", list(ESTIMATORS))
def test_clone_get_params_and_set_params_of_module_parameters(name):
    make, data, (param, value) = ESTIMATORS[name]
    est = make()
    params = est.get_params(deep=False)
    assert params["module"] is type(est.module) or isinstance(params["module"], type)
    twin = clone(est)
    assert twin is not est and twin.get_params(deep=False).keys() == params.keys()
    assert all(twin.get_params(deep=False)[k] == v for k, v in params.items() if not k.startswith("_"))
    twin.set_params(**{param: value})
    assert twin.get_params(deep=False)[param] == value and est.get_params(deep=False).get(param) != value
    X, y, groups = data()
    twin.fit(X, y, groups=groups)  # the network is built with the new value
    assert twin.n_parameters_ != clone(est).fit(X, y, groups=groups).n_parameters_ or param.endswith("dropout")


def test_preset_is_torch_classifier_with_fixed_module_and_defaults():
    X, y, groups = _series((3, 12))
    preset = TactileCNNClassifier(**TINY_TACTILE, **COMMON)
    generic = TorchClassifier(
        module=TactileCNN, **{f"module__{k}": v for k, v in TINY_TACTILE.items()}, **{**COMMON, "batch_size": 8}
    )
    assert preset.get_params(deep=False)["module"] is TactileCNN and preset.lr == 1e-2
    assert TactileCNNClassifier().lr == 2e-5 and TactileCNNClassifier().batch_size == 4  # paper 000's defaults
    assert NicoCNNClassifier().optimizer == "adadelta" and NicoCNNClassifier().batch_size == 36
    a, b = preset.fit(X, y, groups=groups), generic.fit(X, y, groups=groups)
    for (ka, va), (kb, vb) in zip(a.module_.state_dict().items(), b.module_.state_dict().items()):
        assert ka == kb and torch.equal(va, vb), ka  # one engine: the same seeded training
    assert TactileCNNClassifier(channels=(2, 2, 2)).module__channels == (2, 2, 2)
    with pytest.raises(ValueError, match="name the same parameter"):
        TactileCNNClassifier(channels=(2, 2, 2), module__channels=(3, 3, 3))


def test_skorch_forwards_groups_to_the_module_so_the_engine_consumes_them():
    """Why fit takes groups itself: skorch 1.4 passes fit keywords on to ``module.forward`` (both routing modes)."""
    from sklearn.model_selection import GroupShuffleSplit
    from skorch import NeuralNet
    from skorch.dataset import ValidSplit

    X, y, groups = _series((3, 12))
    for routing in (False, True):
        with sklearn.config_context(enable_metadata_routing=routing):
            net = NeuralNet(
                TactileCNN,
                torch.nn.CrossEntropyLoss,
                module__input_shape=(3, 12),
                module__n_outputs=(2,),
                **{f"module__{k}": v for k, v in TINY_TACTILE.items()},
                max_epochs=1,
                train_split=ValidSplit(GroupShuffleSplit(1, test_size=0.3, random_state=0)),
            )
            if routing:
                net.set_fit_request(groups=True)
            with pytest.raises(TypeError, match="unexpected keyword argument 'groups'"):
                net.fit(X, y, groups=groups)


def test_groups_reach_the_validation_split_through_metadata_routing():
    X, y, groups = _series((3, 12), n_objects=9)
    est = TactileCNNClassifier(**TINY_TACTILE, **COMMON, validation_fraction=0.3)
    with sklearn.config_context(enable_metadata_routing=True):
        result = cross_validate(est, X, y, cv=GroupKFold(3), params={"groups": groups}, return_estimator=True)
    for (train, _), fitted in zip(GroupKFold(3).split(X, y, groups), result["estimator"]):
        fit_train, fit_valid = fitted.validation_split_
        check_object_disjoint(groups[train][fit_train], groups[train][fit_valid])
        assert len(np.unique(groups[train][fit_valid])) == 2  # 0.3 of the 6 training objects, rounded up


def test_multimodal_estimators_are_sliced_by_cross_validate():
    for name in ("MultitaskClassifier", "DeepFusionClassifier"):
        make, data, _ = ESTIMATORS[name]
        X, y, groups = data()
        with sklearn.config_context(enable_metadata_routing=True):
            result = cross_validate(make(), X, y, cv=GroupKFold(2), params={"groups": groups})
        assert result["test_score"].shape == (2,) and np.isfinite(result["test_score"]).all()


def test_engine_refuses_what_it_does_not_do():
    X, y, _ = _series((3, 12))
    with pytest.raises(ValueError, match="train_split"):
        TactileCNNClassifier(train_split=0.2)
    with pytest.raises(TypeError, match="torch.nn.Module class"):
        TorchClassifier(module=TactileCNN((3, 12), (2,), **TINY_TACTILE), max_epochs=1).fit(X, y)
    est = TactileCNNClassifier(**TINY_TACTILE, **COMMON).fit(X, y)
    with pytest.raises(NotImplementedError, match="partial_fit"):
        est.partial_fit(X, y)
    with pytest.raises(ValueError, match="lr_policy"):
        TactileCNNClassifier(**TINY_TACTILE, **COMMON, lr_policy="step").fit(X, y)


def test_a_model_saved_before_the_one_engine_still_loads(tmp_path):
    """Format 1 named only the preset, with the network's parameters under their short names."""
    import json

    from hapticlearn.models.torch import load_model, save_model

    X, y, _ = _series((8, 12))
    est = NicoMLPClassifier(n_units=(8, 8), channels="tactile", max_epochs=1, validation_fraction=0, random_state=0)
    save_model(est.fit(X, y), tmp_path / "m")
    config = json.loads((tmp_path / "m" / "config.json").read_text())
    assert config["module"] == "NicoMLP" and config["format_version"] == 2
    del config["module"]
    config["format_version"] = 1
    config["params"] = {k.removeprefix("module__"): v for k, v in config["params"].items()} | {"device": "auto"}
    (tmp_path / "m" / "config.json").write_text(json.dumps(config))
    loaded = load_model(tmp_path / "m")
    assert type(loaded) is NicoMLPClassifier and loaded.module__channels == "tactile"
    np.testing.assert_array_equal(loaded.decision_function(X), est.decision_function(X))
