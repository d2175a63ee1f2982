"""``hapticlearn simulate``: write a synthetic corpus (PHAC-2-, VHAC-, NICO- or VT60-like) to a file."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from ._util import Compression, CompressionOpt, Overwrite, compression_filter, console, fail


class Preset(str, Enum):
    """The corpora :func:`hapticlearn.sim.simulate` writes (``sim.PRESETS``)."""

    phac = "phac"
    vhac = "vhac"
    nico = "nico"
    vt = "vt"


class Size(str, Enum):
    """Size presets (``sim.SIZES``)."""

    tiny = "tiny"
    default = "default"
    large = "large"


class Difficulty(str, Enum):
    """Difficulty presets (``sim.DIFFICULTIES``)."""

    easy = "easy"
    medium = "medium"
    hard = "hard"
    calibrated = "calibrated"


def register(app: typer.Typer) -> None:
    @app.command("simulate")
    def simulate_cli(
        preset: Annotated[Preset, typer.Option(help="Corpus: PHAC-2-, VHAC-, NICO- or VT60-like.")] = Preset.phac,
        out: Annotated[Path | None, typer.Option("--out", "-o", help="Output .h5 file.")] = None,
        objects: Annotated[
            int | None, typer.Option("--objects", help="Number of objects (default: the size preset's).")
        ] = None,
        trials: Annotated[
            int | None, typer.Option("--trials", help="Trials per object (default: the size preset's).")
        ] = None,
        seed: Annotated[int, typer.Option(help="Random seed; the same seed writes the same data.")] = 0,
        size: Annotated[Size, typer.Option(help="Size preset (objects x trials per object).")] = Size.default,
        difficulty: Annotated[
            Difficulty, typer.Option(help="How far apart the objects are and how noisy the sensors.")
        ] = Difficulty.calibrated,
        calibrate: Annotated[
            bool,
            typer.Option(
                "--calibrate",
                help="Instead of writing a corpus, write the calibration report (simulated vs real statistics: "
                "CSV, Markdown, PNG) into the --out folder.",
            ),
        ] = False,
        data_home: Annotated[
            Path | None, typer.Option("--data-home", help="Where the real corpora are (for --calibrate).")
        ] = None,
        n_shards: Annotated[
            int | None,
            typer.Option(
                "--n-shards",
                min=1,
                help="Write a corpus folder (--out) of N HDF5 shards and corpus.json, one shard in memory "
                "at a time, instead of one file; open it with read_trialset(folder).",
            ),
        ] = None,
        overwrite: Overwrite = False,
        compression: CompressionOpt = Compression.default,
        progress: Annotated[
            bool | None, typer.Option(help="Progress bar: default on a terminal only; --no-progress hides it.")
        ] = None,
    ) -> None:
        """Simulate a corpus from physical object models and the papers' sensors and controllers."""
        from ..sim import simulate
        from ..utils import status
        from ._errors import check_output_path

        if out is None:
            fail("--out FILE is required (a .h5 file; a folder with --calibrate)")
        if calibrate:
            _calibrate(out, size.value, difficulty.value, seed, data_home, overwrite)
            return
        if n_shards is not None:
            _shards(preset.value, out, n_shards, objects, trials, size.value, difficulty.value, seed,
                    overwrite, compression_filter(compression), progress)
            return
        if out.suffix.lower() not in (".h5", ".hdf5"):
            fail(f"{out}: a hapticlearn file must end in .h5 or .hdf5")
        check_output_path(out, overwrite=overwrite)  # a folder, a missing or unwritable folder: before any work
        try:
            trialset = simulate(
                preset.value,
                n_objects=objects,
                n_trials=trials,
                size=size.value,
                difficulty=difficulty.value,
                random_state=seed,
                verbose=progress,
            )
        except (ValueError, TypeError) as err:
            fail(str(err))
        with status(f"writing {out}", verbose=progress):
            try:
                trialset.save(out, overwrite=overwrite, compression=compression_filter(compression))
            except (ValueError, FileExistsError) as err:
                fail(str(err))
        info = trialset.info()
        console.print(
            f"{preset.value}: {info['n_trials']} trials of {info['n_objects']} objects, "
            f"EPs {', '.join(info['eps']) or '-'}; "
            f"{info['n_trial_images']} trial images, {info['n_object_images']} object images → {out}"
        )


def _calibrate(out: Path, size: str, difficulty: str, seed: int, data_home: Path | None, overwrite: bool) -> None:
    """``--calibrate``: :func:`hapticlearn.evaluation.calibrate_simulator`'s report into the folder ``out``."""
    from ..evaluation import calibrate_simulator as calibrate

    if out.exists() and not out.is_dir():
        fail(f"{out}: --calibrate writes a folder, and this is a file")
    try:
        report = calibrate(
            out, size=size, difficulty=difficulty, random_state=seed, data_home=data_home, overwrite=overwrite
        )
    except (ValueError, FileExistsError) as err:
        fail(str(err))
    for name, why in report.skipped.items():
        console.print(f"skipped {name}: {why}")
    console.print(
        f"calibration report: {len(report.table)} rows, {len(report.figures)} figures → {out} "
        f"(CPU {report.cpu_s:.0f} s, wall {report.wall_s:.0f} s)"
    )


def _shards(preset, out, n_shards, objects, trials, size, difficulty, seed, overwrite, compression, progress) -> None:
    """``--n-shards``: :func:`hapticlearn.sim.simulate_corpus` into the folder ``out``."""
    import json

    from ..sim import simulate_corpus

    if out.exists() and not out.is_dir():
        fail(f"{out}: --n-shards writes a folder, and this is a file")
    try:
        manifest = simulate_corpus(
            preset, out, n_shards, n_objects=objects, n_trials=trials, size=size, difficulty=difficulty,
            random_state=seed, overwrite=overwrite, compression=compression, verbose=progress,
        )
    except FileExistsError as err:
        fail(str(err).replace("pass overwrite=True", "pass --overwrite"))
    except (ValueError, TypeError) as err:
        fail(str(err))
    info = json.loads(manifest.read_text(encoding="utf-8"))
    console.print(f"{preset}: {info['n_trials']} trials in {len(info['shards'])} shards → {out}/ ({manifest.name})")
