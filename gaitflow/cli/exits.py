"""The exit statuses of every command: 0 done, 1 a run that stopped or failed, 2 a bad
file or command line (``file:line:col: error: ...``), 130 interrupted."""
EXIT_RUN_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
