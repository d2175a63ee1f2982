"""The estimator contract of the torch models: clone, pipelines, group CV, bad input, targets, schedules, search."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("skorch")

from sklearn.base import clone  # noqa: E402
from sklearn.exceptions import NotFittedError  # noqa: E402
from sklearn.model_selection import GroupKFold, cross_validate  # noqa: E402
from sklearn.pipeline import make_pipeline  # noqa: E402
from sklearn.preprocessing import FunctionTransformer  # noqa: E402

from hapticlearn.model_selection import check_object_disjoint  # noqa: E402
from hapticlearn.models.torch import (  # noqa: E402
    InvLR,
    NicoLSTMClassifier,
    NicoMLPClassifier,
    TactileCNNClassifier,
    save_model,
)

SMALL_TACTILE = {"channels": (4, 4, 4), "kernels": (3, 3, 3), "strides": (1, 1, 1)}


@pytest.fixture(autouse=True)
def _one_thread():
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)


def _data(n_objects=6, per_object=4, shape=(3, 16), seed=0):
    rng = np.random.default_rng(seed)
    groups = np.repeat([f"obj{k}" for k in range(n_objects)], per_object)
    y = np.repeat(np.array(["soft", "hard"] * (n_objects // 2)), per_object)
    X = rng.normal(size=(len(y), *shape)).astype(np.float32)
    X[y == "hard", 0] += 2.0
    return X, y, groups


def _clf(**kw):
    return TactileCNNClassifier(
        **{**SMALL_TACTILE, "max_epochs": 3, "lr": 1e-2, "batch_size": 8, "random_state": 0, **kw}
    )


def test_clone_and_params_contract():
    est = _clf(patience=3, classes=["hard", "soft"])
    twin = clone(est)
    assert twin.get_params(deep=False) == est.get_params(deep=False) and twin is not est
    assert twin.set_params(lr=0.5).lr == 0.5 and est.lr == 1e-2
    with pytest.raises(NotFittedError):
        est.predict(np.zeros((2, 3, 16), dtype=np.float32))
    X, y, groups = _data()
    est.fit(X, y, groups=groups)
    assert not hasattr(clone(est), "module_")
    assert est.classes_.tolist() == ["hard", "soft"]
    assert est.predict(X).dtype.kind == "U" and set(est.predict(X)) <= {"hard", "soft"}
    np.testing.assert_allclose(est.predict_proba(X).sum(axis=1), 1.0, rtol=1e-5)


def test_pipeline_and_cross_validate_with_a_group_splitter():
    X, y, groups = _data()
    pipe = make_pipeline(FunctionTransformer(lambda a: a * 2.0), _clf(validation_fraction=0.25))
    result = cross_validate(
        pipe,
        X,
        y,
        groups=groups,
        cv=GroupKFold(n_splits=3),
        params={"tactilecnnclassifier__groups": groups},
        return_estimator=True,
    )
    assert result["test_score"].shape == (3,)
    assert all(0.0 <= s <= 1.0 for s in result["test_score"])
    for fitted in result["estimator"]:
        assert fitted[-1].n_epochs_ == 3


def test_validation_split_holds_out_training_objects_only():
    X, y, groups = _data(n_objects=8)
    est = _clf()
    est.heads_ = est._make_heads(y)
    train, valid = est._validation_indices(est._encode_y(y), groups)
    check_object_disjoint(groups[train], groups[valid])
    assert len(np.unique(groups[valid])) == 2  # 0.2 of 8 objects, rounded
    with pytest.raises(ValueError, match="groups has"):
        est._validation_indices(est._encode_y(y), groups[:-1])


@pytest.mark.parametrize(
    ("X", "match"),
    [
        (np.zeros((6, 16), dtype=np.float32), r"\(n_cases, n_channels, n_timepoints\)"),
        (np.full((6, 3, 16), np.nan, dtype=np.float32), "NaN"),
        (np.array([[["a"] * 16] * 3] * 6), "numeric"),
    ],
)
def test_bad_input_is_refused(X, match):
    with pytest.raises(ValueError, match=match):
        _clf().fit(X, ["a", "b"] * 3)


def test_unknown_class_wrong_shape_and_length_are_refused():
    X, y, groups = _data()
    with pytest.raises(ValueError, match="unknown class"):
        _clf(classes=["hard", "medium"]).fit(X, y)
    with pytest.raises(ValueError, match="4 cases"):
        _clf().fit(X[:4], y)
    fitted = _clf(validation_fraction=0).fit(X, y)
    with pytest.raises(ValueError, match=r"fitted on \(3, 16\)"):
        fitted.predict(np.zeros((2, 3, 20), dtype=np.float32))
    with pytest.raises(ValueError, match="optimizer"):
        _clf(optimizer="lbfgs").fit(X, y)


def test_several_softmax_heads_and_multi_hot_targets():
    X, y, groups = _data()
    rng = np.random.default_rng(0)
    Y = np.column_stack([y, rng.choice(["x", "y", "z"], len(y))])
    est = _clf(validation_fraction=0).fit(X, Y)
    assert est.predict(X).shape == Y.shape
    assert [p.shape for p in est.predict_proba(X)] == [(len(y), 2), (len(y), 3)]
    assert est.decision_function(X).shape == (len(y), 5)
    multi_hot = (rng.random((len(y), 4)) < 0.5).astype(int)
    est = _clf(validation_fraction=0).fit(X, multi_hot)
    assert est.heads_[0].kind == "multilabel"
    logits = est.decision_function(X)
    np.testing.assert_array_equal(est.predict(X), (logits > 0).astype(int))  # threshold at logit 0
    assert est.predict_proba(X).shape == (len(y), 4)


def test_inv_learning_rate_policy_follows_the_formula():
    policy = InvLR(gamma=1e-4, power=0.75)
    assert policy(0) == 1.0
    assert policy(600) == pytest.approx((1 + 1e-4 * 600) ** -0.75)
    X, y, _ = _data()
    est = _clf(
        optimizer="sgd", lr=0.01, momentum=0.9, lr_policy="inv", validation_fraction=0, max_epochs=2, batch_size=4
    ).fit(X, y)
    n_iterations = 2 * int(np.ceil(len(y) / 4))
    assert est.optimizer_.param_groups[0]["lr"] == pytest.approx(0.01 * (1 + 1e-4 * n_iterations) ** -0.75)
    assert est.optimizer_.param_groups[0]["momentum"] == 0.9


def test_early_stopping_with_patience_restores_the_best_epoch():
    X, y, groups = _data(n_objects=8, seed=3)
    y = np.random.default_rng(0).permutation(y)  # nothing to learn: the validation loss soon rises
    est = _clf(max_epochs=100, patience=2, lr=5e-2, validation_fraction=0.25).fit(X, y, groups=groups)
    assert est.n_epochs_ < 100
    best = [i for i, row in enumerate(est.history_) if row["valid_loss_best"]]
    assert best[-1] == est.n_epochs_ - 1 - 2  # stopped `patience` epochs after the best
    np.testing.assert_allclose(  # and the best epoch's weights were restored
        _log_loss(est, X, y, groups), est.history_[best[-1]]["valid_loss"], rtol=1e-4
    )


def _log_loss(est, X, y, groups):
    """Validation loss of the fitted weights on the estimator's own validation objects."""
    valid = est.validation_split_[1]
    check_object_disjoint(groups[est.validation_split_[0]], groups[valid])
    proba = est.predict_proba(X[valid])
    idx = np.searchsorted(est.classes_, y[valid])
    return float(-np.mean(np.log(proba[np.arange(len(idx)), idx])))


