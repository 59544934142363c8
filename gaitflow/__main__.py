try:
    from gaitflow.cli import main
except KeyboardInterrupt:   # Ctrl-C while Python starts the command line: no traceback
    import sys
    print("interrupted", file=sys.stderr)
    raise SystemExit(130) from None

raise SystemExit(main())
