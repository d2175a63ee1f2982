"""Fuzzing the restricted unpickler with generated pickles (``pytest -m fuzz``).

Six generators, each a hypothesis strategy giving ``(bytes, expectation)``:

* ``valid``: Penn-style structures (defaultdicts, dicts, lists, tuples, numbers, text, arrays of plain dtypes in
  C or Fortran order) written with protocols 0-2: must load equal to what was written;
* ``forbidden``: a global outside the allow-list (dangerous ones, near misses, random names) named by ``GLOBAL``,
  ``STACK_GLOBAL`` or ``INST`` and called with a command that would create a marker file: must be refused with
  :class:`UnsafePickleError`, and the marker never appears;
* ``dtype_state``: ``numpy.dtype`` given a spec and a state (plain, or with fields, object flags, offsets, item
  sizes, subarrays, metadata...) then used for an array of the file's bytes: must be refused unless plain;
* ``array_state``: an array state with a wrong version, shape, order flag, data type or data length: refused unless
  consistent;
* ``truncated``: a valid pickle cut short: must be refused;
* ``mutated``: a valid pickle with a few bytes replaced, inserted or deleted: either refused or loaded as plain data.

Outcomes: a *documented error* (:class:`pickle.UnpicklingError`, the only exception :func:`load_penn_pickle`
promises), an *undocumented exception* (anything else), a *silent acceptance* (a case that must be refused
loaded, a valid case loaded wrong, or a result holding anything but plain data) or a *crash* (the process died or
hung). Goals: 0 of the last three. The ``fast`` profile (default, in ``make test``) runs 60 cases per generator
(360 in all) in-process; ``HAPTICLEARN_FUZZ_PROFILE=long`` (``make fuzz``) runs 2,000 per generator (12,000 in
all), each
loaded in a worker subprocess so that a segfault is counted, and prints the counts.
"""

from __future__ import annotations

import collections
import hashlib
import json
import os
import pickle
import selectors
import struct
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from hapticlearn.datasets._safe_pickle import ALLOWED_GLOBALS, PLAIN_DTYPES, UnsafePickleError, load_penn_pickle
from hapticlearn.datasets.tests._penn_pickles import array_pickle, crafted_dtype, penn_dumps

PROFILE = os.environ.get("HAPTICLEARN_FUZZ_PROFILE", "fast")
CASES = {"fast": 60, "long": 2000}
GENERATORS = ("valid", "forbidden", "dtype_state", "array_state", "truncated", "mutated")
PLAIN_SPECS = ("f8", "i8", "S32", "S5", "b1", "u1", "i2", "u4", "f4", "f2", "U3")
CASE_TIMEOUT_S = 20.0


# -- comparing loads (the pickles are written by _penn_pickles.py, shared with test_datasets_safe_pickle.py) -----------
def canonical(obj) -> str:
    """A digest of ``obj``'s types, keys, dtypes, shapes, orders and bytes (what 'loaded equal' means)."""

    def text(v) -> str:
        if isinstance(v, np.ndarray):
            order = "F" if v.flags.f_contiguous and not v.flags.c_contiguous else "C"
            return f"array({v.dtype.str},{v.shape},{order},{hashlib.sha256(v.tobytes(order='A')).hexdigest()})"
        if isinstance(v, dict):
            factory = getattr(v, "default_factory", None)
            inner = ",".join(f"{text(k)}:{text(x)}" for k, x in v.items())
            return f"{type(v).__name__}[{getattr(factory, '__name__', factory)}]{{{inner}}}"
        if isinstance(v, (list, tuple)):
            return f"{type(v).__name__}({','.join(text(x) for x in v)})"
        return f"{type(v).__name__}:{v!r}"

    return hashlib.sha256(text(obj).encode()).hexdigest()


def plain_data_problem(obj, depth: int = 0) -> str | None:
    """What in a loaded result is not plain data (every array element is read, so a bad pointer would crash)."""
    if depth > 200:
        return "nested beyond 200 levels"
    if isinstance(obj, np.ndarray):
        if type(obj) is not np.ndarray or obj.dtype.fields is not None or obj.dtype.hasobject:
            return f"array of {obj.dtype!r}"
        if obj.dtype.kind not in "biufSU" or obj.dtype.subdtype is not None:
            return f"array of kind {obj.dtype.kind}"
        obj.tolist()
        return None
    if isinstance(obj, np.dtype):
        return None if obj.fields is None and not obj.hasobject else f"dtype {obj!r}"
    if type(obj) in (dict, collections.defaultdict):
        if type(obj) is collections.defaultdict and obj.default_factory not in (None, dict):
            return f"defaultdict factory {obj.default_factory!r}"
        return next(
            (p for k, v in obj.items() for p in (plain_data_problem(k, depth + 1), plain_data_problem(v, depth + 1))
             if p), None)
    if type(obj) in (list, tuple, set, frozenset):
        return next((p for v in obj if (p := plain_data_problem(v, depth + 1))), None)
    if type(obj) in (str, bytes, int, float, bool, type(None)):
        return None
    return f"a {type(obj).__name__}"