def test_checkpoint_dir_receives_the_best_parameters(tmp_path):
    X, y, groups = _data()
    _clf(checkpoint_dir=str(tmp_path / "ckpt"), validation_fraction=0.25).fit(X, y, groups=groups)
    assert (tmp_path / "ckpt" / "params.pt").is_file() and (tmp_path / "ckpt" / "history.json").is_file()


def test_saved_model_has_config_classes_preprocessing_versions_and_no_pickle(tmp_path):
    X, y, _ = _data()
    est = _clf(validation_fraction=0).fit(X, y)
    save_model(est, tmp_path / "m")
    config = json.loads((tmp_path / "m" / "config.json").read_text())
    assert config["estimator"] == "TactileCNNClassifier"
    assert config["heads"][0]["classes"] == ["hard", "soft"]
    assert config["preprocessing"] == {"scale_input": True}
    assert "torch" in json.dumps(config["versions"])
    state = torch.load(tmp_path / "m" / "weights.pt", weights_only=True)  # tensors only
    assert all(isinstance(v, torch.Tensor) for v in state.values())
    config["estimator"] = "os.system"
    (tmp_path / "m" / "config.json").write_text(json.dumps(config))
    from hapticlearn.models.torch import load_model

    with pytest.raises(ValueError, match="unknown estimator"):
        load_model(tmp_path / "m")


