"""docs/importing.md runs as written: its Python, YAML and shell blocks, with the printed output it shows."""

from __future__ import annotations

import contextlib
import io
import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hapticlearn.cli import app

DOC = Path(__file__).resolve().parents[4] / "docs" / "importing.md"
BLOCK = re.compile(r"```(\w+)\n(.*?)```", re.S)


def blocks(text: str) -> list[tuple[str, str, bool]]:
    """``(language, code, follows_previous_block)`` for every fenced block."""
    out = []
    last_end = -1
    for m in BLOCK.finditer(text):
        adjacent = last_end >= 0 and not text[last_end : m.start()].strip()
        out.append((m.group(1), m.group(2), adjacent))
        last_end = m.end()
    return out


@pytest.mark.skipif(not DOC.is_file(), reason=f"{DOC} not found (tests run from a source checkout)")
def test_importing_doc_runs_as_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    printed = None
    runner = CliRunner()
    for lang, code, adjacent in blocks(DOC.read_text(encoding="utf-8")):
        first = code.splitlines()[0] if code.strip() else ""
        if first.startswith("# not run"):
            printed = None
            continue
        if lang == "python":
            buffer = io.StringIO()
            with contextlib.redirect_stdout(buffer):
                exec(compile(code, str(DOC), "exec"), namespace)
            printed = buffer.getvalue()
        elif lang == "yaml":
            target = first.lstrip("# ").strip()
            Path(target).write_text(code, encoding="utf-8")
            printed = None
        elif lang == "bash":
            for line in code.strip().splitlines():
                args = shlex.split(line)
                assert args[0] == "hapticlearn"
                result = runner.invoke(app, args[1:])
                assert result.exit_code == 0, (line, result.output)
            printed = None
        elif lang == "text" and adjacent and printed is not None:
            expected = [ln.rstrip() for ln in code.strip().splitlines()]
            got = [ln.rstrip() for ln in printed.strip().splitlines()]
            assert got == expected, "\n".join(got)
            printed = None
    assert Path("my_recordings.h5").is_file() and Path("my_recordings.skipped.csv").is_file()
