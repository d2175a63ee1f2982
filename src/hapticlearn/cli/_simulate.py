"""``hapticlearn simulate``: write a synthetic corpus (PHAC-2-, VHAC-, NICO- or VT60-like) to a file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._util import console, fail


def register(app: typer.Typer) -> None:
    @app.command("simulate")
    def simulate_cli(
        preset: Annotated[str, typer.Option(help="Corpus: phac, vhac, nico or vt.")] = "phac",
        out: Annotated[Path | None, typer.Option("--out", "-o", help="Output .h5 file.")] = None,
        objects: Annotated[
            int | None, typer.Option("--objects", help="Number of objects (default: the size preset's).")
        ] = None,
        trials: Annotated[
            int | None, typer.Option("--trials", help="Trials per object (default: the size preset's).")
        ] = None,
        seed: Annotated[int, typer.Option(help="Random seed; the same seed writes the same data.")] = 0,
        size: Annotated[str, typer.Option(help="Size preset: tiny, default or large.")] = "default",
        difficulty: Annotated[str, typer.Option(help="easy, medium or hard.")] = "medium",
        overwrite: Annotated[bool, typer.Option(help="Replace an existing file.")] = False,
        progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
    ) -> None:
        """Simulate a corpus from physical object models and the papers' sensors and controllers."""
        from ..sim import simulate

        if out is None:
            fail("--out FILE is required (a .h5 file)")
        if out.suffix.lower() not in (".h5", ".hdf5"):
            fail(f"{out}: a hapticlearn file must end in .h5 or .hdf5")
        if out.exists() and not overwrite:
            fail(f"{out} exists; pass --overwrite to replace it")
        try:
            trialset = simulate(
                preset,
                n_objects=objects,
                n_trials=trials,
                size=size,
                difficulty=difficulty,
                random_state=seed,
                verbose=progress,
            )
        except (ValueError, TypeError) as err:
            fail(str(err))
        with console.status(f"writing {out}"):
            try:
                trialset.save(out, overwrite=overwrite)
            except (ValueError, FileExistsError) as err:
                fail(str(err))
        info = trialset.info()
        console.print(
            f"{preset}: {info['n_trials']} trials of {info['n_objects']} objects, EPs {', '.join(info['eps']) or '-'}; "
            f"{info['n_trial_images']} trial images, {info['n_object_images']} object images → {out}"
        )
