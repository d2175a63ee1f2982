"""Wall time and peak memory of each issue-6 reproduction (``hapticlearn reproduce NAME``), one fresh process each.

Usage: ``python benchmarks/bench_reproductions.py [--full] [NAME ...]``. By default the ``--fast`` modes run (what CI
runs); ``--full`` runs the full reproductions (minutes to tens of minutes on a 2-core machine). Peak memory is the
child's maximum resident set size (``os.wait4``), so import costs (aeon, numba, torch) are included, as a user sees
them. The real corpora are read from ``../shared/datasets`` (skipped with a note where absent).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "datasets"
REPRODUCTIONS = {  # name -> dataset folder it needs (None: synthetic)
    "chu2013": "phac2-penn-bolt-features",
    "gao2020": "biotac-slide-20mat",
    "chu2013_synthetic": None,
}


def run_one(name: str, dataset: str | None, full: bool) -> dict:
    out = Path(tempfile.mkdtemp(prefix=f"bench_{name}_")) / "out"
    cmd = [sys.executable, "-c", "from hapticlearn.cli import main; main()", "reproduce", name, "--out", str(out)]
    if not full:
        cmd.append("--fast")
    if dataset is not None:
        if not (SHARED / dataset).is_dir():
            return {"name": name, "skipped": f"{SHARED / dataset} not found"}
        cmd += ["--data", str(SHARED)]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, cwd=ROOT)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    err = proc.stderr.read().decode() if proc.stderr else ""
    if os.waitstatus_to_exitcode(status) != 0:
        return {"name": name, "failed": err[-2000:]}
    results = json.loads((out / "results.json").read_text())
    return {
        "name": name,
        "mode": "full" if full else "fast",
        "wall_s": round(wall, 1),
        "cpu_s": round(usage.ru_utime + usage.ru_stime, 1),
        "peak_rss_mib": round(usage.ru_maxrss / 1024, 1),
        "summary": results.get("summary"),
    }


def main(argv: list[str]) -> None:
    full = "--full" in argv
    names = [a for a in argv if not a.startswith("--")] or list(REPRODUCTIONS)
    print(f"reproductions ({'full' if full else 'fast'} mode), one process each; {os.cpu_count()} CPU(s) visible")
    print(f"{'name':<20} {'wall s':>8} {'cpu s':>8} {'peak MiB':>9}  summary")
    for name in names:
        row = run_one(name, REPRODUCTIONS[name], full)
        if "skipped" in row or "failed" in row:
            print(f"{name:<20} {row.get('skipped') or 'FAILED: ' + row['failed']}")
            continue
        summary = {k: v for k, v in (row["summary"] or {}).items() if k != "note"}
        print(f"{name:<20} {row['wall_s']:>8} {row['cpu_s']:>8} {row['peak_rss_mib']:>9}  {json.dumps(summary)}")


if __name__ == "__main__":
    main(sys.argv[1:])
