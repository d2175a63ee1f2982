"""A restricted unpickler for the Penn PHAC-2 feature pickles (Python 2, protocol 2).

Unpickling calls whatever callable a pickle names, so an ordinary ``pickle.load`` of a file from
the internet can run arbitrary code. :func:`load_penn_pickle` admits exactly the five globals the
dataset's PROVENANCE lists (found there by a static scan of every ``GLOBAL`` opcode of all 100
files) and refuses any other with :class:`UnsafePickleError`, before the global is even imported.

Admitting ``numpy.dtype`` and ``numpy.ndarray`` as numpy itself would is not safe either: a dtype
*state* can declare an object field backed by bytes from the file (dereferenced as a pointer on
element access) or a field offset past the item size. So none of numpy's own reconstruction code
ever sees the file's values: ``numpy.dtype`` builds only the plain dtypes of :data:`PLAIN_DTYPES`
and accepts only the state numpy itself writes for them, and each array is rebuilt from its raw
bytes (length checked against shape × item size) with that dtype.

Every failure is a :class:`pickle.UnpicklingError` naming the source (:class:`UnsafePickleError`
where the file asks for something outside the allow-list); nothing else escapes.
"""

from __future__ import annotations

import collections
import io
import math
import os
import pickle
import pickletools
import re
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "ALLOWED_GLOBALS",
    "MAX_PICKLE_BYTES",
    "PLAIN_DTYPES",
    "RestrictedUnpickler",
    "UnsafePickleError",
    "load_penn_pickle",
]

#: Largest file read (the Penn files are 10-60 KB each); larger input is refused before it is parsed.
MAX_PICKLE_BYTES = 64 * 2**20
#: The dtypes an array may have: booleans, integers, floats, and fixed-size bytes/str (``S<k>``, ``U<k>``).
#: The Penn files use ``i8``, ``f8`` and ``S<k>``.
PLAIN_DTYPES = re.compile(r"(b1|[iu][1248]|f[248]|[SU][1-9][0-9]{0,5})")
_MAX_NDIM = 32
_MAX_DEPTH = 100


class UnsafePickleError(pickle.UnpicklingError):
    """A pickle asked for a global (a class or function) outside the allow-list, or gave numpy a state outside
    the plain ones; nothing was run."""


class _StandIn:
    """What an allowed global stands for while unpickling: a callable with no attributes to set (no ``__dict__``,
    not a class), so that neither ``BUILD`` nor ``NEWOBJ`` can change or bypass it."""

    __slots__ = ()
    name = ""

    def __call__(self, *args: Any) -> Any:
        raise UnsafePickleError(f"{self.name} may only be named as the type argument of _reconstruct")

    def __repr__(self) -> str:
        return self.name


class _NdarrayType(_StandIn):
    __slots__ = ()
    name = "numpy.ndarray"


class _DtypeFactory(_StandIn):
    __slots__ = ()
    name = "numpy.dtype"

    def __call__(self, *args: Any) -> _PendingDtype:
        return _PendingDtype(*args)


class _ReconstructFactory(_StandIn):
    __slots__ = ()
    name = "numpy.core.multiarray._reconstruct"

    def __call__(self, *args: Any) -> _PendingArray:
        return _PendingArray(*args)


_NDARRAY = _NdarrayType()


class _PendingDtype:
    """What ``numpy.dtype(spec, align, copy)`` gives while unpickling: a plain dtype, checked against its state."""

    __slots__ = ("dtype", "built")

    def __init__(self, spec: Any, align: Any = False, copy: Any = True) -> None:
        if isinstance(spec, bytes):
            spec = spec.decode("latin1")
        if not isinstance(spec, str) or not PLAIN_DTYPES.fullmatch(spec.lstrip("<>|=")):
            raise UnsafePickleError(f"dtype {spec!r} is not one of the plain dtypes allowed ({PLAIN_DTYPES.pattern})")
        if align not in (0, 1) or copy not in (0, 1):
            raise UnsafePickleError(f"dtype {spec!r}: align={align!r}, copy={copy!r} must be 0/1")
        self.dtype = np.dtype(spec)
        self.built = False

    def __repr__(self) -> str:
        return f"dtype({self.dtype.str!r})"

    def __setstate__(self, state: Any) -> None:
        if self.built:
            raise UnsafePickleError(f"dtype {self.dtype.str}: its state is given twice")
        if not isinstance(state, tuple) or len(state) != 8 or not isinstance(state[1], str):
            raise UnsafePickleError(f"dtype {self.dtype.str}: state {_short(state)} is not a plain dtype's state")
        endian = state[1]
        dtype = self.dtype.newbyteorder(endian) if endian in ("<", ">") else self.dtype
        expected = dtype.__reduce__()[2]
        if endian not in ("<", ">", "|") or not _same_ints(state, expected):
            raise UnsafePickleError(
                f"dtype {self.dtype.str}: state {_short(state)} is not the plain state {expected} (no fields, "
                "subarrays, object references or offsets are allowed)"
            )
        self.dtype = dtype
        self.built = True


