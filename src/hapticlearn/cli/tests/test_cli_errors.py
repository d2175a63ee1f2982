"""``cli._errors.describe``: each kind of exception becomes one meaningful line and its exit code."""

from __future__ import annotations

import errno

import pytest
import yaml

from hapticlearn.cli._errors import EXIT_INTERNAL, EXIT_USER, describe
from hapticlearn.datasets import UnsafePickleError
from hapticlearn.io import FormatError


def _yaml_error():
    try:
        yaml.safe_load("a: [1\nb: 2\n")
    except yaml.YAMLError as err:
        return err
    raise AssertionError("no YAML error")


@pytest.mark.parametrize(
    "err, message, code",
    [
        (PermissionError(errno.EACCES, "Permission denied", "/proc/x.h5"), "/proc/x.h5: Permission denied", EXIT_USER),
        (FileNotFoundError(errno.ENOENT, "No such file or directory", "a.h5", None, "b.h5"),
         "a.h5 -> b.h5: No such file or directory", EXIT_USER),
        (FileExistsError("out.h5 exists; pass --overwrite"), "out.h5 exists; pass --overwrite", EXIT_USER),
        (OSError(28), "No space left on device (errno 28)", EXIT_USER),  # not "error: 28"
        (UnicodeDecodeError("utf-8", b"ab\xff", 2, 3, "invalid start"),
         "cannot decode utf-8 text at byte 2 (0xff): invalid start", EXIT_USER),
        (FormatError("x.h5: group 'arrays'\nmissing"), "x.h5: group 'arrays' missing", EXIT_USER),
        (UnsafePickleError("f.pkl: refusing to load global os.system"), "f.pkl: refusing to load global os.system",
         EXIT_USER),
        (ValueError(""), "ValueError", EXIT_USER),
        (ModuleNotFoundError("No module named 'onnx'"), "No module named 'onnx' (an optional extra is not installed?)",
         EXIT_USER),
        (MemoryError(), "out of memory: the input asks for more than this machine has", EXIT_USER),
        (KeyError("X"), "internal error: KeyError: 'X' (run with --debug for the traceback)", EXIT_INTERNAL),
        (ZeroDivisionError(), "internal error: ZeroDivisionError (run with --debug for the traceback)", EXIT_INTERNAL),
    ],
)
def test_each_exception_is_one_line_with_its_exit_code(err, message, code):
    assert describe(err) == (message, code)


def test_yaml_errors_give_line_and_column():
    message, code = describe(_yaml_error())
    assert code == EXIT_USER and "\n" not in message
    assert message.startswith("<unicode string>:2:2: not valid YAML: while parsing a flow sequence")
