try:   # Ctrl-C at any moment from here on (imports, the command, its return): no traceback
    from gaitflow.cli import main
    code = main()
except KeyboardInterrupt:
    import sys
    print("interrupted", file=sys.stderr)
    code = 130

raise SystemExit(code)
