"""Every worked example in ``docs/`` runs, so the pages cannot drift from the code.

The ```python blocks of a page run in order, in one namespace, in a temporary folder (fences start a
line). A ```yaml block whose first line is ``# <path>.yaml`` is first written to that path (the page asks
the reader to save it there). A fragment that cannot run on its own is fenced ```python notest. Pages that
load a real corpus run where ``../shared/datasets`` exists and skip with a reason elsewhere.

A page runs on one thread (torch, BLAS, OpenMP): ``make test`` already puts a test file on each core
(``-n 2``), and two threads per worker on two cores made torch spin-wait: the multitask page's training
cost ~10x the CPU it needs.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from threadpoolctl import threadpool_limits

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATASETS = ROOT.parent / "shared" / "datasets"
FENCE = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```", flags=re.S | re.M)
YAML_PATH = re.compile(r"# \S+\.ya?ml")
USES_REAL_DATA = re.compile(r"\bload_(pr2_biotac_hold|biotac_slide|vt60|phac2_penn_features)\(")


def _blocks(page: Path) -> list[tuple[str, str, str]]:
    """``(language, info, code)`` of every fenced block of ``page``."""
    return [(m[1], m[2].strip(), m[3]) for m in FENCE.finditer(page.read_text())]


def _runnable(page: Path) -> bool:
    return any(lang == "python" and "notest" not in info for lang, info, _ in _blocks(page))


PAGES = sorted(p for p in (ROOT / "docs").glob("*.md") if _runnable(p))


def test_every_model_and_feature_page_has_a_runnable_example():
    names = {p.stem for p in PAGES}
    assert {"models-haptic-cnn", "models-multitask", "models-nico", "features-tactile", "fusion"} <= names


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.stem)
def test_worked_examples_run(page, tmp_path, monkeypatch, request):
    blocks = _blocks(page)
    code = "\n".join(c for lang, info, c in blocks if lang == "python" and "notest" not in info)
    if "torch" in code:
        torch = pytest.importorskip("torch")
        threads = torch.get_num_threads()
        torch.set_num_threads(1)
        request.addfinalizer(lambda: torch.set_num_threads(threads))
    if USES_REAL_DATA.search(code):
        if not SHARED_DATASETS.is_dir():
            pytest.skip(f"{page.name} loads real corpora; they are not at {SHARED_DATASETS}")
        monkeypatch.setenv("HAPTICLEARN_DATA", str(SHARED_DATASETS))
    else:
        monkeypatch.setenv("HAPTICLEARN_DATA", str(tmp_path / "data_home"))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": f"__docs_{page.stem}__"}
    import sklearn.cluster  # noqa: F401  (loads numpy's BLAS and scikit-learn's OpenMP, so the limit reaches them)

    with threadpool_limits(1):
        for number, (lang, info, text) in enumerate(blocks, 1):
            first = text.splitlines()[0] if text else ""
            if lang == "yaml" and YAML_PATH.fullmatch(first):
                target = tmp_path / first[2:].strip()
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_text(text)
            elif lang == "python" and "notest" not in info:
                exec(compile(text, f"{page.name} block {number}", "exec"), namespace)
