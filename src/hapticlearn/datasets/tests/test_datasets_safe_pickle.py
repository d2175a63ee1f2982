"""The restricted unpickler admits exactly the five listed globals and never runs anything else."""

from __future__ import annotations

import os
import pickle
import pickletools

import numpy as np
import pytest

from hapticlearn.datasets import UnsafePickleError, get_dataset_info, load_phac2_penn_features
from hapticlearn.datasets._safe_pickle import ALLOWED_GLOBALS, load_penn_pickle

PHAC2 = "phac2-penn-bolt-features"


class _RunsCode:
    """Unpickling this with plain ``pickle`` would run ``os.system(command)``."""

    def __init__(self, command: str) -> None:
        self.command = command

    def __reduce__(self):
        return (os.system, (self.command,))


def _globals_of(data: bytes) -> set[str]:
    found = set()
    for op, arg, _ in pickletools.genops(data):
        if op.name == "GLOBAL":
            found.add(arg.replace(" ", "."))
    return found


def test_allow_list_is_exactly_the_provenance_list():
    assert set(ALLOWED_GLOBALS) == {
        ("collections", "defaultdict"),
        ("__builtin__", "dict"),
        ("numpy.core.multiarray", "_reconstruct"),
        ("numpy", "ndarray"),
        ("numpy", "dtype"),
    }


@pytest.mark.parametrize("protocol", [0, 2, 4, 5])
def test_code_running_pickle_is_refused_and_never_runs(tmp_path, protocol):
    marker = tmp_path / "pwned"
    payload = pickle.dumps({"train": _RunsCode(f"touch {marker}")}, protocol=protocol)
    path = tmp_path / "evil.pkl"
    path.write_bytes(payload)
    with pytest.raises(UnsafePickleError, match=r"refusing to load global (posix|os)\.system") as err:
        load_penn_pickle(path)
    assert str(path) in str(err.value)
    assert "nothing in it was executed" in str(err.value)
    assert not marker.exists()


def test_handwritten_python2_global_is_refused(tmp_path):
    marker = tmp_path / "pwned"
    # protocol-2 opcodes as a Python 2 cPickle would write them: GLOBAL '__builtin__ eval', then REDUCE
    code = f"open({str(marker)!r}, 'w')".encode()
    payload = b"\x80\x02c__builtin__\neval\nX" + len(code).to_bytes(4, "little") + code + b"\x85R."
    assert pickle.loads(b"\x80\x02X" + len(code).to_bytes(4, "little") + code + b".") == code.decode()
    assert _globals_of(payload) == {"__builtin__.eval"}
    with pytest.raises(UnsafePickleError, match=r"__builtin__\.eval"):
        load_penn_pickle(payload)
    assert not marker.exists()


@pytest.mark.parametrize(
    "module, name",
    [("builtins", "dict"), ("numpy.core.multiarray", "scalar"), ("numpy._core.multiarray", "_reconstruct")],
)
def test_near_misses_are_refused(module, name):
    payload = b"\x80\x02c" + f"{module}\n{name}\n".encode() + b")R."
    with pytest.raises(UnsafePickleError, match=f"{module}.{name}"):
        load_penn_pickle(payload)


def test_persistent_ids_are_refused():
    with pytest.raises(UnsafePickleError, match="persistent id"):
        load_penn_pickle(b"\x80\x02X\x03\x00\x00\x00abcQ.")


def test_real_pickles_use_only_the_allowed_globals(shared_datasets):
    folder = shared_datasets / PHAC2
    files = [rel for rel in get_dataset_info(PHAC2).files if rel.endswith(".pkl")]
    assert len(files) == 100
    allowed = {f"{m}.{n}" for m, n in ALLOWED_GLOBALS}
    for rel in files[:10] + files[-3:]:
        assert _globals_of((folder / rel).read_bytes()) == allowed, rel


def test_real_static_pickle_layout(shared_datasets):
    obj = load_penn_pickle(shared_datasets / PHAC2 / "static/static_feature_absorbent_HOLD_FOR_10_SECONDS.pkl")
    assert sorted(obj) == ["test", "train"]
    assert obj["train"]["features"].shape == (530, 47) and obj["test"]["features"].shape == (70, 47)
    assert obj["train"]["object_names"][0] == b"kleenex_package_313_10"
    assert obj["test"]["object_names"][0] == b"eco_flex_stiff_509_10"
    assert obj["train"]["labels"].sum() == 90 and obj["test"]["labels"].sum() == 20
    assert obj["train"]["object_names"][435] == b"acrylic_211_01"
    assert obj["train"]["features"][435, 20] == 0.012686070584631219
    assert obj["train"]["features"].dtype == np.float64


def test_loader_refuses_a_tampered_dataset(shared_datasets, tmp_path):
    """A copy of the dataset whose HOLD pickle was replaced: the loader stops, and runs nothing."""
    bad = "static/static_feature_absorbent_HOLD_FOR_10_SECONDS.pkl"
    for rel in get_dataset_info(PHAC2).files:
        dest = tmp_path / PHAC2 / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        if rel != bad:
            dest.symlink_to(shared_datasets / PHAC2 / rel)
    marker = tmp_path / "pwned"
    (tmp_path / PHAC2 / bad).write_bytes(pickle.dumps(_RunsCode(f"touch {marker}"), protocol=2))
    with pytest.raises(UnsafePickleError, match="static_feature_absorbent_HOLD_FOR_10_SECONDS.pkl"):
        load_phac2_penn_features(tmp_path)
    assert not marker.exists()
