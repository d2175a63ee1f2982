"""The restricted unpickler admits exactly the five listed globals and never runs anything else."""

from __future__ import annotations

import collections
import os
import pickle
import pickletools
import re

import numpy as np
import pytest

from hapticlearn.datasets import UnsafePickleError, get_dataset_info, load_phac2_penn_features
from hapticlearn.datasets._safe_pickle import ALLOWED_GLOBALS, load_penn_pickle
from hapticlearn.datasets.tests._penn_pickles import array_pickle, crafted_dtype, penn_dumps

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


# -- numpy states: only plain dtypes, arrays rebuilt from their raw bytes ------------------------------------------
def _array_with(dtype_spec, dtype_state, raw: str, shape=(1,)) -> bytes:
    return array_pickle((1, shape, crafted_dtype(dtype_spec, dtype_state), False, raw))


def test_penn_style_arrays_round_trip_exactly():
    data = collections.defaultdict(dict)
    data["train"] = {
        "features": np.arange(12.0).reshape(4, 3) / 7,
        "names": np.array([b"acrylic_211_01", b"x"], dtype="S32"),
        "ids": np.asfortranarray(np.arange(6, dtype="<i8").reshape(2, 3)),
        "big_endian": np.array([1.5, -2.0], dtype=">f4"),
        "empty": np.zeros((0, 47)),
    }
    for protocol in (0, 1, 2):
        out = load_penn_pickle(penn_dumps(data, protocol))
        assert type(out) is collections.defaultdict and out.default_factory is dict
        for key, want in data["train"].items():
            got = out["train"][key]
            assert type(got) is np.ndarray and got.dtype == want.dtype and got.shape == want.shape, key
            assert got.tobytes(order="A") == want.tobytes(order="A"), key
            assert got.flags.f_contiguous == want.flags.f_contiguous, key
            assert got.flags.writeable and got.flags.owndata, key


@pytest.mark.parametrize(
    "spec, state, match",
    [  # an object field backed by the file's bytes: element access would dereference them as a pointer
        ("V8", (3, "|", None, ("a",), {"a": (np.dtype("O"), 0)}, 8, 8, 63), "dtype 'V8' is not one of the plain"),
        ("f8", (3, "|", None, ("a",), {"a": (np.dtype("O"), 0)}, 8, 8, 63), "dtype 'O8' is not one of the plain"),
        ("f8", (3, "<", None, ("a",), {"a": (np.dtype("f8"), 1000)}, 8, 8, 0), "not the plain state"),  # offset > size
        ("f8", (3, "<", None, None, None, 64, 8, 0), "not the plain state"),  # item size beyond the data's
        ("f8", (3, "<", (np.dtype("f8"), (4,)), None, None, -1, -1, 0), "not the plain state"),  # a subarray
        ("f8", (3, "<", None, None, None, -1, -1, 63), "not the plain state"),  # object flags
        ("f8", (3, "=", None, None, None, -1, -1, 0), "not the plain state"),
        ("f8", (4, "<", None, None, None, -1, -1, 0, {"m": 1}), "not a plain dtype's state"),  # metadata
        ("O", (3, "|", None, None, None, -1, -1, 63), "dtype 'O' is not one of the plain"),
        ("M8[s]", (4, "<", None, None, None, -1, -1, 0, {}), "is not one of the plain"),
        ("f8,i8", None, "is not one of the plain"),
    ],
)
def test_crafted_dtype_states_are_refused(spec, state, match):
    with pytest.raises(UnsafePickleError, match=re.escape(match) if "'" in match else match):
        load_penn_pickle(_array_with(spec, state, "A" * 8))


@pytest.mark.parametrize(
    "state, match",
    [
        ((1, (2,), "dtype", False, "A" * 16), "is not a numpy.dtype"),
        ((1, (3,), "DT", False, "A" * 16), r"16 bytes of data for shape \(3,\) of <f8 \(24 bytes expected\)"),
        ((1, (-1,), "DT", False, ""), "integers >= 0"),
        ((1, (2**62, 2**62), "DT", False, ""), r"\(\d+ bytes expected\)"),
        ((1, (2.0,), "DT", False, "A" * 16), "integers >= 0"),
        ((1, (1,) * 33, "DT", False, "A" * 8), "at most 32"),
        ((1, (1,), "DT", 2, "A" * 8), "is_fortran 2"),
        ((1, (1,), "DT", False, ["A"]), "object arrays are refused"),
        ((1, (1,), "DT", False, "\u20ac" * 8), "beyond latin-1"),
        ((2, (1,), "DT", False, "A" * 8), "is not \\(1, shape"),
        (((1,), "DT", False, "A" * 8), "is not \\(1, shape"),
    ],
)
def test_crafted_array_states_are_refused(state, match):
    dtype = crafted_dtype("f8", (3, "<", None, None, None, -1, -1, 0))
    state = tuple(dtype if v == "DT" else v for v in state)
    with pytest.raises(UnsafePickleError, match=match):
        load_penn_pickle(array_pickle(state))


