"""The ``gaitflow`` command line, one module a group of subcommands."""
try:
    from gaitflow.cli.main import main
except KeyboardInterrupt:   # Ctrl-C while the command line starts: no traceback
    import sys
    print("interrupted", file=sys.stderr)
    raise SystemExit(130) from None

__all__ = ["main"]
