"""Helpers shared by the commands: one-line user errors with exit code 1, JSON output."""

from __future__ import annotations

import json
from typing import Any, NoReturn

import typer
from rich.console import Console

console = Console()
err_console = Console(stderr=True)


def fail(message: str) -> NoReturn:
    """Print ``message`` to stderr and exit with code 1."""
    err_console.print(f"[bold red]error:[/] {message}", highlight=False, soft_wrap=True)
    raise typer.Exit(code=1)


def print_json(data: Any) -> None:
    typer.echo(json.dumps(data, indent=2, default=str))
