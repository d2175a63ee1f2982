"""``hapticlearn import csv|npz|table|lerobot|rosbag``: a user's own recordings → the standard file format."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from ._util import Compression, CompressionOpt, compression_filter, console, fail

OnErrorOpt = Annotated[
    str | None,
    typer.Option(
        "--on-error",
        help="'raise' (default): stop at the first problem; 'skip': import the good trials and write a report of "
        "the rest.",
    ),
]
MappingOpt = Annotated[Path | None, typer.Option("--mapping", "-m", help="YAML or JSON mapping file.")]
LabelsOpt = Annotated[Path | None, typer.Option("--labels", help="Labels CSV keyed by object.")]
OutOpt = Annotated[Path, typer.Option("--out", "-o", help="The hapticlearn file to write (.h5).")]
ReportOpt = Annotated[
    Path | None, typer.Option("--report", help="Where to write the skip report (default: OUT with .skipped.csv).")
]
OverwriteOpt = Annotated[bool, typer.Option("--overwrite", help="Replace existing output files.")]
ModalityOpt = Annotated[
    list[str] | None,
    typer.Option("--modality", help="NAME=COL1,COL2,... (repeat for each modality); overrides the mapping's."),
]
SfreqOpt = Annotated[float | None, typer.Option("--sfreq", help="Sampling rate in Hz of every modality.")]
TimeOpt = Annotated[str | None, typer.Option("--time", help="Column of timestamps.")]
TimeUnitOpt = Annotated[str | None, typer.Option("--time-unit", help="Unit of the timestamps: s, ms, us or ns.")]
EpOpt = Annotated[str | None, typer.Option("--ep", help="The EP of every file or trial.")]
EpColumnOpt = Annotated[str | None, typer.Option("--ep-column", help="Column that names the EP of every row.")]
ObjectOpt = Annotated[str | None, typer.Option("--object", help="The object of every file.")]
PatternOpt = Annotated[
    str | None, typer.Option("--pattern", help="Regex on file names with groups (?P<trial>), (?P<object>), (?P<ep>).")
]
IgnoreOpt = Annotated[list[str] | None, typer.Option("--ignore", help="A column (or array, topic) not to import.")]


def _modalities(values: list[str] | None) -> dict[str, list[str]] | None:
    if not values:
        return None
    out: dict[str, list[str]] = {}
    for v in values:
        name, sep, cols = v.partition("=")
        if not sep or not name.strip() or not cols.strip():
            fail(f"--modality expects NAME=COL1,COL2,..., got {v!r}")
        out[name.strip()] = [c.strip() for c in cols.split(",") if c.strip()]
    return out


def _check_out(out: Path, overwrite: bool) -> None:
    if out.suffix.lower() not in (".h5", ".hdf5"):
        fail(f"{out}: a hapticlearn file must end in .h5 or .hdf5")
    if out.exists() and not overwrite:
        fail(f"{out} exists; pass --overwrite to replace it")


def _run(
    func: Any,
    source: Path,
    *,
    out: Path,
    report: Path | None,
    overwrite: bool,
    mapping: Path | None,
    modality: list[str] | None = None,
    object_: str | None = None,
    ignore: list[str] | None = None,
    compression: Compression = Compression.default,
    **options: Any,
) -> None:
    """Build the ImportSpec, import, save, write the report and print a summary; user errors exit with code 1.

    ``options`` are the command's other parameters, ImportSpec fields of the same names that
    override the mapping's (those not given are left to it); ``--modality`` and ``--object`` become
    ``modalities`` and ``object``; ``--compression`` is the written file's.
    """
    from ..io import ImportSpec, ImportValidationError

    options.update(modalities=_modalities(modality), object=object_, ignore=ignore or None)
    try:
        spec = ImportSpec.from_mapping(mapping).override(**options)
    except ImportValidationError as err:
        fail(str(err))
    _check_out(out, overwrite)
    report_path = report or out.with_suffix(".skipped.csv")
    if spec.on_error == "skip" and report_path.exists() and not overwrite:
        fail(f"{report_path} exists; pass --overwrite to replace it")
    try:
        with console.status(f"importing {source}"):
            trials, skips = func(source, spec)
    except ImportValidationError as err:
        fail(str(err))
    if spec.on_error == "skip":
        skips.to_csv(report_path, overwrite=overwrite)
        if skips.skipped:
            console.print(
                f"[yellow]skipped {len(skips.skipped_trials)} trials ({len(skips.skipped)} items)[/]; "
                f"report: {report_path}"
            )
        else:
            console.print(f"nothing skipped; report: {report_path}")
    if not len(trials):
        fail(f"no trials imported from {source}; {out} not written")
    try:
        trials.save(out, overwrite=overwrite, compression=compression_filter(compression))
    except FileExistsError as err:
        fail(str(err))
    console.print(f"wrote {out}: {len(trials)} trials of {trials.n_objects} objects, EPs {', '.join(trials.eps)}")


def register(app: typer.Typer) -> None:
    import_cli = typer.Typer(
        name="import", help="Import your own recordings into the hapticlearn file format.", no_args_is_help=True
    )
    app.add_typer(import_cli)

    @import_cli.command("csv")
    def csv_cli(
        folder: Annotated[Path, typer.Argument(help="Folder of CSV files, one per trial (or per EP).")],
        out: OutOpt,
        mapping: MappingOpt = None,
        labels: LabelsOpt = None,
        modality: ModalityOpt = None,
        sfreq: SfreqOpt = None,
        time: TimeOpt = None,
        time_unit: TimeUnitOpt = None,
        ep: EpOpt = None,
        ep_column: EpColumnOpt = None,
        object_: ObjectOpt = None,
        object_column: Annotated[str | None, typer.Option("--object-column", help="Column naming the object.")] = None,
        pattern: PatternOpt = None,
        files: Annotated[str | None, typer.Option("--files", help="Glob of the files (default *.csv).")] = None,
        ignore: IgnoreOpt = None,
        on_error: OnErrorOpt = None,
        report: ReportOpt = None,
        overwrite: OverwriteOpt = False,
        compression: CompressionOpt = Compression.default,
    ) -> None:
        """Import a folder of CSV recordings (see docs/importing.md)."""
        params = dict(locals())  # the command's parameters, by name
        from ..io import import_csv

        _run(import_csv, params.pop("folder"), **params)

    @import_cli.command("npz")
    def npz_cli(
        metadata: Annotated[Path, typer.Argument(help="Metadata CSV: one row per trial (or EP) naming its .npz.")],
        out: OutOpt,
        mapping: MappingOpt = None,
        labels: LabelsOpt = None,
        sfreq: SfreqOpt = None,
        ep: EpOpt = None,
        index_column: Annotated[
            str | None, typer.Option("--index-column", help="Column indexing arrays stacked over trials.")
        ] = None,
        ignore: IgnoreOpt = None,
        on_error: OnErrorOpt = None,
        report: ReportOpt = None,
        overwrite: OverwriteOpt = False,
        compression: CompressionOpt = Compression.default,
    ) -> None:
        """Import NumPy .npz archives listed in a metadata CSV (modalities come from the mapping)."""
        params = dict(locals())  # the command's parameters, by name
        from ..io import import_npz

        _run(import_npz, params.pop("metadata"), **params)

    @import_cli.command("table")
    def table_cli(
        path: Annotated[Path, typer.Argument(help="Long-format table (.csv or .parquet): one row per sample.")],
        out: OutOpt,
        mapping: MappingOpt = None,
        labels: LabelsOpt = None,
        modality: ModalityOpt = None,
        sfreq: SfreqOpt = None,
        time: TimeOpt = None,
        time_unit: TimeUnitOpt = None,
        trial_column: Annotated[str | None, typer.Option("--trial-column", help="Default 'trial'.")] = None,
        ep: EpOpt = None,
        ep_column: Annotated[str | None, typer.Option("--ep-column", help="Default 'ep' (unless --ep).")] = None,
        object_: ObjectOpt = None,
        object_column: Annotated[
            str | None, typer.Option("--object-column", help="Default 'object' (unless --object).")
        ] = None,
        modality_column: Annotated[
            str | None, typer.Option("--modality-column", help="Column naming each row's modality.")
        ] = None,
        ignore: IgnoreOpt = None,
        on_error: OnErrorOpt = None,
        report: ReportOpt = None,
        overwrite: OverwriteOpt = False,
        compression: CompressionOpt = Compression.default,
    ) -> None:
        """Import a long-format table with trial, EP, time and channel columns."""
        params = dict(locals())  # the command's parameters, by name
        from ..io import import_table

        _run(import_table, params.pop("path"), **params)

    @import_cli.command("lerobot")
    def lerobot_cli(
        path: Annotated[
            Path,
            typer.Argument(
                help="LeRobot-style Parquet table (one row per frame, observation.* vector columns), or a dataset "
                "folder of them."
            ),
        ],
        out: OutOpt,
        mapping: MappingOpt = None,
        labels: LabelsOpt = None,
        ep: EpOpt = None,
        object_: Annotated[
            str | None, typer.Option("--object", help="The object of every episode (tables without 'object').")
        ] = None,
        ignore: IgnoreOpt = None,
        on_error: OnErrorOpt = None,
        report: ReportOpt = None,
        overwrite: OverwriteOpt = False,
        compression: CompressionOpt = Compression.default,
    ) -> None:
        """Import a LeRobot / Hugging Face-style Parquet table (episodes become trials)."""
        params = dict(locals())  # the command's parameters, by name
        from ..io import import_lerobot

        _run(import_lerobot, params.pop("path"), **params)

    @import_cli.command("rosbag")
    def rosbag_cli(
        path: Annotated[Path, typer.Argument(help="A ROS 1 .bag, a ROS 2 bag folder, or a folder of bags.")],
        out: OutOpt,
        mapping: Annotated[Path, typer.Option("--mapping", "-m", help="YAML/JSON mapping with 'topics'.")],
        labels: LabelsOpt = None,
        ep: EpOpt = None,
        ep_topic: Annotated[str | None, typer.Option("--ep-topic", help="String topic naming the EPs.")] = None,
        object_: ObjectOpt = None,
        pattern: PatternOpt = None,
        clock: Annotated[str | None, typer.Option("--clock", help="'header' (default) or 'bag'.")] = None,
        ignore: IgnoreOpt = None,
        on_error: OnErrorOpt = None,
        report: ReportOpt = None,
        overwrite: OverwriteOpt = False,
        compression: CompressionOpt = Compression.default,
    ) -> None:
        """Import ROS bags, one trial per bag, topics mapped to modalities on a common clock."""
        params = dict(locals())  # the command's parameters, by name
        from ..io import import_rosbag

        _run(import_rosbag, params.pop("path"), **params)