def outcome_of(data: bytes) -> dict:
    """Load ``data`` and classify what happened (run in-process, or in the worker)."""
    try:
        obj = load_penn_pickle(data)
    except UnsafePickleError:
        return {"outcome": "refused-unsafe"}
    except pickle.UnpicklingError:
        return {"outcome": "refused-malformed"}
    except Exception as err:  # this is what the harness counts
        return {"outcome": "undocumented", "detail": f"{type(err).__name__}: {err}"[:300]}
    problem = plain_data_problem(obj)
    if problem:
        return {"outcome": "not-plain", "detail": problem}
    return {"outcome": "loaded", "digest": canonical(obj)}


# -- the generators ----------------------------------------------------------------------------------------------
def _strategies(marker: str):
    from hypothesis import strategies as st
    from hypothesis.extra import numpy as hnp

    arrays = st.builds(
        lambda a, fortran: np.asfortranarray(a) if fortran and a.ndim > 1 else a,
        hnp.arrays(
            st.sampled_from(["<f8", "<i8", "S32", "|S5", "|b1", "|u1", "<u2", ">f4", "<U3", ">i8"]),
            hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4),
        ),
        st.booleans(),
    )
    leaves = arrays | st.integers() | st.floats() | st.text(max_size=8) | st.booleans() | st.none()
    keys = st.text(max_size=6) | st.integers(-5, 5)

    def defaultdict_of(d):
        out = collections.defaultdict(dict)
        out.update(d)
        return out

    structures = st.recursive(
        leaves,
        lambda inner: st.lists(inner, max_size=4)
        | st.lists(inner, max_size=3).map(tuple)
        | st.dictionaries(keys, inner, max_size=4)
        | st.dictionaries(st.text(max_size=6), inner, max_size=4).map(defaultdict_of),
        max_leaves=8,
    )
    valid = st.builds(lambda obj, protocol: (penn_dumps(obj, protocol), obj), structures, st.sampled_from([0, 1, 2]))

    dangerous = [
        ("os", "system"), ("posix", "system"), ("nt", "system"), ("builtins", "eval"), ("__builtin__", "eval"),
        ("builtins", "exec"), ("__builtin__", "execfile"), ("builtins", "open"), ("builtins", "getattr"),
        ("builtins", "__import__"), ("subprocess", "Popen"), ("subprocess", "call"), ("subprocess", "check_output"),
        ("pickle", "loads"), ("_pickle", "loads"), ("marshal", "loads"), ("types", "FunctionType"),
        ("types", "CodeType"), ("numpy", "load"), ("numpy", "loadtxt"), ("numpy.core.multiarray", "scalar"),
        ("numpy._core.multiarray", "_reconstruct"), ("numpy.lib.npyio", "load"), ("numpy", "frombuffer"),
        ("numpy.core.numeric", "_frombuffer"), ("numpy._core.numeric", "_frombuffer"), ("numpy", "fromfile"),
        ("builtins", "dict"), ("collections", "OrderedDict"), ("collections", "namedtuple"), ("_codecs", "encode"),
        ("copyreg", "_reconstructor"), ("copy_reg", "_reconstructor"), ("operator", "attrgetter"),
        ("operator", "methodcaller"), ("functools", "partial"), ("shutil", "rmtree"), ("webbrowser", "open"),
        ("ctypes", "CDLL"), ("importlib", "import_module"), ("runpy", "run_path"), ("code", "interact"),
        ("pty", "spawn"), ("socket", "create_connection"), ("sys", "exit"), ("torch", "load"),
        ("sklearn.pipeline", "Pipeline"), ("hmm_chain", "HMMChain"), ("numpy.random", "__RandomState_ctor"),
        ("numpy", "Dtype"), ("Numpy", "dtype"), ("numpy ", "dtype"), ("numpy.core", "multiarray._reconstruct"),
        ("collections", "defaultdict.__init__"), ("numpy", "dtype.__setstate__"), ("numpy", "ndarray.__new__"),
    ]
    ident = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,12}(\.[A-Za-z_][A-Za-z0-9_]{0,12}){0,2}", fullmatch=True)
    names = (st.sampled_from(dangerous) | st.tuples(ident, ident)).filter(lambda mn: mn not in ALLOWED_GLOBALS)
    command = f"touch {marker}"

    def forbidden_case(module_name, form, wrap):
        module, name = module_name
        arg = b"X" + struct.pack("<I", len(command)) + command.encode()
        if form == "GLOBAL":
            call = b"c" + f"{module}\n{name}\n".encode() + arg + b"\x85R"
        elif form == "STACK_GLOBAL":
            m, n = module.encode(), name.encode()
            call = b"\x8c" + bytes([len(m)]) + m + b"\x8c" + bytes([len(n)]) + n + b"\x93" + arg + b"\x85R"
        else:  # INST: the class is called with the arguments after the mark
            call = b"(" + arg + b"i" + f"{module}\n{name}\n".encode()
        head = b"\x80\x04" if form == "STACK_GLOBAL" else b"\x80\x02"
        body = b"}X\x01\x00\x00\x00a" + call + b"s" if wrap else call
        return head + body + b".", "refuse-unsafe"

    forbidden = st.builds(forbidden_case, names, st.sampled_from(["GLOBAL", "STACK_GLOBAL", "INST"]), st.booleans())

    def plain_state(spec, endian):
        dtype = np.dtype(spec)
        return (dtype.newbyteorder(endian) if endian in "<>" else dtype).__reduce__()[2]

    odd_values = st.sampled_from([
        -1, 0, 1, 2, 3, 4, 8, 16, 63, 1000, 2**31 - 1, 2**63, -(2**40), None, "<", ">", "|", "=", "x", 1.0, True,
        ("a",), ("a", "b"), {}, {"a": (np.dtype("O"), 0)}, {"a": (np.dtype("f8"), 10**6)},
        {"a": (np.dtype("<f8"), 0), "b": (np.dtype("<i8"), 4)}, (np.dtype("f8"), (2,)), (np.dtype("O"), (1,)),
        {"a": (np.dtype("f8"), -8)}, {"a": ("f8", 0)}, b"<",
    ])

    def dtype_case(spec, endian, how, index, value, extra, count, raw_fill):
        plain = bool(PLAIN_DTYPES.fullmatch(spec.lstrip("<>|=")))
        state = plain_state(spec, endian) if plain else (3, endian, None, None, None, -1, -1, 0)
        if how == "mutate":
            state = state[:index] + (value,) + state[index + 1 :]
        elif how == "extend":
            state = (4, *state[1:], extra)
        elif how == "shorten":
            state = state[:index]
        try:  # the item size the attacker's data is laid out for
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                itemsize = min(np.dtype(spec).itemsize, 64) or 8
        except (TypeError, ValueError):
            itemsize = 8
        raw = (raw_fill * (count * itemsize))[: count * itemsize]
        data = array_pickle((1, (count,), crafted_dtype(spec, state), False, raw))
        given = state[1] if len(state) == 8 and state[1] in ("<", ">", "|") else None
        expected = plain_state(spec, given) if plain and given else None
        must_load = expected is not None and expected[1] == given and len(state) == len(expected) and all(
            type(a) is type(b) and a == b for a, b in zip(state, expected))
        return data, "load-any" if must_load else "refuse"

    specs = st.sampled_from([*PLAIN_SPECS, "O", "V8", "V16", "|V4", "M8[s]", "m8", "c16", "f8,i8", "U0", "S0",
                             "O8", "<f8", "=i8", "S1000000000", "a5", "f16", ""]) | st.text(max_size=6)
    dtype_state = st.builds(
        dtype_case, specs, st.sampled_from(["<", ">", "|"]), st.sampled_from(["plain", "mutate", "extend", "shorten"]),
        st.integers(0, 7), odd_values, odd_values, st.integers(0, 4),
        st.sampled_from(["A", "\x00", "\xff", "\x41\x41\x41\x41\x00\x00\x00\x00"]),
    )

    f8 = crafted_dtype("f8", plain_state("f8", "<"))

    def array_case(version, shape, fortran, raw, length, dtype_kind, fit):
        if fit and isinstance(shape, tuple) and all(type(n) is int and 0 <= n <= 8 for n in shape):
            raw = "A" * (int(np.prod(shape, dtype=np.int64)) * 8)  # data of the declared size
        dtype = {"f8": f8, "str": "f8", "int": 8, "global": np.ndarray, "none": None}[dtype_kind]
        state = (version, shape, dtype, fortran, raw)[:length] if length <= 5 else (version, shape, dtype, fortran,
                                                                                     raw, None)
        data = array_pickle(state)
        consistent = (
            length == 5 and type(version) is int and version == 1 and dtype_kind == "f8"
            and type(fortran) in (bool, int) and fortran in (0, 1)
            and isinstance(shape, tuple) and len(shape) <= 32 and all(type(n) is int and n >= 0 for n in shape)
            and isinstance(raw, (str, bytes)) and (not isinstance(raw, str) or max(map(ord, raw), default=0) < 256)
            and len(raw) == int(np.prod(shape, dtype=object)) * 8
        )
        return data, "load-any" if consistent else "refuse"

    dims = st.integers(-3, 6) | st.sampled_from([2**31, 2**62, 2**64, 1.0, None, "2"])
    shapes = st.lists(dims, max_size=4).map(tuple) | st.sampled_from([(1,) * 33, [2], 3, None, ((2,),)])
    raws = st.text(alphabet="A\x00\xff\u20ac", max_size=64) | st.sampled_from([b"A" * 16, ["A"], None, 8, ""])
    array_state = st.builds(
        array_case, st.sampled_from([1, 1, 1, 0, 2, True, "1", 1.0, None]), shapes,
        st.sampled_from([False, True, 0, 1, 2, None, "F"]), raws, st.sampled_from([5, 5, 5, 4, 6, 1]),
        st.sampled_from(["f8", "f8", "f8", "str", "int", "global", "none"]), st.booleans(),
    )

    truncated = valid.flatmap(lambda case: st.integers(0, len(case[0]) - 1).map(lambda n: (case[0][:n], "refuse")))

    def mutate(data, edits):
        out = bytearray(data)
        for where, kind, byte in edits:
            i = where % (len(out) + 1)
            if kind == "replace" and i < len(out):
                out[i] = byte
            elif kind == "insert":
                out.insert(i, byte)
            elif i < len(out):
                del out[i]
        return bytes(out), "any"

    edits = st.lists(st.tuples(st.integers(0, 10**6), st.sampled_from(["replace", "insert", "delete"]),
                               st.integers(0, 255)), min_size=1, max_size=8)
    mutated = st.builds(lambda case, e: mutate(case[0], e), valid, edits)
    return {
        "valid": valid.map(lambda case: (case[0], ("equal", canonical(case[1])))),
        "forbidden": forbidden, "dtype_state": dtype_state, "array_state": array_state,
        "truncated": truncated, "mutated": mutated,
    }


