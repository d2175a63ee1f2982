"""Speed-up of parallel penn-mode features and a 20-fold evaluation with 1, 2, 4, 8 and 16 workers (issue 20).

Prepared for the lent 16-core machine (the GPU is not used; its CPUs are): every worker count runs the same two
workloads as ``benchmarks/bench_parallel.py`` on loky processes, after a warm-up that starts the workers and imports
hapticlearn in them, and checks the result equals the 1-worker run exactly. The table gives wall time, CPU time
(this process and its workers), speed-up and efficiency (speed-up / workers); the goal is an efficiency of at least
0.7 up to 8 workers. With ``--json PATH`` (default ``$OUT/gpu_scaling.json`` when ``$OUT`` is set) the rows are
also written there.

``python benchmarks/gpu_scaling.py [--workers 1 2 4 8 16] [--trials 256] [--folds 20] [--dask]``
About 4 minutes on 16 free cores with the defaults (the 1-worker run is most of it); a dry run here:
``python benchmarks/gpu_scaling.py --workers 1 2 --trials 16 --folds 4``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_parallel import evaluation, measure, penn_features


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2, 4, 8, 16])
    parser.add_argument("--trials", type=int, default=256, help="penn-mode trials (8 per task)")
    parser.add_argument("--folds", type=int, default=20)
    parser.add_argument("--dask", action="store_true", help="also a LocalCluster of the largest worker count")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    workers = sorted({1, *args.workers})
    print(f"{os.cpu_count()} CPUs, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; workers {workers}")

    fx, trials = penn_features(args.trials)

    def features(n_jobs):
        return fx.set_params(n_jobs=n_jobs).transform(trials)

    def warm(n_jobs):
        fx.set_params(n_jobs=n_jobs).transform(trials[: 8 * (n_jobs or 2)])

    client = cluster = None
    if args.dask:
        import distributed

        cluster = distributed.LocalCluster(n_workers=max(workers), processes=True, threads_per_worker=1,
                                           host="127.0.0.1", dashboard_address=None)
        client = distributed.Client(cluster)
    try:
        rows = measure(f"penn features ({args.trials} trials)", features, workers, warm=warm, client=client)
        rows += measure(f"evaluation ({args.folds} folds)", evaluation(args.folds), workers, client=client)
    finally:
        if client is not None:
            client.close()
            cluster.close()
    print(f"\n{'workload':<28}{'backend':<20}{'workers':>8}{'wall s':>9}{'cpu s':>9}{'speed-up':>10}"
          f"{'efficiency':>12}  equal  goal")
    for r in rows:
        r["efficiency"] = r["speed_up"] / r["workers"]
        goal = "" if r["workers"] == 1 or r["workers"] > 8 else ("met" if r["efficiency"] >= 0.7 else "MISSED")
        print(f"{r['workload']:<28}{r['backend']:<20}{r['workers']:>8}{r['wall_s']:>9.2f}{r['cpu_s']:>9.2f}"
              f"{r['speed_up']:>10.2f}{r['efficiency']:>12.2f}  {str(r['equal_to_serial']):<6} {goal}")
    target = args.json or (Path(os.environ["OUT"]) / "gpu_scaling.json" if os.environ.get("OUT") else None)
    if target is not None:
        target.write_text(json.dumps({"cpus": os.cpu_count(), "load_average": os.getloadavg(), "rows": rows},
                                     indent=2))
        print(f"rows written to {target}")
    if not all(r["equal_to_serial"] for r in rows):
        raise SystemExit("results differ from the 1-worker run")
    return rows


if __name__ == "__main__":
    main()
