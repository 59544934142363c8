"""``python -m gaitflow``: the command line.

Under ``-m`` Python puts the current folder first on ``sys.path``, so a package (or a
``*.dist-info`` with a ``gaitflow.blocks`` entry point) lying in the folder where a
diagram is run would be imported as a plugin. It is taken off before anything is
loaded (docs/threat-model.md); the installed gaitflow and its plugins are unaffected.
"""
try:   # Ctrl-C at any moment from here on (imports, the command, its return): no traceback
    import os
    import sys

    if sys.path and sys.path[0] in ("", os.getcwd()):
        del sys.path[0]
    from gaitflow.solvers.output import note_interrupts, was_interrupted
    note_interrupts()
    from gaitflow.cli import main
    code = main()
except KeyboardInterrupt:
    import sys
    print("interrupted", file=sys.stderr)
    code = 130
except Exception:   # a Ctrl-C inside an import's C code surfaces as another exception
    import sys

    from gaitflow.solvers.output import was_interrupted
    if not was_interrupted():
        raise
    print("interrupted", file=sys.stderr)
    code = 130

raise SystemExit(code)
