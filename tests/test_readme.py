"""The README's quick-start is executed, so it cannot drift from the code."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_has_a_quick_start():
    blocks = _python_blocks()
    assert blocks, "README.md lost its ```python quick-start block"
    assert "to_array" in blocks[0] and "labels(" in blocks[0] and "save(" in blocks[0]


def test_readme_quick_start_runs(capsys):
    for block in _python_blocks():
        exec(compile(block, str(README), "exec"), {"__name__": "__readme__"})
    out = capsys.readouterr().out
    assert "accuracy on unfelt objects:" in out
    assert "(40, 22, 100)" in out