def verdict(expect, result: dict) -> str:
    """``documented error``, ``loaded``, ``undocumented exception``, ``silent acceptance`` or ``crash``."""
    outcome = result["outcome"]
    if outcome == "crash":
        return "crash"
    if outcome == "undocumented":
        return "undocumented exception"
    if outcome == "not-plain":
        return "silent acceptance"
    refused = outcome.startswith("refused")
    if isinstance(expect, tuple):  # ("equal", digest)
        return "loaded" if outcome == "loaded" and result["digest"] == expect[1] else "silent acceptance"
    if expect == "refuse-unsafe":
        return "documented error" if outcome == "refused-unsafe" else "silent acceptance"
    if expect == "refuse":
        return "documented error" if refused else "silent acceptance"
    return "documented error" if refused else "loaded"  # "load-any", "any": either, as long as it is plain data


# -- running cases in a worker process (long profile) ------------------------------------------------------------
def _worker_main() -> None:  # pragma: no cover - runs in the subprocess
    """Read length-prefixed pickles on stdin, write one JSON outcome per line on stdout."""
    stdin, stdout = sys.stdin.buffer, sys.stdout
    while True:
        head = stdin.read(4)
        if len(head) < 4:
            return
        data = stdin.read(struct.unpack("<I", head)[0])
        stdout.write(json.dumps(outcome_of(data)) + "\n")
        stdout.flush()


