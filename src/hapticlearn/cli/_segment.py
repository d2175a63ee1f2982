"""``hapticlearn segment``: cut continuous recordings into contact episodes or EPs (:class:`ContactSegmenter`)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from ._util import Compression, CompressionOpt, Overwrite, compression_filter, console, fail


def _parse_labels(text: str) -> dict[int, str]:
    """``"1=squeeze,2=hold"`` -> ``{1: "squeeze", 2: "hold"}``."""
    out: dict[int, str] = {}
    for part in text.split(","):
        code, sep, name = part.partition("=")
        if not sep or not name.strip():
            fail(f"--labels: {part!r} is not CODE=EP (for example --labels 1=squeeze,2=hold)")
        try:
            out[int(code)] = name.strip()
        except ValueError:
            fail(f"--labels: code {code!r} is not an integer")
    return out


def _parse_reference(text: str) -> str | float:
    if text == "start":
        return text
    try:
        return float(text)
    except ValueError:
        fail(f"--reference must be 'start' or a number, got {text!r}")


def register(app: typer.Typer) -> None:
    @app.command("segment")
    def segment_cli(
        src: Annotated[Path, typer.Argument(help="hapticlearn file (.h5) of continuous recordings.")],
        out: Annotated[Path, typer.Argument(help="Output .h5 file of episodes.")],
        threshold: Annotated[
            float | None, typer.Option(help="Contact starts this far above the reference (default: learned).")
        ] = None,
        release: Annotated[float | None, typer.Option(help="Contact ends below reference + release.")] = None,
        reference: Annotated[str, typer.Option(help="'start' (median of the first seconds) or a level.")] = "start",
        reference_duration: Annotated[
            float, typer.Option(help="Seconds at the start used by --reference start and the learned threshold.")
        ] = 0.2,
        direction: Annotated[str, typer.Option(help="'rise' (PDC, force) or 'fall' (electrodes) on contact.")] = "rise",
        modality: Annotated[str, typer.Option(help="Modality that decides the cuts.")] = "biotac0",
        channel: Annotated[str, typer.Option(help="Channel that decides the cuts.")] = "PDC",
        ep: Annotated[str | None, typer.Option(help="EP holding the recording (default: the only one).")] = None,
        labels: Annotated[
            str | None, typer.Option(help="Cut by an EP-label stream instead: CODE=EP,... (e.g. 1=squeeze,2=hold).")
        ] = None,
        baseline: Annotated[float, typer.Option(help="Seconds of pre-contact baseline to keep.")] = 0.5,
        min_duration: Annotated[float, typer.Option(help="Shorter episodes are left out (listed).")] = 0.05,
        n_sigmas: Annotated[float, typer.Option(help="Learned threshold: robust SDs of the reference.")] = 5.0,
        as_json: Annotated[bool, typer.Option("--json", help="Print the episode table as JSON.")] = False,
        overwrite: Overwrite = False,
        compression: CompressionOpt = Compression.default,
    ) -> None:
        """Cut continuous recordings into contact episodes (threshold with hysteresis) or EPs (label stream)."""
        from ..io import read_trialset
        from ..preprocessing import ContactSegmenter

        if out.suffix.lower() not in (".h5", ".hdf5"):
            fail(f"{out}: a hapticlearn file must end in .h5 or .hdf5")
        if out.exists() and not overwrite:
            fail(f"{out} exists; pass --overwrite to replace it")
        if out.resolve() == src.resolve():
            fail(f"{out} is the input file; write the episodes to another file")
        if not src.is_file():
            fail(f"{src}: no such file")
        seg = ContactSegmenter(
            modality=modality,
            channel=channel,
            ep=ep,
            method="labels" if labels else "threshold",
            threshold=threshold,
            release=release,
            reference=_parse_reference(reference),
            reference_duration=reference_duration,
            direction=direction,
            n_sigmas=n_sigmas,
            labels=_parse_labels(labels) if labels else None,
            baseline=baseline,
            min_duration=min_duration,
        )
        try:
            recordings = read_trialset(src).load()
            seg.fit(recordings)  # parameter errors (InvalidParameterError is a ValueError) are one line too
            table = seg.segments(recordings)
            episodes = seg.transform(recordings)
        except (ValueError, KeyError, TypeError) as err:
            fail(f"{src}: {err.args[0] if isinstance(err, KeyError) else err}")
        if not len(episodes):
            fail(f"{src}: no episode in {len(recordings)} recordings (threshold {seg.threshold_}); nothing written")
        try:
            episodes.save(out, overwrite=overwrite, compression=compression_filter(compression))
        except (ValueError, FileExistsError, OSError) as err:
            fail(str(err))
        if as_json:
            console.print_json(json.dumps({"episodes": table.to_dict("records"), "out": str(out),
                                           "threshold": seg.threshold_, "release": seg.release_}))
            return
        left = int((~table["kept"]).sum())
        no_base = int((table["kept"] & (table["baseline_samples"] == 0)).sum())
        how = f"threshold {seg.threshold_:g}, release {seg.release_:g}" if seg.threshold_ is not None else "labels"
        console.print(
            f"{len(recordings)} recordings -> {len(episodes)} trials, {int(table['kept'].sum())} episodes ({how}); "
            f"{left} shorter than {min_duration} s left out; {no_base} without a baseline -> {out}"
        )
