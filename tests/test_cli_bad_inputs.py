"""Bad input to the CLI: every command below must exit >= 1 with exactly one line on stderr, no traceback, no hang.

Tampered and bombed YAML configs, ``!!python`` tags, unknown keys, huge sizes, damaged HDF5 files, outputs that
cannot be written, tampered model folders. Run in-process with typer's CliRunner (the app's root group turns every
exception into one line), and a few through the real ``hapticlearn`` entry point in a subprocess with a timeout.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.cli._util import set_debug

GOOD = {
    "task": {"dataset": "demo", "target": "material", "load_options": {"n_objects": 4, "n_trials": 2}},
    "protocol": {"name": "group_kfold", "n_splits": 2},
    "plots": False,
    "n_boot": 0,
    "pipelines": {"rf": ["hapticlearn.features.ChannelStatistics",
                         {"step": "sklearn.ensemble.RandomForestClassifier", "params": {"n_estimators": 3}}]},
}
RF = "pipelines.rf.1.params"
LOL = "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join([f'*{chr(97 + i)}'] * 9)}]\n" for i in range(8))


def _write(path: Path, content: str | bytes) -> Path:
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    return path


def _yaml(text: str | bytes):
    """A config file of exactly ``text``."""
    return lambda tmp, _: ["evaluate", _write(tmp / "c.yaml", text), "--out", tmp / "o"]


def _config(change, *extra):
    """The good config with ``change(config)`` applied, as JSON (which is YAML)."""

    def build(tmp, _):
        config = json.loads(json.dumps(GOOD))
        change(config)
        (tmp / "c.yaml").write_text(json.dumps(config))
        return ["evaluate", tmp / "c.yaml", "--out", tmp / "o", *extra]

    return build


def _override(*options):
    return _config(lambda c: None, *[a for o in options for a in ("-O", o)])


def _set(dotted: str, value):
    def change(config):
        *parents, last = dotted.split(".")
        node = config
        for p in parents:
            node = node[int(p)] if isinstance(node, list) else node.setdefault(p, {})
        node[int(last) if isinstance(node, list) else last] = value

    return _config(change)


def _tune(text: str):
    return lambda tmp, _: ["tune", _write(tmp / "t.yaml", text)]


def _info(name: str):
    return lambda tmp, files: ["info", files[name]]


def _export(name: str):
    return lambda tmp, files: ["export", files[name], "--out", tmp / "m.onnx"]


def _cmd(*args):
    return lambda tmp, files: [files.get(a, a) if isinstance(a, str) else a for a in args]


EXPECT_SIZE = r"is above the limit of"
CASES = [
    # -- YAML: tags, syntax, bombs -------------------------------------------------------------------------------
    ("yaml-python-apply", _yaml("task: !!python/object/apply:os.system ['touch pwned']\n"), r"c.yaml:1:7: tag .*python/object/apply:os.system.* not allowed"),  # noqa: E501
    ("yaml-python-name", _yaml("task: !!python/name:os.system\n"), r"tag .*python/name:os.system.* not allowed"),
    ("yaml-python-new", _yaml("a: !!python/object/new:subprocess.Popen [[ls]]\n"), r"python/object/new"),
    ("yaml-python-module", _yaml("a: !!python/module:os\n"), r"python/module:os"),
    ("yaml-custom-tag", _yaml("a: !foo 1\n"), r"tag '!foo' is not allowed"),
    ("yaml-unclosed", _yaml("task: [demo\npipelines: {}\n"), r"c.yaml:2:\d+: not valid YAML"),
    ("yaml-tab", _yaml("task:\n\t- demo\n"), r"c.yaml:2:1: not valid YAML.*'\\t'"),
    ("yaml-control-char", _yaml("task: \x01\n"), r"not valid YAML: character .\\x01. at position 6 is not allowed"),
    ("yaml-billion-laughs", _yaml(LOL), r"aliases expand to more than 100000 values"),
    ("yaml-many-aliases", _yaml("a: &a 1\nb: [" + ", ".join(["*a"] * 150) + "]\n"), r"more than 100 aliases"),
    ("yaml-recursive-alias", _yaml("a: &a [*a]\n"), r"an alias refers to a node that contains it"),
    ("yaml-deep", _yaml("a: " + "[" * 300 + "]" * 300 + "\n"), r"nested deeper than 50 levels"),
    ("yaml-duplicate-key", _yaml("seed: 1\nseed: 2\n"), r"c.yaml:2:1: key 'seed' given twice \(first on line 1\)"),
    ("yaml-two-documents", _yaml("seed: 1\n---\nseed: 2\n"), r"expected a single document"),
    ("yaml-not-utf8", _yaml(b"seed: \xff\xfe\n"), r"c.yaml: not UTF-8 text \(byte 6: 0xff\)"),
    ("yaml-too-big", _yaml("# " + "x" * (2**20 + 10) + "\n"), r"a config may have at most 1048576"),
    ("yaml-empty", _yaml(""), r"a config must be a mapping, got NoneType"),
    ("yaml-list", _yaml("- 1\n- 2\n"), r"a config must be a mapping, got list"),
    ("config-missing", lambda tmp, _: ["evaluate", tmp / "nope.yaml"], r"config file .*nope.yaml not found"),
    ("config-is-folder", lambda tmp, _: ["evaluate", tmp], r"config file .* not found"),
    # -- config fields ------------------------------------------------------------------------------------------
    ("unknown-field", _set("pipeline", {}), r"config: unknown field\(s\) \['pipeline'\]; known:"),
    ("unknown-task-field", _set("task.datasett", "demo"), r"config.task: unknown field\(s\) \['datasett'\]"),
    ("task-missing", _config(lambda c: c.pop("task")), r"config.task is required"),
    ("unknown-load-option", _set("task.load_options.n_objectz", 3), r"unknown option\(s\) \['n_objectz'\] .*known:"),
    ("huge-n-objects", _set("task.load_options.n_objects", 10**12), r"n_objects = 1,000,000,000,000 " + EXPECT_SIZE),
    ("huge-n-trials", _set("task.load_options.n_trials", 10**7), r"n_trials = 10,000,000 " + EXPECT_SIZE),
    ("huge-total-trials", _config(lambda c: c["task"].update(dataset="sim:phac", load_options={
        "n_objects": 5000, "n_trials": 5000})), r"25,000,000 trials " + EXPECT_SIZE),
    ("negative-n-objects", _set("task.load_options.n_objects", -1), r"n_objects must be >= 1"),
    ("text-n-objects", _set("task.load_options.n_objects", "many"), r"n_objects must be an integer"),
    ("load-options-not-mapping", _set("task.load_options", [1]), r"load_options must be a mapping"),
    ("unknown-param", _set(RF + ".n_trees", 5), r"unknown parameter\(s\) \['n_trees'\] of .*RandomForestClassifier"),
    ("huge-n-estimators", _set(RF + ".n_estimators", 10**9), r"n_estimators = 1000000000 " + EXPECT_SIZE),
    ("huge-max-iter", _set("pipelines.rf.1", {"step": "sklearn.linear_model.LogisticRegression",
                                              "params": {"max_iter": 10**12}}), r"max_iter = .* " + EXPECT_SIZE),
    ("params-not-mapping", _set(RF, [1, 2]), r"params must be a mapping"),
    ("bad-param-value", _set(RF + ".n_estimators", "many"), r"n_estimators"),
    ("step-function", _set("pipelines.rf.1", {"step": "os.system", "params": {"command": "touch pwned"}}),
     r"os.system is not a scikit-learn estimator class; nothing was called"),
    ("step-popen", _set("pipelines.rf.1", {"step": "subprocess.Popen", "params": {"args": ["ls"]}}),
     r"subprocess.Popen is not a scikit-learn estimator class"),
    ("step-missing-module", _set("pipelines.rf.1", "nosuchmodule.Thing"), r"cannot import 'nosuchmodule'"),
    ("step-missing-attr", _set("pipelines.rf.1", "sklearn.ensemble.RandomForst"), r"has no 'RandomForst'"),
    ("step-not-path", _set("pipelines.rf.1", "RandomForest"), r"is not an import path"),
    ("pipelines-missing", _config(lambda c: c.pop("pipelines")), r"config.pipelines is required"),
    ("pipeline-bad-name", _set("pipelines.a b", ["sklearn.dummy.DummyClassifier"]), r"must be letters, digits"),
    ("protocol-unknown", _set("protocol.name", "kfold"), r"config.protocol.name must be one of"),
    ("protocol-bad-param", _set("protocol.n_splitz", 2), r"config.protocol: bad parameters"),
    ("scoring-unknown", _set("scoring", ["acuracy"]), r"config.scoring: \['acuracy'\] not defined"),
    ("seed-text", _set("seed", "zero"), r"config.seed must be an integer"),
    ("n-boot-negative", _set("n_boot", -5), r"config.n_boot must be an integer >= 0"),
    ("override-no-equals", _override("seed"), r"override 'seed': write it as KEY=VALUE"),
    ("override-python-tag", _override("seed=!!python/object/apply:os.system [ls]"), r"override seed: .*not allowed"),
    ("override-bad-index", _override("pipelines.rf.9.params.n_estimators=5"), r"is a list of 2; '9' is not an index"),
    ("override-huge-size", _override(RF + ".n_estimators=10000000"), EXPECT_SIZE),
    ("h5-dataset-missing", _set("task", {"dataset": "absent.h5", "target": "material"}), r"absent.h5"),
    ("h5-dataset-garbage", lambda tmp, files: ["evaluate", files["cfg_garbage_h5"], "--out", tmp / "o"],
     r"garbage.h5"),
    # -- outputs ------------------------------------------------------------------------------------------------
    ("evaluate-out-is-file", lambda tmp, files: ["evaluate", files["cfg_good"], "--out", files["a_file"]],
     r"a_file"),
    ("evaluate-out-in-proc", lambda tmp, files: ["evaluate", files["cfg_good"], "--out", "/proc/hl/out"],
     r"/proc/hl"),
    ("simulate-out-proc", _cmd("simulate", "--out", "/proc/x.h5", "--size", "tiny"),
     r"cannot write /proc/x.h5: (No such file or directory|Permission denied)"),
    ("simulate-out-sys", _cmd("simulate", "--out", "/sys/x.h5"), r"cannot write /sys/x.h5"),
    ("simulate-out-folder", lambda tmp, files: ["simulate", "--out", files["folder_h5"]], r"folder.h5 is a folder"),
    ("simulate-out-missing-folder", lambda tmp, _: ["simulate", "--out", tmp / "no" / "x.h5"], r"does not exist"),
    ("simulate-out-under-file", lambda tmp, files: ["simulate", "--out", Path(files["a_file"]) / "x.h5"],
     r"is not a folder"),
    ("simulate-out-exists", lambda tmp, files: ["simulate", "--out", files["good_h5"]], r"exists; pass --overwrite"),
    ("simulate-out-suffix", lambda tmp, _: ["simulate", "--out", tmp / "x.txt"], r"must end in .h5 or .hdf5"),
    ("simulate-huge-objects", lambda tmp, _: ["simulate", "--objects", str(10**12), "--out", tmp / "x.h5"],
     r"n_objects = 1,000,000,000,000 " + EXPECT_SIZE),
    ("simulate-huge-trials", lambda tmp, _: ["simulate", "--trials", str(10**9), "--out", tmp / "x.h5"],
     r"n_trials = 1,000,000,000 " + EXPECT_SIZE),
    ("simulate-huge-product", lambda tmp, _: ["simulate", "--objects", "9000", "--trials", "9000", "--out",
                                              tmp / "x.h5"], r"81,000,000 trials " + EXPECT_SIZE),
    ("simulate-zero-objects", lambda tmp, _: ["simulate", "--objects", "0", "--out", tmp / "x.h5"], r">= 1"),
    ("demo-out-is-file", lambda tmp, files: ["demo", "--out", files["a_file"]], r"a_file"),
    # -- damaged HDF5 files -------------------------------------------------------------------------------------
    ("info-missing", lambda tmp, _: ["info", tmp / "absent.h5"], r"absent.h5"),
    ("info-empty-file", _info("empty_h5"), r"empty.h5"),
    ("info-garbage", _info("garbage_h5"), r"garbage.h5"),
    ("info-truncated", _info("truncated_h5"), r"truncated.h5"),
    ("info-text", _info("text_h5"), r"text.h5"),
    ("info-plain-hdf5", _info("plain_h5"), r"plain.h5"),
    ("info-folder", lambda tmp, _: ["info", tmp], r"no corpus\.json and no shard files"),
    ("info-bit-flipped", _info("flipped_h5"), r"flipped.h5"),
    # -- other commands -----------------------------------------------------------------------------------------
    ("import-missing-folder", lambda tmp, _: ["import", "csv", tmp / "nope", "--out", tmp / "x.h5"],
     r"nope: not a folder"),
    pytest.param("import-mapping-python-tag", lambda tmp, _: [
        "import", "csv", tmp, "--out", tmp / "x.h5", "--mapping",
        _write(tmp / "map.yaml", "a: !!python/object/apply:os.system [ls]\n")], r"map.yaml:1:4: tag"),
    ("datasets-verify-unknown", _cmd("datasets", "verify", "nosuch"), r"unknown dataset 'nosuch'"),
    pytest.param("reproduce-data-missing", lambda tmp, _: ["reproduce", "chu2013", "--data-home", tmp / "none", "--out",
                                                           tmp / "r"], r"not found"),
    # -- tune configs -------------------------------------------------------------------------------------------
    ("tune-python-tag", _tune("estimator: !!python/name:os.system\n"), r"t.yaml:1:12: tag .*python/name"),
    ("tune-syntax", _tune("estimator: [\n"), r"t.yaml:2:1: not valid YAML"),
    ("tune-not-mapping", _tune("- 1\n"), r"a tune config is a mapping"),
    ("tune-unknown-field", _tune("estimator: NicoMLPClassifier\nn_trails: 3\n"), r"unknown field\(s\) \['n_trails'\]"),
    ("tune-unknown-estimator", _tune("estimator: os.system\n"), r"estimator must be one of"),
    ("tune-unknown-param", _tune("estimator: NicoMLPClassifier\nparams: {n_unitz: 3}\n"), r"unknown params \['n_unitz'\]"),  # noqa: E501
    ("tune-huge-epochs", _tune("estimator: NicoMLPClassifier\nparams: {max_epochs: 100000000}\n"), EXPECT_SIZE),
    ("tune-huge-trials", _tune("estimator: NicoMLPClassifier\nn_trials: 100000000\n"), r"n_trials must be an integer"),
    ("tune-data-missing", _tune("estimator: NicoMLPClassifier\nn_trials: 1\ndata: {file: nope.npz}\n"),
     r"data.file nope.npz not found"),
    ("tune-data-garbage", lambda tmp, files: ["tune", files["tune_garbage"]], r"not an .npz of arrays"),
    ("tune-data-no-X", lambda tmp, files: ["tune", files["tune_no_x"]], r"arrays \['X'\] are missing"),
    # -- tampered model folders ---------------------------------------------------------------------------------
    ("export-no-config", lambda tmp, _: ["export", tmp], r"is not a saved model folder"),
    ("export-config-not-json", _export("model_bad_json"), r"config.json: not valid JSON"),
    ("export-unknown-estimator", _export("model_bad_estimator"), r"unknown estimator 'os.system'"),
    ("export-unknown-network", _export("model_bad_network"), r"unknown network"),
    ("export-huge-input", _export("model_huge_input"), r"input_shape .* is not a list of positive sizes"),
    ("export-missing-field", _export("model_no_heads"), r"field 'heads' is missing"),
    ("export-weights-garbage", _export("model_garbage_weights"), r"weights.pt: not a weights file"),
    ("export-weights-code", _export("model_code_weights"), r"weights.pt: not a weights file"),
    ("export-weights-missing", _export("model_no_weights"), r"the model's weights are missing"),
    ("export-weights-nan", _export("model_nan"), r"are NaN or infinite; a model with non-finite weights is refused"),
    ("export-weights-inf", _export("model_inf"), r"are NaN or infinite"),
    ("export-weights-wrong-shape", _export("model_wrong_shape"), r"do not fit the network"),
]
NAMES = [(c.values if hasattr(c, "marks") else c)[0] for c in CASES]
NEEDS_TORCH = {n for n in NAMES if n.startswith(("export-", "tune-"))}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Small damaged files, good configs and tampered model folders shared by the cases."""
    from hapticlearn.sim import make_demo_trials

    root = tmp_path_factory.mktemp("bad_inputs")
    out: dict[str, str] = {}

    def put(name, path):
        out[name] = str(path)
        return path

    good = put("good_h5", root / "good.h5")
    make_demo_trials(n_objects=4, n_trials=1, random_state=0).save(good)
    data = good.read_bytes()
    put("empty_h5", root / "empty.h5").write_bytes(b"")
    put("garbage_h5", root / "garbage.h5").write_bytes(np.random.default_rng(0).bytes(4096))
    put("truncated_h5", root / "truncated.h5").write_bytes(data[: len(data) // 2])
    put("text_h5", root / "text.h5").write_text("trial,object\n1,a\n")
    flipped = bytearray(data)
    for i in range(600, len(flipped), 997):  # damage the metadata and chunks, keep the superblock
        flipped[i] ^= 0xFF
    put("flipped_h5", root / "flipped.h5").write_bytes(bytes(flipped))
    import h5py

    with h5py.File(put("plain_h5", root / "plain.h5"), "w") as f:
        f.create_dataset("x", data=np.arange(3))
    put("a_file", root / "a_file").write_text("not a folder")
    put("folder_h5", root / "folder.h5").mkdir()
    (root / "good.yaml").write_text(json.dumps(GOOD))
    put("cfg_good", root / "good.yaml")
    bad_h5 = dict(GOOD, task={"dataset": "garbage.h5", "target": "material"})
    put("cfg_garbage_h5", root / "garbage_h5.yaml").write_text(json.dumps(bad_h5))
    np.savez(root / "no_x.npz", y=np.arange(3))
    (root / "garbage.npz").write_bytes(b"PK\x03\x04 not really a zip")
    for name, npz in (("tune_no_x", "no_x.npz"), ("tune_garbage", "garbage.npz")):
        put(name, root / f"{name}.yaml").write_text(
            f"estimator: NicoMLPClassifier\nn_trials: 1\ndata: {{file: {root / npz}}}\n")
    _models(root, put)
    return out


def _models(root: Path, put) -> None:
    try:
        import torch

        from hapticlearn.models.torch import NicoMLPClassifier, save_model
    except ImportError:  # the torch cases skip
        return
    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(8, 8, 12)).astype(np.float32), np.arange(8) % 2
    est = NicoMLPClassifier(n_units=(4,), channels="tactile", max_epochs=1, validation_fraction=0, random_state=0)
    model = save_model(est.fit(X, y), root / "model")

    def variant(name, change_config=None, change_state=None, weights_bytes=None):
        folder = put(name, root / name)
        shutil.copytree(model, folder)
        if change_config is not None:
            config = json.loads((folder / "config.json").read_text())
            change_config(config)
            (folder / "config.json").write_text(json.dumps(config))
        if change_state is not None:
            state = torch.load(folder / "weights.pt", weights_only=True)
            change_state(state)
            torch.save(state, folder / "weights.pt")
        if weights_bytes is not None:
            (folder / "weights.pt").write_bytes(weights_bytes)
        return folder

    first = next(k for k, v in torch.load(model / "weights.pt", weights_only=True).items() if v.is_floating_point()
                 and v.numel() > 1)
    (variant("model_bad_json") / "config.json").write_text("{oops")
    variant("model_bad_estimator", lambda c: c.update(estimator="os.system"))
    variant("model_bad_network", lambda c: c.update(module="Popen"))
    variant("model_huge_input", lambda c: c.update(input_shape=[10**6, 10**6, 10**6]))
    variant("model_no_heads", lambda c: c.pop("heads"))
    variant("model_garbage_weights", weights_bytes=b"\x80\x02garbage")
    import pickle

    variant("model_code_weights", weights_bytes=pickle.dumps({"w": _RunsCode(root / "pwned")}))
    (variant("model_no_weights") / "weights.pt").unlink()
    variant("model_nan", change_state=lambda s: s[first].view(-1).__setitem__(0, float("nan")))
    variant("model_inf", change_state=lambda s: s[first].view(-1).__setitem__(0, float("inf")))
    variant("model_wrong_shape", change_state=lambda s: s.__setitem__(first, torch.zeros(3, 3)))


class _RunsCode:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (str(self.marker), "w"))


