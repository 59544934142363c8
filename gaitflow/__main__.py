"""``python -m gaitflow``: the command line.

Under ``-m`` Python puts the current folder first on ``sys.path``, so a package (or a
``*.dist-info`` with a ``gaitflow.blocks`` entry point) lying in the folder where a
diagram is run would be imported as a plugin. It is taken off before anything is
loaded (docs/threat-model.md); the installed gaitflow and its plugins are unaffected.
"""
import os
import sys

if sys.path and sys.path[0] in ("", os.getcwd()):
    del sys.path[0]

from gaitflow.cli import main  # noqa: E402  (after the path is made safe)

raise SystemExit(main())
