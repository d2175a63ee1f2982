"""How long the simulator takes, and how much memory it needs, for the default corpora.

The goal of issue 3: the PHAC-2-sized corpus (60 objects × 10 trials, all five EPs, two BioTacs,
PAC at 2200 Hz) in under 30 s. Each preset runs in a fresh process; the script prints wall and CPU
time (CPU time is the figure to compare on a shared machine), the process's peak resident memory
(``ru_maxrss``: everything, including the generated arrays) and the size of the arrays produced.
There is no reference implementation to compare with; the per-trial time is the figure to watch.
``python benchmarks/bench_simulate.py [phac vhac nico vt]``.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time


def _nbytes(trials) -> int:
    total = sum(s.data.nbytes for t in trials for mods in t.signals.values() for s in mods.values())
    total += sum(t.image(k).nbytes for t in trials for k in t.images)
    total += sum(v.nbytes for views in trials.object_images.values() for v in views.values())
    return total


def _one(preset: str, size: str) -> dict:
    from hapticlearn.sim import simulate

    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    wall, cpu = time.perf_counter(), time.process_time()
    trials = simulate(preset, size=size, random_state=0, verbose=False)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {
        "preset": preset,
        "size": size,
        "trials": len(trials),
        "objects": trials.n_objects,
        "wall_s": round(wall, 2),
        "cpu_s": round(cpu, 2),
        "per_trial_ms": round(1000 * cpu / len(trials), 2),
        "peak_rss_MiB": round(peak / 1024, 0),
        "rss_growth_MiB": round((peak - base) / 1024, 0),
        "data_MiB": round(_nbytes(trials) / 2**20, 1),
    }


if __name__ == "__main__":
    if sys.argv[1:2] == ["--one"]:
        print(json.dumps(_one(sys.argv[2], sys.argv[3])))
        sys.exit(0)
    presets = sys.argv[1:] or ["phac", "vhac", "nico", "vt"]
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at start")
    env = {**os.environ, "OMP_NUM_THREADS": "1", "HAPTICLEARN_PROGRESS": "off"}
    for preset in presets:
        out = subprocess.run(
            [sys.executable, __file__, "--one", preset, "default"], capture_output=True, text=True, env=env, check=True
        )
        row = json.loads(out.stdout.strip().splitlines()[-1])
        print(
            f"{row['preset']:>5} {row['size']}: {row['trials']} trials of {row['objects']} objects — "
            f"wall {row['wall_s']} s, CPU {row['cpu_s']} s ({row['per_trial_ms']} ms/trial); "
            f"peak RSS {row['peak_rss_MiB']:.0f} MiB (+{row['rss_growth_MiB']:.0f} MiB while generating), "
            f"arrays {row['data_MiB']} MiB",
            flush=True,
        )
    print(f"load average at end {os.getloadavg()[0]:.1f}")
    if "phac" in presets:
        print("goal (issue 3): default PHAC corpus in < 30 s")
