"""``hapticlearn plot FILE --trial ID --out x.png`` and ``hapticlearn view FILE --out viewer.html``: look at
recordings, as a figure of one trial or as an interactive page to browse a corpus."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._errors import describe
from ._util import Overwrite, console, fail


def _message(err: Exception) -> str:
    """A KeyError's own text (a missing trial), else the one line every command prints for ``err``."""
    return str(err.args[0]) if isinstance(err, KeyError) and err.args else describe(err)[0]

_FILE = Annotated[Path, typer.Argument(help="A hapticlearn HDF5 TrialSet file (.h5).")]


def _open(path: Path):
    from ..io import read_trialset

    if not path.is_file():
        fail(f"{path}: no such file")
    try:
        return read_trialset(path, preload=False)
    except (OSError, ValueError, KeyError) as err:
        fail(f"{path}: cannot read it as a hapticlearn TrialSet ({err})")


def _baseline(values: list[float] | None, none: bool) -> tuple[float, float] | None:
    if none:
        return None
    if not values:
        return (0.0, 0.1)
    if len(values) != 2 or not values[0] < values[1]:
        fail(f"--baseline takes two numbers START STOP with START < STOP (seconds), got {values}")
    return (float(values[0]), float(values[1]))


def register(app: typer.Typer) -> None:
    @app.command("plot")
    def plot_cli(
        file: _FILE,
        trial: Annotated[str, typer.Option("--trial", "-t", help="Trial id, or its position (0 = first).")] = "0",
        out: Annotated[Path, typer.Option("--out", "-o", help="Figure to write (.png, .pdf, .svg).")] = Path(
            "trial.png"),
        ep: Annotated[list[str] | None, typer.Option("--ep", help="EP to draw (repeatable; default all).")] = None,
        modality: Annotated[
            list[str] | None, typer.Option("--modality", "-m", help="Modality to draw (repeatable; default all).")
        ] = None,
        baseline: Annotated[
            list[float] | None,
            typer.Option("--baseline", help="Baseline window START and STOP in seconds from each EP's start "
                         "(give twice: --baseline 0 --baseline 0.1; default 0 0.1)."),
        ] = None,
        no_baseline: Annotated[bool, typer.Option("--no-baseline", help="Raw values, no baseline.")] = False,
        dpi: Annotated[int, typer.Option(help="Resolution of a raster figure.")] = 100,
        overwrite: Overwrite = False,
    ) -> None:
        """Draw one trial: a panel row per EP, each modality on its own time axis and rate, electrodes as a heat
        map, EP boundaries and the baseline marked, images below."""
        from ..plotting import save_figure

        trials = _open(file)
        if out.exists() and not overwrite:
            fail(f"{out} exists; pass --overwrite to replace it")
        key: int | str = int(trial) if trial.lstrip("-").isdigit() and trial not in set(trials.trial_ids) else trial
        try:
            fig = trials.plot(key, eps=ep, modalities=modality, baseline=_baseline(baseline, no_baseline))
        except (KeyError, IndexError, ValueError) as err:
            fail(f"{file}: {_message(err)}")
        path = save_figure(fig, out, dpi=dpi, overwrite=True)
        console.print(f"wrote {path}", highlight=False, soft_wrap=True)

    @app.command("view")
    def view_cli(
        file: _FILE,
        out: Annotated[Path, typer.Option("--out", "-o", help="HTML page to write.")] = Path("viewer.html"),
        trial: Annotated[
            list[str] | None, typer.Option("--trial", "-t", help="Trial id or position to include (repeatable).")
        ] = None,
        max_trials: Annotated[int, typer.Option(help="At most this many trials are embedded.", min=1)] = 50,
        max_points: Annotated[int, typer.Option(help="Points per channel and EP (longer: min-max envelope).",
                                                min=10)] = 600,
        overwrite: Overwrite = False,
    ) -> None:
        """Write one self-contained HTML page (works offline) to browse the file's trials and zoom their signals."""
        from ..plotting import make_viewer

        trials = _open(file)
        ids = set(trials.trial_ids)
        select = None
        if trial:
            select = [int(t) if t.lstrip("-").isdigit() and t not in ids else t for t in trial]
        try:
            path = make_viewer(trials, out, select=select, max_trials=max_trials, max_points=max_points,
                               title=f"hapticlearn viewer: {file.name}", overwrite=overwrite)
        except FileExistsError:
            fail(f"{out} exists; pass --overwrite to replace it")
        except (KeyError, IndexError, ValueError) as err:
            fail(f"{file}: {_message(err)}")
        shown = len(select) if select else min(len(trials), max_trials)
        console.print(f"wrote {path} ({shown} of {len(trials)} trials; open it in a browser)", highlight=False,
                      soft_wrap=True)
