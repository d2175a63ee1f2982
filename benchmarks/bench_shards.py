"""Bounded memory over a sharded corpus: features of a simulated corpus 10x the real one, shard by shard.

The real BioTac slides corpus (``biotac-slide-20mat``) is 1000 trials, about 278 MB of signals in
memory. This benchmark simulates (``hapticlearn.sim._shards.simulate_corpus``, preset ``phac``) a
corpus of ``--n-shards`` shards (default 10) of about that size each, so about ten times the real
one (2.8 GB of float64 signals), then computes features with :func:`hapticlearn.io.transform_by_shard`
in fresh subprocesses:

- ``one shard``: over shard 0 alone, the reference;
- ``corpus (paths)``: over the whole folder, one shard open at a time;
- ``corpus (opened)``: over ``open_corpus(folder)``, the lazy TrialSet of every shard;
- ``eager load``: ``open_corpus(folder, preload=True)``, what holding it in memory costs (no features).

Each run reports peak RSS above the process's RSS after imports (``resource.getrusage``), the
tracemalloc peak, wall and CPU time. Goal: the corpus runs peak within 2x of the one-shard run;
their features must equal the one-shard run's on shard 0 and each other's (checked). The load
average is printed: on a shared machine, wall times are inflated, CPU times less so.

Usage: ``python benchmarks/bench_shards.py [--quick] [--n-shards N] [--objects-per-shard K]
[--features stats|phac] [--folder PATH] [--eager]``; a ``--folder`` that holds a corpus is reused.
The default (10 shards x 14 objects x 10 trials, 1400 trials, 2.8 GB: 10.7x the real corpus) takes
about 8.5 CPU-minutes (12 objects per shard: 7.3, measured); ``--quick`` (10 shards x 2 objects,
200 trials) about 1.5. ``--eager`` adds the eager-load reference (about 2 CPU-minutes more).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
REAL_TRIALS, REAL_MB = 1000, 278.0  # biotac-slide-20mat, signals in memory
TRIALS_PER_OBJECT = 10  # the phac preset's default


def _rss_now_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux


def _transformer(kind: str):
    from hapticlearn.features import ChannelStatistics, PHACStaticFeatures

    return ChannelStatistics() if kind == "stats" else PHACStaticFeatures()


def _child(task: str, folder: str, features: str, out: str, extra: str) -> None:
    """One measurement in this fresh process; prints one JSON line."""
    import numpy as np

    import hapticlearn.features  # noqa: F401  (imported before the baseline is taken)
    from hapticlearn.io import open_corpus, transform_by_shard
    from hapticlearn.io._corpus import shard_name
    from hapticlearn.sim._shards import simulate_corpus

    base = _rss_now_mib()
    peak_before = _peak_rss_mib()
    tracemalloc.start()
    wall, cpu = time.perf_counter(), time.process_time()
    result: dict = {"task": task}
    if task == "simulate":
        n_shards, n_objects = (int(v) for v in extra.split(","))
        simulate_corpus("phac", folder, n_shards, n_objects=n_objects, n_trials=TRIALS_PER_OBJECT, random_state=0)
    elif task == "eager":
        corpus = open_corpus(folder, preload=True)
        result["n_trials"] = len(corpus)
        result["signal_mib"] = (
            sum(s.data.nbytes for t in corpus for m in t.signals.values() for s in m.values()) / 2**20
        )
    else:
        first = Path(folder) / shard_name(0)
        model = _transformer(features).fit(open_corpus([first])[:10])
        if task == "one":
            X = transform_by_shard(model, [first])
        elif task == "paths":
            X = transform_by_shard(model, folder)
        else:
            X = transform_by_shard(model, open_corpus(folder))
        np.save(out, X)
        result["shape"] = list(X.shape)
    result["wall_s"] = time.perf_counter() - wall
    result["cpu_s"] = time.process_time() - cpu
    result["tracemalloc_peak_mib"] = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    peak = _peak_rss_mib()
    result["rss_after_imports_mib"] = base
    result["peak_rss_above_imports_mib"] = max(peak, peak_before) - base
    result["peak_rss_mib"] = peak
    print(json.dumps(result))


def _run(task: str, folder: Path, features: str, out: Path, extra: str = "") -> dict:
    cmd = [sys.executable, __file__, "--_child", task, "--folder", str(folder), "--features", features]
    cmd += ["--_out", str(out), "--_extra", extra]
    env = {**os.environ, "HAPTICLEARN_PROGRESS": "off", "PYTHONWARNINGS": "ignore"}
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=REPO)
    if done.returncode:
        sys.exit(f"{task} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="10 shards of 2 objects x 10 trials (200 trials)")
    parser.add_argument("--n-shards", type=int, default=10)
    parser.add_argument("--objects-per-shard", type=int, default=None, help="default 14 (2 with --quick)")
    parser.add_argument("--features", choices=("stats", "phac"), default="stats")
    parser.add_argument("--folder", type=Path, default=None, help="write the corpus here (kept); default a temp dir")
    parser.add_argument("--eager", action="store_true", help="also measure loading the whole corpus eagerly")
    parser.add_argument("--_child", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--_out", default="", help=argparse.SUPPRESS)
    parser.add_argument("--_extra", default="", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args._child:
        _child(args._child, str(args.folder), args.features, args._out, args._extra)
        return 0

    import numpy as np

    per_shard = args.objects_per_shard or (2 if args.quick else 14)
    scratch = Path(tempfile.mkdtemp(prefix="bench_shards_"))
    folder = args.folder or scratch / "corpus"
    try:
        print(f"load average {os.getloadavg()}, {os.cpu_count()} CPUs")
        rows = []
        if (folder / "corpus.json").exists():  # --folder with a corpus already in it: reuse it
            print(f"reusing the corpus in {folder}")
        else:
            extra = f"{args.n_shards},{args.n_shards * per_shard}"
            rows.append(
                ("simulate_corpus (write)", _run("simulate", folder, args.features, scratch / "none.npy", extra))
            )
        on_disk = sum(p.stat().st_size for p in folder.iterdir()) / 2**20
        eager = None
        if args.eager:
            eager = _run("eager", folder, args.features, scratch / "none.npy")
        runs = {task: _run(task, folder, args.features, scratch / f"{task}.npy") for task in ("one", "paths", "opened")}
        rows += [("one shard", runs["one"]), ("corpus (paths)", runs["paths"]), ("corpus (opened)", runs["opened"])]
        if eager:
            rows.append(("eager load (no features)", eager))
        one, paths, opened = (np.load(scratch / f"{t}.npy") for t in ("one", "paths", "opened"))
        same = np.array_equal(paths, opened) and np.array_equal(one, paths[: len(one)])
        n_trials = paths.shape[0]
        from hapticlearn.io import open_corpus

        lazy = open_corpus(folder)  # sizes from the tables: no signal is read
        signal_mib = sum(8 * s.n_channels * s.n_samples for t in lazy for m in t.signals.values() for s in m.values())
        mib_per_trial = signal_mib / 2**20 / len(lazy)
        del lazy
        print(
            f"corpus: {args.n_shards} shards x {per_shard} objects x {TRIALS_PER_OBJECT} trials = {n_trials} trials "
            f"(real BioTac slides: {REAL_TRIALS} trials, ~{REAL_MB:.0f} MB); signals in memory "
            f"{n_trials * mib_per_trial:,.0f} MiB ({n_trials * mib_per_trial * 2**20 / 1e6 / REAL_MB:.1f}x the real), "
            f"{on_disk:,.0f} MiB on disk (lzf); one shard {len(one)} trials; features {args.features} {paths.shape[1]}"
        )
        print(f"{'run':<26}{'peak RSS MiB':>14}{'above imports':>15}{'tracemalloc':>13}{'wall s':>9}{'CPU s':>8}")
        for name, r in rows:
            print(
                f"{name:<26}{r['peak_rss_mib']:>14.0f}{r['peak_rss_above_imports_mib']:>15.0f}"
                f"{r['tracemalloc_peak_mib']:>13.1f}{r['wall_s']:>9.1f}{r['cpu_s']:>8.1f}"
            )
        ok = same
        for name in ("paths", "opened"):
            rss = runs[name]["peak_rss_mib"] / runs["one"]["peak_rss_mib"]
            above = runs[name]["peak_rss_above_imports_mib"] / max(runs["one"]["peak_rss_above_imports_mib"], 1.0)
            traced = runs[name]["tracemalloc_peak_mib"] / runs["one"]["tracemalloc_peak_mib"]
            print(f"corpus ({name}) / one shard: peak RSS {rss:.2f}x, above imports {above:.2f}x, traced {traced:.2f}x")
            ok &= rss <= 2.0
        verdict = "met" if ok else "NOT met"
        print(f"features equal across runs: {same}; goal (corpus peak RSS <= 2x one shard's): {verdict}")
        print(json.dumps({"n_trials": n_trials, "on_disk_mib": on_disk, "runs": dict(rows), "equal": bool(same)}))
        return 0 if ok else 1
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
