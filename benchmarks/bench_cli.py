"""Start-up time of the command line: ``hapticlearn --help`` beside two references measured in the same run.

References: ``python -c pass`` (the interpreter alone) and ``python -c "import typer"`` (the CLI framework alone:
no command line built on typer can start faster). Also ``import hapticlearn`` (the lazy package root) and
``hapticlearn tasks --json`` (a command that does work). Each is run ``--repeat`` times in a fresh process,
interleaved so that a burst of load from other processes hits all alike; the median and the minimum are printed.
Usage: ``python benchmarks/bench_cli.py [--repeat N]`` (default 15).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

PY = sys.executable
SCRIPT = Path(PY).with_name("hapticlearn")
HELP = [str(SCRIPT), "--help"] if SCRIPT.is_file() else [PY, "-m", "hapticlearn.cli", "--help"]
COMMANDS = {
    "python -c pass": [PY, "-c", "pass"],
    'python -c "import typer"': [PY, "-c", "import typer"],
    'python -c "import hapticlearn"': [PY, "-c", "import hapticlearn"],
    "hapticlearn --help": HELP,
    "hapticlearn tasks --json": [*HELP[:-1], "tasks", "--json"],
}


def wall(cmd: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()
    times: dict[str, list[float]] = {name: [] for name in COMMANDS}
    for cmd in COMMANDS.values():  # warm the file cache once, untimed
        wall(cmd)
    for _ in range(args.repeat):
        for name, cmd in COMMANDS.items():
            times[name].append(wall(cmd))
    typer_median = statistics.median(times['python -c "import typer"'])
    print(f"{'command':<32} {'median':>8} {'min':>8}  {'median / import typer':>22}  ({args.repeat} runs each)")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"{name:<32} {median:7.3f}s {min(values):7.3f}s  {median / typer_median:21.2f}x")
    extra = statistics.median(times["hapticlearn --help"]) - typer_median
    print(f"hapticlearn --help minus typer's own import: {extra:.3f} s")


if __name__ == "__main__":
    main()