@pytest.mark.parametrize(
    "payload, match",
    [
        (b"\x80\x02cnumpy\nndarray\nK\x01\x85R.", "only be named as the type argument"),  # ndarray(1) with a buffer
        (b"\x80\x02cnumpy.core.multiarray\n_reconstruct\ncnumpy\ndtype\nK\x00\x85U\x01b\x87R.", "only rebuild numpy"),
        (b"\x80\x02cnumpy\ndtype\n)\x81.", "NEWOBJ"),  # NEWOBJ would skip the checks of __init__
        (b"\x80\x02cnumpy\ndtype\n}U\x04nameU\x01xsb.", "AttributeError"),  # BUILD on a stand-in: no attributes
        (b"\x80\x02ccollections\ndefaultdict\ncnumpy\ndtype\n\x85R.", "factory is not dict"),
        (b"\x80\x02cnumpy\ndtype\n.", "not data the Penn files hold"),  # the stand-in itself as the result
        (b"\x80\x02]q\x00h\x00a.", "contains itself"),
        (b"\x80\x02" + b"]" * 200 + b"a" * 199 + b".", "nested deeper than 100"),
        (b"\x80\x02K\x01", "exhausted before seeing STOP"),  # truncated
        (b"\x80\x04\x8e\x00\x00\x00\x00\x00\x00\x00\x01.", "not a valid pickle"),  # 2**56 bytes declared, none given
        (b"\x80\x02h\x07.", "not a valid pickle"),  # BINGET of nothing
        (b"\x80\x02\x82\x01.", "not a valid pickle"),  # an unregistered extension code
    ],
)
def test_malformed_streams_give_one_documented_error(payload, match):
    with pytest.raises(pickle.UnpicklingError, match=match) as err:
        load_penn_pickle(payload)
    assert str(err.value).startswith("<bytes>: ")


def test_a_plain_dtype_alone_loads_as_that_dtype():
    assert load_penn_pickle(b"\x80\x02cnumpy\ndtype\nU\x02f8K\x00K\x01\x87R.") == np.dtype("f8")


def test_oversized_files_are_refused_before_reading(tmp_path, monkeypatch):
    from hapticlearn.datasets import _safe_pickle

    path = tmp_path / "big.pkl"
    path.write_bytes(b"\x80\x02N." + b"\x00" * 100)
    monkeypatch.setattr(_safe_pickle, "MAX_PICKLE_BYTES", 50)
    with pytest.raises(pickle.UnpicklingError, match=f"{re.escape(str(path))}: 104 bytes is larger than the 50"):
        load_penn_pickle(path)


def _sha256sums(folder) -> dict[str, str]:
    sums = {}
    for line in (folder / "SHA256SUMS").read_text().splitlines():
        digest, _, rel = line.partition("  ")
        sums[rel.strip().lstrip("*")] = digest
    return sums


def test_every_real_pickle_loads_bit_identically_to_numpys_own_unpickling(shared_datasets):
    """All 100 Penn files: same containers, keys, dtypes, shapes, flags and bytes as a plain ``pickle.load``
    (run here only on files whose sha256 matches the checked list)."""
    import hashlib

    folder = shared_datasets / PHAC2
    sums = _sha256sums(folder)
    files = [rel for rel in get_dataset_info(PHAC2).files if rel.endswith(".pkl")]
    assert len(files) == 100
    for rel in files:
        data = (folder / rel).read_bytes()
        assert hashlib.sha256(data).hexdigest() == sums[rel], rel
        ours, theirs = load_penn_pickle(folder / rel), pickle.loads(data, encoding="latin1")
        assert type(ours) is type(theirs) is collections.defaultdict and sorted(ours) == ["test", "train"], rel
        for split in ("train", "test"):
            assert list(ours[split]) == list(theirs[split]), rel
            for key, want in theirs[split].items():
                got = ours[split][key]
                assert type(got) is np.ndarray and got.dtype == want.dtype and got.shape == want.shape, (rel, key)
                assert got.strides == want.strides and got.tobytes() == want.tobytes(), (rel, key)
