"""``hapticlearn export-lerobot``: a hapticlearn file → a LeRobot-style Parquet table (``export_lerobot``).

(``hapticlearn export`` is the trained-model export to ONNX; this is the inverse of ``hapticlearn import lerobot``.)
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._util import Overwrite, console, fail


def register(app: typer.Typer) -> None:
    @app.command("export-lerobot")
    def lerobot_cli(
        path: Annotated[Path, typer.Argument(help="The hapticlearn file (.h5) to export.")],
        out: Annotated[Path, typer.Option("--out", "-o", help="The Parquet table to write (.parquet).")],
        overwrite: Overwrite = False,
    ) -> None:
        """One row per frame, one observation.<modality> vector column; 'import lerobot' reads it back exactly."""
        from .. import read_trialset
        from ..io import export_lerobot

        if out.suffix.lower() not in (".parquet", ".pq"):
            fail(f"{out}: a Parquet table must end in .parquet or .pq")
        if out.exists() and not overwrite:
            fail(f"{out} exists; pass --overwrite to replace it")
        if not path.is_file():
            fail(f"{path}: no such file")
        trials = read_trialset(path)
        try:
            export_lerobot(trials, out, overwrite=overwrite)
        except ValueError as err:
            fail(f"{path}: {err}")
        console.print(f"wrote {out}: {len(trials)} trials, EPs {', '.join(trials.eps)}")