class _Worker:
    """One subprocess loading cases in turn; a death (segfault) or a hang is a crash and the worker restarts."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen | None = None

    def _start(self) -> subprocess.Popen:
        code = ("import runpy, sys; runpy.run_path(sys.argv[1], run_name='hapticlearn_fuzz_worker')"
                "['_worker_main']()")
        return subprocess.Popen([sys.executable, "-c", code, __file__], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL)

    def run(self, data: bytes) -> dict:
        if self.proc is None or self.proc.poll() is not None:
            self.proc = self._start()
        try:
            self.proc.stdin.write(struct.pack("<I", len(data)) + data)
            self.proc.stdin.flush()
        except BrokenPipeError:
            return self._crashed("worker died before reading")
        sel = selectors.DefaultSelector()
        sel.register(self.proc.stdout, selectors.EVENT_READ)
        ready = sel.select(timeout=CASE_TIMEOUT_S)
        sel.close()
        line = self.proc.stdout.readline() if ready else b""
        if not line:
            return self._crashed("no answer" if ready else f"hung > {CASE_TIMEOUT_S:g} s")
        return json.loads(line)

    def _crashed(self, why: str) -> dict:
        self.proc.kill()
        code = self.proc.wait()
        self.proc = None
        return {"outcome": "crash", "detail": f"{why} (exit {code})"}

    def close(self) -> None:
        if self.proc is not None:
            self.proc.stdin.close()
            self.proc.wait(timeout=30)


# -- the test ----------------------------------------------------------------------------------------------------
@pytest.mark.fuzz
@pytest.mark.parametrize("generator", GENERATORS)
def test_fuzz_restricted_unpickler(generator, tmp_path):
    pytest.importorskip("hypothesis")
    from hypothesis import HealthCheck, given, settings

    marker = tmp_path / "pwned"
    strategy = _strategies(str(marker))[generator]
    n_cases = CASES.get(PROFILE)
    assert n_cases is not None, f"HAPTICLEARN_FUZZ_PROFILE={PROFILE!r}: use one of {sorted(CASES)}"
    worker = _Worker() if PROFILE == "long" else None
    counts: collections.Counter[str] = collections.Counter()
    bad: list[str] = []

    @settings(max_examples=n_cases, derandomize=True, database=None, deadline=None, print_blob=False,
              suppress_health_check=list(HealthCheck))
    @given(case=strategy)
    def run(case):
        data, expect = case
        result = worker.run(data) if worker is not None else outcome_of(data)
        result = verdict(expect, result), result
        counts[result[0]] += 1
        if result[0] in ("undocumented exception", "silent acceptance", "crash") and len(bad) < 5:
            bad.append(f"{result[0]}: {result[1]} for {data[:200]!r} (expected {expect})")

    try:
        run()
    finally:
        if worker is not None:
            worker.close()
    total = sum(counts.values())
    print(f"\n[fuzz:{PROFILE}] pickle/{generator}: {total} cases: " + ", ".join(
        f"{counts[k]} {k}" for k in ("documented error", "loaded", "undocumented exception", "silent acceptance",
                                     "crash")))
    assert not marker.exists(), "a generated pickle ran code"
    assert total >= n_cases
    assert not bad, "\n".join(bad)
    if generator in ("forbidden", "truncated"):
        assert counts["documented error"] == total
    if generator == "valid":
        assert counts["loaded"] == total


def test_the_harness_tells_outcomes_apart():
    """The classifier behind the fuzz counts: each verdict on an input known to give it."""
    good = collections.defaultdict(dict, train={"x": np.arange(3.0)})
    data = penn_dumps(good)
    assert verdict(("equal", canonical(good)), outcome_of(data)) == "loaded"
    assert verdict(("equal", canonical({"x": 1})), outcome_of(data)) == "silent acceptance"
    assert verdict("refuse", outcome_of(data)) == "silent acceptance"
    assert verdict("refuse", outcome_of(data[:-1])) == "documented error"
    assert verdict("refuse-unsafe", outcome_of(data[:-1])) == "silent acceptance"  # malformed is not "unsafe"
    assert verdict("refuse-unsafe", outcome_of(b"\x80\x02cos\nsystem\n.")) == "documented error"
    assert verdict("any", {"outcome": "undocumented", "detail": "x"}) == "undocumented exception"
    assert plain_data_problem(np.zeros(2, dtype=[("a", "f8")])) == "array of dtype([('a', '<f8')])"
    assert plain_data_problem({"k": [np.zeros(1, dtype=object)]}) == "array of dtype('O')"
    assert plain_data_problem(collections.defaultdict(list)) is not None
    assert plain_data_problem(Path(".")) == "a PosixPath"


def test_the_worker_counts_a_segfault_as_a_crash(monkeypatch):
    """A worker that dies by a signal mid-case is reported as a crash, and the next case gets a fresh worker."""
    worker = _Worker()
    monkeypatch.setattr(worker, "_start", lambda: subprocess.Popen(
        [sys.executable, "-c", "import os, signal, sys; sys.stdin.buffer.read(4); os.kill(os.getpid(), 11)"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL))
    result = worker.run(b"\x80\x02N.")
    assert result["outcome"] == "crash" and "exit -11" in result["detail"]
    monkeypatch.undo()
    assert worker.run(penn_dumps([1, "a"])) == {"outcome": "loaded", "digest": canonical([1, "a"])}
    worker.close()
