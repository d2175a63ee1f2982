"""``load_model`` on damaged and tampered model folders: one :class:`ModelFileError` naming the file, never code run,
never non-finite weights accepted."""

from __future__ import annotations

import json
import pickle
import shutil

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from hapticlearn.models.torch import NicoMLPClassifier, load_model, save_model  # noqa: E402
from hapticlearn.models.torch._export import MAX_INPUT_ELEMENTS, ModelFileError  # noqa: E402


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(12, 8, 12)).astype(np.float32), np.arange(12) % 2
    est = NicoMLPClassifier(n_units=(8, 8), channels="tactile", max_epochs=1, validation_fraction=0, random_state=0)
    folder = tmp_path_factory.mktemp("model") / "m"
    save_model(est.fit(X, y), folder)
    return folder, X, est.decision_function(X)


@pytest.fixture
def copy(saved, tmp_path):
    folder = tmp_path / "m"
    shutil.copytree(saved[0], folder)
    return folder


class _RunsCode:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (str(self.marker), "w"))


def _config(folder):
    return json.loads((folder / "config.json").read_text())


def _set(folder, change):
    config = _config(folder)
    change(config)
    (folder / "config.json").write_text(json.dumps(config))


def _weights(folder, change):
    state = torch.load(folder / "weights.pt", weights_only=True)
    change(state)
    torch.save(state, folder / "weights.pt")


def test_an_untouched_model_loads_and_predicts_the_same(saved):
    folder, X, want = saved
    np.testing.assert_array_equal(load_model(folder).decision_function(X), want)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_weights_are_refused(copy, value):
    name = next(k for k, v in torch.load(copy / "weights.pt", weights_only=True).items() if v.is_floating_point()
                and v.numel() > 1)
    _weights(copy, lambda s: s[name].view(-1).__setitem__(1, value))
    with pytest.raises(ModelFileError, match=rf"weights.pt: 1 of the \d+ values of '{name}' are NaN or infinite"):
        load_model(copy)


@pytest.mark.parametrize(
    "tamper, match",
    [
        (lambda f: (f / "config.json").write_text("{not json"), r"config.json: not valid JSON \(line 1, column 2"),
        (lambda f: (f / "config.json").write_bytes(b"\xff\xfe{}"), r"config.json: not UTF-8 text \(byte 0\)"),
        (lambda f: (f / "config.json").write_text("[1, 2]"), "a model config is a JSON object, got list"),
        (lambda f: _set(f, lambda c: c.pop("heads")), "field 'heads' is missing"),
        (lambda f: _set(f, lambda c: c.update(estimator="os.system")), "unknown estimator 'os.system'"),
        (lambda f: _set(f, lambda c: c.update(module="Popen")), "unknown network 'Popen'"),
        (lambda f: _set(f, lambda c: c.update(format="pickle")), "not a hapticlearn torch model"),
        (lambda f: _set(f, lambda c: c.update(format_version=99)), "format version 99 is newer"),
        (lambda f: _set(f, lambda c: c.update(input_shape=[10**9, 10**9])), f"at most {MAX_INPUT_ELEMENTS:,}"),
        (lambda f: _set(f, lambda c: c.update(input_shape="8x12")), "is not a list of positive sizes"),
        (lambda f: _set(f, lambda c: c.update(heads=[{"nonsense": 1}])), "config.json: .*nonsense"),
        (lambda f: _set(f, lambda c: c["params"].update(module__n_units={"__tuple__": [64, 64]})),
         "the weights do not fit the network"),
        (lambda f: (f / "weights.pt").write_bytes(b"garbage"), r"weights.pt: not a weights file written by save_model"),
        (lambda f: (f / "weights.pt").write_bytes((f / "weights.pt").read_bytes()[:200]), "not a weights file"),
        (lambda f: (f / "weights.pt").unlink(), "the model's weights are missing"),
        (lambda f: _weights(f, lambda s: s.pop(next(iter(s)))), "do not fit the network|input scaling"),
        (lambda f: _weights(f, lambda s: s.update(extra=torch.zeros(3))), "do not fit the network"),
        (lambda f: torch.save({"a": [1, 2]}, f / "weights.pt"), "weights must map parameter names to tensors"),
        (lambda f: torch.save([torch.zeros(2)], f / "weights.pt"), "weights must map parameter names to tensors"),
    ],
)
def test_tampered_models_give_one_error_naming_the_file(copy, tamper, match):
    tamper(copy)
    with pytest.raises((ModelFileError, FileNotFoundError), match=match) as err:
        load_model(copy)
    assert str(copy) in str(err.value) and "\n" not in str(err.value)


def test_weights_that_would_run_code_are_refused_and_run_nothing(copy, tmp_path):
    marker = tmp_path / "pwned"
    (copy / "weights.pt").write_bytes(pickle.dumps({"w": _RunsCode(marker)}))
    with pytest.raises(ModelFileError, match="not a weights file"):
        load_model(copy)
    assert not marker.exists()
