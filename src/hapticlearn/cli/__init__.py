"""The ``hapticlearn`` command line: a thin typer layer over the Python API."""

from ._app import app, main

__all__ = ["app", "main"]
