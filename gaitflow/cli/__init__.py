"""The ``gaitflow`` command line, one module a group of subcommands."""
from gaitflow.cli.main import main

__all__ = ["main"]
