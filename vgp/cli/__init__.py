"""The ``vgp`` command line: one module per command, the parser in :mod:`vgp.cli.main`.

The only layer that parses arguments; everything below it takes typed values."""

from vgp.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
