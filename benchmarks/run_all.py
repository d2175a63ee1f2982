"""Run every ``benchmarks/bench_*.py`` in turn (``make bench``); each prints its own figures.

Each benchmark runs in a fresh Python process, so its memory figures are its own and not the
high-water mark left by the benchmarks before it. Pass words to select: ``run_all.py load zernike``.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

here = Path(__file__).parent
selected = sys.argv[1:]
failed = []
for script in sorted(here.glob("bench_*.py")):
    if selected and not any(s in script.stem for s in selected):
        continue
    print(f"\n=== {script.name} ===", flush=True)
    start = time.perf_counter()
    if subprocess.run([sys.executable, str(script)], cwd=here.parent).returncode != 0:
        failed.append(script.name)
    print(f"--- {script.name}: {time.perf_counter() - start:.1f} s", flush=True)
if failed:
    sys.exit(f"benchmarks failed: {failed}")
