"""The terminal as a person meets it: bars on a TTY and never in a pipe, verbosity flags, the headline table.

The TTY test runs the real ``hapticlearn`` command under a pseudo-terminal (Python's ``pty``) and again with its
output piped, as a user and a script would.
"""

from __future__ import annotations

import io
import json
import logging
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rich.console import Console
from sklearn.dummy import DummyClassifier
from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.cli._simulate import Difficulty, Preset, Size
from hapticlearn.cli._util import headline_table, print_results, results_rows
from hapticlearn.evaluation import Evaluation, Task, TaskData
from hapticlearn.model_selection import LeaveOneObjectOut
from hapticlearn.utils import _logging
from hapticlearn.utils._logging import logger, progress, progress_bar, set_log_level, status, stop_bars

pty = pytest.importorskip("pty", reason="pseudo-terminals are POSIX only")
runner = CliRunner()


@pytest.fixture(autouse=True)
def _restore_level():
    level = logger.level
    yield
    logger.setLevel(level)


class _FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


def _run_in_pty(args: list[str], env: dict[str, str]) -> tuple[int, str]:
    """Run ``python -m hapticlearn.cli ARGS`` with stdin, stdout and stderr on a pseudo-terminal; (code, output)."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "hapticlearn.cli", *args], stdin=slave, stdout=slave,
                            stderr=slave, env=env, close_fds=True)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return proc.wait(timeout=60), b"".join(chunks).decode(errors="replace")


def test_a_long_command_shows_a_bar_on_a_tty_and_none_when_piped(tmp_path):
    # verify walks the 1262 files of VT60: on an empty data home all are missing (exit 1), the bar still runs
    args = ["datasets", "verify", "vt60-visuotactile", "--data-home", str(tmp_path)]
    env = {**os.environ, "TERM": "xterm-256color", "COLUMNS": "120"}
    env.pop("HAPTICLEARN_PROGRESS", None)
    code, tty = _run_in_pty(args, env)
    assert code == 1 and "0 of 1262 files" in tty
    plain = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", tty)
    assert "verifying vt60-visuotactile" in plain and "━" in plain
    assert "1262/1262 100%" in plain  # the bar reached its end

    piped = subprocess.run([sys.executable, "-m", "hapticlearn.cli", *args], capture_output=True, text=True,
                           env=env, timeout=60)
    assert piped.returncode == 1 and "0 of 1262 files" in piped.stderr
    for stream in (piped.stdout, piped.stderr):
        assert "━" not in stream and "verifying" not in stream and "\x1b[" not in stream


def test_when_bars_show(monkeypatch):
    monkeypatch.delenv("HAPTICLEARN_PROGRESS", raising=False)
    monkeypatch.setattr(sys, "stderr", _FakeTTY())
    set_log_level("WARNING")  # the default: bars on, messages at WARNING
    assert _logging._show(None) and _logging._show(True) and not _logging._show(False)
    set_log_level("ERROR")  # -q
    assert not _logging._show(None) and _logging._show(True)
    set_log_level("INFO")
    monkeypatch.setenv("HAPTICLEARN_PROGRESS", "off")
    assert not _logging._show(None) and not _logging._show(True)
    monkeypatch.delenv("HAPTICLEARN_PROGRESS")
    monkeypatch.setattr(sys, "stderr", io.StringIO())  # piped: never, whatever is asked
    assert not _logging._show(None) and not _logging._show(True)
    with pytest.raises(ValueError, match="log level must be one of"):
        set_log_level("LOUD")


def test_bars_nest_on_one_display(monkeypatch):
    monkeypatch.delenv("HAPTICLEARN_PROGRESS", raising=False)
    monkeypatch.setattr(sys, "stderr", _FakeTTY())
    screen = io.StringIO()
    monkeypatch.setattr(_logging, "_console", Console(file=screen, force_terminal=True, width=100))
    seen = []
    for i in progress(range(2), desc="outer folds"):
        with status("fitting"):
            seen.extend((i, j) for j in progress(range(3), desc="inner epochs"))
    assert seen == [(i, j) for i in range(2) for j in range(3)]  # every item, in order, through three bars
    assert _logging._live is None  # the display is gone once the outer loop ends
    text = screen.getvalue()
    assert "outer folds" in text and "2/2 100%" in text
    with progress_bar("training epochs", total=3) as advance:  # a loop driven by a library's callbacks
        for _ in range(3):
            advance()
    assert "training epochs" in screen.getvalue() and "3/3 100%" in screen.getvalue()

    def doomed():
        folds = progress(range(5), desc="doomed")  # held by a local: the traceback's frame keeps it open
        for i in folds:
            if i == 2:
                raise ValueError("trial 2 is bad")

    try:
        doomed()
    except ValueError as err:
        kept = err  # its traceback keeps the loop's generator, and so its bar, alive
        assert _logging._live is not None
        stop_bars()  # what fail() does before the error message
    assert _logging._live is None
    with progress_bar("after the error", total=1) as advance:
        del kept  # the old generator closes now, while a new bar is up: it must leave the new one alone
        assert _logging._live is not None
        advance()
    assert _logging._live is None and "after the error" in screen.getvalue()

    monkeypatch.setattr(sys, "stderr", io.StringIO())
    with progress_bar("hidden", total=2) as advance:
        advance()
    assert "hidden" not in screen.getvalue()


def test_logger_propagates_to_the_root_and_prints_once(monkeypatch):
    records = []
    catcher = logging.Handler()
    catcher.emit = records.append
    root = logging.getLogger()
    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    monkeypatch.setattr(root, "handlers", [catcher])  # Hydra / an application configured logging
    logger.warning("tell the root")
    assert [r.getMessage() for r in records] == ["tell the root"] and records[0].name == "hapticlearn"
    assert err.getvalue() == ""  # our own handler stood down: no second copy
    monkeypatch.setattr(root, "handlers", [])  # nobody configured logging: we print it ourselves
    logger.warning("tell the user")
    assert err.getvalue() == "tell the user\n"


def test_verbosity_flags_set_the_level():
    cases = ((["-q"], logging.ERROR), (["-v"], logging.INFO), (["-vv"], logging.DEBUG), ([], logging.WARNING),
             (["--log-level", "error"], logging.ERROR), (["-q", "--log-level", "INFO"], logging.INFO))
    for args, level in cases:
        result = runner.invoke(app, [*args, "tasks", "--json"])
        assert result.exit_code == 0, (args, result.output)
        assert logger.level == level, args
    both = runner.invoke(app, ["-v", "-q", "tasks"])
    assert both.exit_code == 1 and "contradict" in both.output


def _tiny_evaluation(out, overwrite=False) -> Evaluation:
    y = np.array(["a", "b"] * 4)
    groups = np.repeat(["o1", "o2", "o3", "o4"], 2)
    data = TaskData(np.arange(8.0)[:, None], y, np.array(["a", "b"]), groups, [f"t{i}" for i in range(8)])
    task = Task("tiny", dataset="demo", target="t", data="simulated")
    return Evaluation(task, LeaveOneObjectOut(), scoring="accuracy", out=out, data=data, overwrite=overwrite)


def test_resuming_is_said_aloud(tmp_path, caplog):
    out = tmp_path / "run"
    _tiny_evaluation(out).run({"prior": DummyClassifier(strategy="prior")})
    (out / "folds" / "prior" / "_all" / "fold_2.json").unlink()  # as if stopped during fold 2
    with caplog.at_level(logging.WARNING, logger="hapticlearn"):
        results = _tiny_evaluation(out, overwrite=True).run({"prior": DummyClassifier(strategy="prior")})
    said = [r.getMessage() for r in caplog.records if "prior" in r.getMessage()]
    assert said == [f"resuming: 3/4 folds done for prior (reused from {out / 'folds' / 'prior' / '_all'})"]
    rows = results_rows(results)
    assert [(r["pipeline"], r["metric"]) for r in rows] == [("prior", "accuracy")]  # baselines are columns
    # each test object holds one 'a' and one 'b': every constant guess scores 0.5
    assert rows[0]["mean"] == rows[0]["majority"] == 0.5 and rows[0]["n_folds"] == 4
    assert rows[0]["leaky"] is False and rows[0]["object_overlap"] is False


def test_the_headline_table_reads_like_a_paper(tmp_path, capsys):
    rows = [
        {"pipeline": "rf", "metric": "accuracy", "mean": 0.75, "std": 0.1, "ci_low": 0.6, "ci_high": 0.9,
         "chance": 0.25, "majority": 0.5, "n_folds": 5, "leaky": False, "object_overlap": False},
        {"pipeline": "oracle", "metric": "accuracy", "mean": 1.0, "std": float("nan"), "chance": 0.25,
         "majority": 0.5, "n_folds": 1, "leaky": True, "object_overlap": True},
    ]
    screen = Console(file=io.StringIO(), width=160)
    screen.print(headline_table(rows, title="t", caption="protocol p"))
    text = screen.file.getvalue()
    lines = [" ".join(line.split()) for line in text.splitlines()]
    assert "pipeline metric mean ± sd 95% CI chance majority folds flags" in lines
    assert "rf accuracy 0.750 ± 0.100 [0.600, 0.900] 0.250 0.500 5" in lines
    assert "oracle accuracy 1.000 0.250 0.500 1 leaky, objects straddle" in lines
    assert "protocol p; sd over folds; CI: bootstrap over test objects" in " ".join(lines)
    plain = Console(file=io.StringIO(), width=160)  # no CI, no flags, one fold count: those columns go
    plain.print(headline_table([{"pipeline": "p", "metric": "f1", "mean": 0.5, "n_folds": 3}]))
    assert [" ".join(x.split()) for x in plain.file.getvalue().splitlines() if "f1" in x] == ["p f1 0.500"]

    _tiny_evaluation(tmp_path / "saved").run({"prior": DummyClassifier(strategy="prior")})
    capsys.readouterr()
    print_results(tmp_path / "saved")
    shown = " ".join(capsys.readouterr().out.split())
    assert "tiny (simulated data)" in shown and "chance majority" in shown
    # chance guesses at random (its mean depends on the seed); majority scores 0.5 like the prior
    assert re.search(r"prior accuracy 0\.500 ± 0\.000 0\.\d{3} 0\.500", shown), shown
    assert "leave-one-object-out, 4 folds, 4 objects" in shown


def test_help_imports_nothing_heavy():
    code = ("import sys\nfrom hapticlearn.cli import app\ntry:\n    app(['--help'])\nexcept SystemExit:\n    pass\n"
            "print('MODULES', ' '.join(sorted(m.split('.')[0] for m in sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60).stdout
    loaded = set(out.split("MODULES", 1)[1].split())
    assert "typer" in loaded
    assert not loaded & {"pandas", "sklearn", "torch", "h5py", "scipy", "matplotlib", "numpy", "rich"}


def test_choices_are_real_choices_and_complete_in_the_shell():
    from hapticlearn.sim import DIFFICULTIES, PRESETS, SIZES

    assert [p.value for p in Preset] == list(PRESETS)
    assert {s.value for s in Size} == set(next(iter(SIZES.values())))
    assert [d.value for d in Difficulty] == list(DIFFICULTIES)
    script = Path(sys.executable).with_name("hapticlearn")  # the installed entry point, as a shell calls it
    if not script.is_file():
        pytest.skip(f"no hapticlearn script beside {sys.executable}: the package is not installed")
    env = {**os.environ, "_HAPTICLEARN_COMPLETE": "complete_bash", "COMP_WORDS": "hapticlearn simulate --size ",
           "COMP_CWORD": "3"}
    done = subprocess.run([str(script)], capture_output=True, text=True, env=env, timeout=60)
    assert done.stdout.split() == ["tiny", "default", "large"]
    wrong = runner.invoke(app, ["simulate", "--preset", "phac2", "-o", "x.h5"])
    assert wrong.exit_code == 2 and "phac2" in wrong.output


def test_datasets_show_is_info_and_reproduce_data_is_deprecated(caplog):
    show = runner.invoke(app, ["datasets", "show", "vt60-visuotactile", "--json"])
    info = runner.invoke(app, ["datasets", "info", "vt60-visuotactile", "--json"])
    assert show.exit_code == info.exit_code == 0 and json.loads(show.output) == json.loads(info.output)
    with caplog.at_level(logging.WARNING, logger="hapticlearn"):
        old = runner.invoke(app, ["reproduce", "no-such-paper", "--data", "somewhere"])
    assert old.exit_code == 1 and "unknown reproduction 'no-such-paper'" in old.output
    assert any("--data is deprecated" in r.getMessage() for r in caplog.records)
    both = runner.invoke(app, ["reproduce", "chu2013", "--data", "a", "--data-home", "b"])
    assert both.exit_code == 1 and "pass only --data-home" in both.output