def _one_error_line(result) -> str:
    text = result.stdout + result.stderr
    assert "Traceback" not in text, text
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: "), lines[0]
    return lines[0]


def test_there_are_at_least_sixty_cases():
    assert len(CASES) >= 60 and len(set(NAMES)) == len(CASES)


@pytest.mark.parametrize("name, build, expect", CASES, ids=NAMES)
def test_bad_input_gives_one_line_and_exit_1(name, build, expect, files, tmp_path, monkeypatch):
    if name in NEEDS_TORCH:
        pytest.importorskip("torch")
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("HAPTICLEARN_DEBUG", raising=False)
    args = [str(a) for a in build(tmp_path, files)]
    result = CliRunner().invoke(app, args)
    line = _one_error_line(result)
    assert result.exit_code == 1, f"exit {result.exit_code}: {line}"
    assert "internal error" not in line
    assert re.search(expect, line), line
    assert not (tmp_path / "pwned").exists() and not (Path(files["good_h5"]).parent / "pwned").exists()
    assert not (tmp_path / "o" / "results.json").exists()


@pytest.fixture
def broken_reader(monkeypatch):
    """``info`` meets an exception no command expects (a bug)."""

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr("hapticlearn.io.read_trialset", broken)
    monkeypatch.delenv("HAPTICLEARN_DEBUG", raising=False)


