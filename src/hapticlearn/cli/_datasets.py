"""``hapticlearn datasets list | info | verify | convert``: the registry of real corpora."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._util import (
    AsJson,
    Compression,
    CompressionOpt,
    DataHome,
    Overwrite,
    compression_filter,
    console,
    fail,
    new_table,
    print_json,
)


def _info(name: str):
    from ..datasets import get_dataset_info

    try:
        return get_dataset_info(name)
    except KeyError as err:
        fail(str(err.args[0]))


def register(app: typer.Typer) -> None:
    datasets = typer.Typer(
        help="Real datasets: list the registry, show a dataset, verify checksums, convert to a hapticlearn file.",
        no_args_is_help=True,
    )
    app.add_typer(datasets, name="datasets")

    @datasets.command("list")
    def list_cli(
        as_json: AsJson = False,
        data_home: DataHome = None,
    ) -> None:
        """The registered datasets, and whether each is present in the data home."""
        from ..datasets import dataset_path, get_dataset_info, list_datasets

        rows = []
        for name in list_datasets():
            info = get_dataset_info(name)
            folder = dataset_path(name, data_home=data_home, check=False)
            present = sum((folder / rel).is_file() for rel in info.files)
            rows.append({**info.to_dict(), "folder": str(folder), "n_files_present": present})
        if as_json:
            print_json(rows)
            return
        table = new_table("name", "kind", "files present", "title")
        for r in rows:
            colour = "green" if r["n_files_present"] == r["n_files"] else "red"
            table.add_row(r["name"], r["kind"], f"[{colour}]{r['n_files_present']}/{r['n_files']}[/]", r["title"])
        console.print(table)

    @datasets.command("show", hidden=True)  # an alias: the name people try first
    @datasets.command("info")
    def info_cli(
        name: Annotated[str, typer.Argument(help="Dataset name (hapticlearn datasets list).")],
        as_json: AsJson = False,
        files: Annotated[bool, typer.Option("--files", help="Also list every file with its SHA-256.")] = False,
        data_home: DataHome = None,
    ) -> None:
        """Description, citation, licence, source, caveats and files of dataset NAME."""
        from ..datasets import dataset_path

        info = _info(name)
        out = info.to_dict(with_files=files)
        out["folder"] = str(dataset_path(name, data_home=data_home, check=False))
        if as_json:
            print_json(out)
            return
        console.print(f"[bold]{info.name}[/]: {info.title}")
        console.print(info.description, highlight=False)
        console.print(f"[bold]kind:[/] {info.kind}   [bold]loader:[/] {out['loader']}", highlight=False)
        console.print(f"[bold]folder:[/] {out['folder']} ({out['n_files']} files)", highlight=False)
        console.print(f"[bold]source:[/] {info.source}", highlight=False)
        console.print(f"[bold]licence:[/] {info.licence}", highlight=False)
        console.print(f"[bold]cite:[/] {info.citation}", highlight=False)
        for caveat in info.caveats:
            console.print(f"[bold]caveat:[/] {caveat}", highlight=False)
        if files:
            for rel, digest in info.files.items():
                typer.echo(f"{digest}  {rel}")

    @datasets.command("verify")
    def verify_cli(
        name: Annotated[str, typer.Argument(help="Dataset name.")],
        as_json: AsJson = False,
        data_home: DataHome = None,
    ) -> None:
        """Check every file of NAME against its SHA-256; exit code 1 if any is missing or differs."""
        from ..datasets import verify_dataset

        _info(name)
        report = verify_dataset(name, data_home=data_home)
        if as_json:
            print_json(report.to_dict())
        if not report.ok:
            fail(str(report))
        if not as_json:
            console.print(str(report), highlight=False)

    @datasets.command("convert")
    def convert_cli(
        name: Annotated[str, typer.Argument(help="Dataset name (a dataset of kind 'trialset').")],
        out: Annotated[Path, typer.Option("--out", "-o", help="Output file (.h5 or .hdf5).")],
        overwrite: Overwrite = False,
        compression: CompressionOpt = Compression.default,
        data_home: DataHome = None,
    ) -> None:
        """Load dataset NAME and write it to the hapticlearn HDF5 format (atomically)."""
        from ..datasets import DatasetNotFoundError, convert_dataset
        from ..utils import status

        _info(name)
        try:
            with status(f"converting {name}"):
                path = convert_dataset(name, out, data_home=data_home, overwrite=overwrite,
                                       compression=compression_filter(compression))
        except (DatasetNotFoundError, FileExistsError, ValueError) as err:
            fail(str(err))
        console.print(f"{name} written to {path}", highlight=False)