def test_models_package_does_not_import_torch():
    code = (
        "import sys, hapticlearn.models, hapticlearn.fusion, hapticlearn.reproductions.kerzel2019, "
        "hapticlearn.reproductions.mmm, "
        "hapticlearn.reproductions.haptic_images, hapticlearn.cli._neural; "
        "assert 'torch' not in sys.modules, 'torch was imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


# ----------------------------------------------------------------------------- search, CLI, reproductions
def test_tune_resumes_from_its_sqlite_study(tmp_path):
    from hapticlearn.models.torch import tune

    X, y, groups = _data(n_objects=6, shape=(8, 12))
    template = NicoLSTMClassifier(max_epochs=2, validation_fraction=0.34, random_state=0)
    storage = tmp_path / "study.db"
    study = tune(template, X, y, groups=groups, n_trials=2, storage=storage)
    assert len(study.trials) == 2 and storage.is_file()
    assert set(study.best_params) == {"batch_size", "n_units"}  # Table I of paper 003 for the LSTM
    assert all(8 <= t.params["n_units"] <= 64 for t in study.trials)
    again = tune(template, X, y, groups=groups, n_trials=3, storage=storage)
    assert len(again.trials) == 3  # resumed: one more trial, not three
    with pytest.raises(ValueError, match="Table I"):
        tune(_clf(), X, y, n_trials=1, storage=None)


def test_tune_and_export_commands(tmp_path):
    from typer.testing import CliRunner

    from hapticlearn.cli._app import app

    X, y, groups = _data(shape=(8, 12))
    np.savez(tmp_path / "arrays.npz", X=X, y=y, groups=groups)
    (tmp_path / "search.yaml").write_text(
        "estimator: NicoMLPClassifier\nparams: {max_epochs: 2, validation_fraction: 0.34, random_state: 0}\n"
        f"space: table1\ndata: {{file: {tmp_path / 'arrays.npz'}}}\nn_trials: 2\n"
    )
    runner = CliRunner()
    result = runner.invoke(app, ["tune", str(tmp_path / "search.yaml"), "--json"])
    assert result.exit_code == 0, result.output
    record = json.loads(result.output[result.output.index("{"):])  # optuna logs a line before the JSON
    assert (tmp_path / "search.db").is_file() and record["n_trials"] == 2 and set(record["best_params"])

    est = NicoMLPClassifier(n_units=(8, 8), max_epochs=1, validation_fraction=0, random_state=0).fit(X, y)
    save_model(est, tmp_path / "mlp")
    result = runner.invoke(app, ["export", str(tmp_path / "mlp"), "--format", "onnx"])
    assert result.exit_code == 0, result.output
    from hapticlearn.models.torch import OnnxModel

    np.testing.assert_allclose(
        OnnxModel(tmp_path / "mlp.onnx").decision_function(X), est.decision_function(X), atol=1e-5, rtol=0
    )
    assert runner.invoke(app, ["export", str(tmp_path / "mlp"), "--format", "tflite"]).exit_code == 2  # not a choice
    assert runner.invoke(app, ["export", str(tmp_path / "missing")]).exit_code == 1