class _PendingArray:
    """What ``_reconstruct(ndarray, shape, typecode)`` gives: an array rebuilt from its state's raw bytes."""

    __slots__ = ("array",)

    def __init__(self, subtype: Any, shape: Any = (0,), typecode: Any = b"b") -> None:
        if subtype is not _NDARRAY:
            raise UnsafePickleError(f"_reconstruct may only rebuild numpy.ndarray, not {_short(subtype)}")
        self.array: np.ndarray | None = None

    def __repr__(self) -> str:
        return "array(...)"

    def __setstate__(self, state: Any) -> None:
        if self.array is not None:
            raise UnsafePickleError("an array's state is given twice")
        if not isinstance(state, tuple) or len(state) != 5 or state[0] != 1 or type(state[0]) is not int:
            raise UnsafePickleError(f"array state {_short(state)} is not (1, shape, dtype, is_fortran, data)")
        _, shape, pending, fortran, raw = state
        if not isinstance(pending, _PendingDtype):
            raise UnsafePickleError(f"array state: {_short(pending)} is not a numpy.dtype")
        if not isinstance(shape, tuple) or len(shape) > _MAX_NDIM or not all(
            type(n) is int and n >= 0 for n in shape
        ):
            raise UnsafePickleError(f"array state: shape {_short(shape)} is not a tuple of at most {_MAX_NDIM} "
                                    "integers >= 0")
        if type(fortran) not in (bool, int) or fortran not in (0, 1):
            raise UnsafePickleError(f"array state: is_fortran {_short(fortran)} is not a boolean")
        if isinstance(raw, str):
            try:
                raw = raw.encode("latin1")  # a Python 2 str read with encoding='latin1'
            except UnicodeEncodeError:
                raise UnsafePickleError("array state: data is text with characters beyond latin-1") from None
        if not isinstance(raw, bytes):
            raise UnsafePickleError(f"array state: data is {type(raw).__name__}, not bytes (object arrays are refused)")
        dtype = pending.dtype
        expected = math.prod(shape) * dtype.itemsize
        if len(raw) != expected:
            raise UnsafePickleError(f"array state: {len(raw)} bytes of data for shape {shape} of {dtype.str} "
                                    f"({expected} bytes expected)")
        order = "F" if fortran else "C"
        flat = np.frombuffer(raw, dtype=dtype) if raw else np.empty(0, dtype=dtype)
        self.array = flat.reshape(shape, order=order).copy(order=order)


def _short(value: Any, limit: int = 120) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _same_ints(state: tuple, expected: tuple) -> bool:
    """``state == expected`` with ints compared exactly (no ``True`` for ``1``, no ``1.0``)."""
    return len(state) == len(expected) and all(
        type(a) is type(b) and a == b if not isinstance(b, str) else a == b for a, b in zip(state, expected)
    )


#: ``(module, name)`` as written in the pickle -> what it stands for while unpickling. Nothing else loads.
ALLOWED_GLOBALS: dict[tuple[str, str], Any] = {
    ("collections", "defaultdict"): collections.defaultdict,
    ("__builtin__", "dict"): dict,
    ("numpy.core.multiarray", "_reconstruct"): _ReconstructFactory(),
    ("numpy", "ndarray"): _NDARRAY,
    ("numpy", "dtype"): _DtypeFactory(),
}
_LEAVES = (str, bytes, int, float, bool, type(None))


class RestrictedUnpickler(pickle.Unpickler):
    """An unpickler whose ``find_class`` admits only :data:`ALLOWED_GLOBALS`.

    Names are matched exactly as written in the file (no Python 2 -> 3 renaming is applied before
    the check), and persistent ids are refused. Arrays and dtypes come out as stand-ins; use
    :func:`load_penn_pickle`, which checks the whole stream first and replaces them by real arrays.
    """

    def __init__(self, file: io.BufferedIOBase, *, source: str = "<pickle>") -> None:
        super().__init__(file, encoding="latin1")
        self.source = source

    def find_class(self, module: str, name: str) -> Any:
        try:
            return ALLOWED_GLOBALS[(module, name)]
        except KeyError:
            allowed = ", ".join(f"{m}.{n}" for m, n in ALLOWED_GLOBALS)
            raise UnsafePickleError(
                f"{self.source}: refusing to load global {module}.{name}: only {allowed} are allowed "
                "in the Penn feature pickles. The file is not one of the published files (run "
                "`hapticlearn datasets verify phac2-penn-bolt-features`); nothing in it was executed."
            ) from None

    def persistent_load(self, pid: Any) -> Any:
        raise UnsafePickleError(f"{self.source}: refusing a persistent id {pid!r}; nothing in it was executed")


