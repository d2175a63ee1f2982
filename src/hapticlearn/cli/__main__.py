"""``python -m hapticlearn.cli``: the ``hapticlearn`` command, for when the script is not on the PATH."""

from ._app import main

main()
