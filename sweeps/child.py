"""The child process of :class:`~gaitflow.sweeps.worker.Runner`: one task per line.

Reads JSON tasks from standard input and answers each with one JSON line on a private
copy of the original standard output; anything else printed goes to standard error,
so a block that prints cannot break the protocol. It ends at the end of its input, or
when its parent is gone (an orphan would otherwise finish a long run for nobody).
"""
from __future__ import annotations

import json
import os
import sys
import threading
import time


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:
            os._exit(3)


def main() -> int:
    reply_fd = os.dup(1)
    os.dup2(2, 1)          # prints from blocks go to standard error
    out = os.fdopen(reply_fd, "w", buffering=1, encoding="utf-8")
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    import gaitflow.blocks.locomotion.metrics  # noqa: F401
    import gaitflow.diagrams.model.loader  # noqa: F401
    import gaitflow.solvers.simulate  # noqa: F401
    from gaitflow.blocks.framework.registry import load_builtin
    from gaitflow.sweeps.worker import execute_task
    load_builtin()
    out.write(json.dumps({"ready": os.getpid()}) + "\n")
    out.flush()
    for line in sys.stdin:
        if not line.strip():
            continue
        try:
            task = json.loads(line)
        except ValueError as exc:
            reply = {"status": "failed", "failure": "error", "message": f"bad task: {exc}", "metrics": {}}
        else:
            reply = execute_task(task)
        out.write(json.dumps(reply) + "\n")
        out.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