def _check_stream(data: bytes, source: str) -> None:
    """Parse every opcode first (executing nothing), so that a declared length beyond the data is caught
    before the unpickler allocates it."""
    try:
        for _ in pickletools.genops(data):  # stops at STOP; raises ValueError where the data ends first
            pass
    except ValueError as err:
        raise pickle.UnpicklingError(f"{source}: not a valid pickle: {err}") from None


def _materialise(obj: Any, source: str) -> Any:
    """``obj`` with every array stand-in replaced by its array; refuses what the Penn files never hold."""
    done: dict[int, Any] = {}
    active: set[int] = set()

    def walk(value: Any, where: str, depth: int) -> Any:
        kind = type(value)
        if kind in _LEAVES:
            return value
        if kind is _PendingArray:
            if value.array is None:
                raise UnsafePickleError(f"{source}: {where}: an array without its data (no state given)")
            return value.array
        if kind is _PendingDtype:
            return value.dtype
        if depth > _MAX_DEPTH:
            raise UnsafePickleError(f"{source}: {where}: nested deeper than {_MAX_DEPTH} levels")
        if id(value) in done:
            return done[id(value)]
        if id(value) in active:
            raise UnsafePickleError(f"{source}: {where}: a container that contains itself")
        active.add(id(value))
        if kind is tuple:
            out: Any = tuple(walk(v, f"{where}[{i}]", depth + 1) for i, v in enumerate(value))
        elif kind is list:
            value[:] = [walk(v, f"{where}[{i}]", depth + 1) for i, v in enumerate(value)]
            out = value
        elif kind in (dict, collections.defaultdict):
            if kind is collections.defaultdict and value.default_factory not in (None, dict):
                raise UnsafePickleError(f"{source}: {where}: a defaultdict whose factory is not dict")
            items = [(_key(k, f"{where} key", source), v) for k, v in value.items()]
            for k, v in items:
                value[k] = walk(v, f"{where}[{k!r}]", depth + 1)
            out = value
        elif kind in (set, frozenset):
            for v in value:
                _key(v, f"{where} element", source)
            out = value
        else:
            raise UnsafePickleError(f"{source}: {where}: a {_short(value)} is not data the Penn files hold")
        active.discard(id(value))
        done[id(value)] = out
        return out

    return walk(obj, "the pickle", 0)


def _key(key: Any, where: str, source: str) -> Any:
    """A dict key or set element: a plain value or a tuple of them."""
    if type(key) in _LEAVES:
        return key
    if type(key) is tuple:
        for part in key:
            _key(part, where, source)
        return key
    raise UnsafePickleError(f"{source}: {where}: a {_short(key)} cannot be a key")


def load_penn_pickle(source: str | os.PathLike | bytes) -> Any:
    """Unpickle a Penn feature file (a path, or the bytes of one) with :class:`RestrictedUnpickler`.

    Returns plain containers, numbers, strings and numpy arrays of :data:`PLAIN_DTYPES`; raises
    :class:`pickle.UnpicklingError` (:class:`UnsafePickleError` for a refused global or state) naming the file.
    """
    if isinstance(source, bytes):
        data, name = source, "<bytes>"
    else:
        path = Path(source)
        name = str(path)
        size = path.stat().st_size
        if size > MAX_PICKLE_BYTES:
            raise pickle.UnpicklingError(f"{name}: {size} bytes is larger than the {MAX_PICKLE_BYTES} allowed")
        data = path.read_bytes()
    if len(data) > MAX_PICKLE_BYTES:
        raise pickle.UnpicklingError(f"{name}: {len(data)} bytes is larger than the {MAX_PICKLE_BYTES} allowed")
    _check_stream(data, name)
    try:
        obj = RestrictedUnpickler(io.BytesIO(data), source=name).load()
    except UnsafePickleError as err:
        message = str(err)
        raise UnsafePickleError(message if message.startswith(name) else f"{name}: {message}") from None
    except pickle.UnpicklingError as err:
        raise pickle.UnpicklingError(f"{name}: not a valid pickle: {err}") from None
    except (EOFError, ValueError, TypeError, KeyError, IndexError, AttributeError, OverflowError, MemoryError,
            RecursionError, UnicodeError) as err:  # what the C unpickler raises for malformed opcodes
        raise pickle.UnpicklingError(f"{name}: not a valid pickle: {type(err).__name__}: {_short(str(err))}") from None
    return _materialise(obj, name)
