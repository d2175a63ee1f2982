"""Run every ``benchmarks/bench_*.py`` in turn (``make bench``); each prints its own figures."""

from __future__ import annotations

import runpy
import sys
import time
from pathlib import Path

here = Path(__file__).parent
selected = sys.argv[1:]
for script in sorted(here.glob("bench_*.py")):
    if selected and not any(s in script.stem for s in selected):
        continue
    print(f"\n=== {script.name} ===", flush=True)
    start = time.perf_counter()
    runpy.run_path(str(script), run_name="__main__")
    print(f"--- {script.name}: {time.perf_counter() - start:.1f} s", flush=True)