def test_an_internal_error_is_one_line_with_exit_3(files, broken_reader):
    result = CliRunner().invoke(app, ["info", files["good_h5"]])
    line = _one_error_line(result)
    assert result.exit_code == 3
    assert line == "error: internal error: ZeroDivisionError: a bug (run with --debug for the traceback)"


def test_debug_lets_the_traceback_through(files, broken_reader, monkeypatch):
    try:
        result = CliRunner().invoke(app, ["--debug", "info", files["good_h5"]])
    finally:
        set_debug(False)
    assert isinstance(result.exception, ZeroDivisionError)
    monkeypatch.setenv("HAPTICLEARN_DEBUG", "1")
    assert isinstance(CliRunner().invoke(app, ["info", files["good_h5"]]).exception, ZeroDivisionError)


def test_usage_errors_keep_typers_exit_code_2():
    result = CliRunner().invoke(app, ["simulate", "--objects", "many"])
    assert result.exit_code == 2 and "Traceback" not in result.output


def _script() -> list[str]:
    exe = Path(sys.executable).with_name("hapticlearn")
    return [str(exe)] if exe.is_file() else [sys.executable, "-c", "from hapticlearn.cli import main; main()"]


@pytest.mark.parametrize(
    "args, expect",
    [
        (lambda tmp, files: ["evaluate", _write(tmp / "lol.yaml", LOL)], "expand to more"),
        (lambda tmp, files: ["simulate", "--objects", str(10**12), "--out", tmp / "x.h5"], EXPECT_SIZE),
        (lambda tmp, files: ["export", files.get("model_code_weights"), "--out", tmp / "m.onnx"], "not a weights file"),
    ],
    ids=["billion-laughs", "huge-simulate", "export-code-weights"],
)
def test_the_real_entry_point_in_a_subprocess(args, expect, files, tmp_path):
    """Also catches what in-process runs cannot see: warnings printed as extra lines on stderr."""
    argv = args(tmp_path, files)
    if None in argv:
        pytest.skip("torch is not installed: no model folder")
    env = {k: v for k, v in os.environ.items() if k != "HAPTICLEARN_DEBUG"}
    proc = subprocess.run([*_script(), *[str(a) for a in argv]], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path, env=env)
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and expect in lines[0], proc.stderr
