"""How busy the shared machine is, printed beside every benchmark figure.

``background()`` samples the cores busy with nothing of the caller's running (from
/proc/stat); ``wait_quiet()`` waits a while for it to settle; ``load_line()`` is the
one-line summary (cores, load average, background) a benchmark prints with its figures.
"""
from __future__ import annotations

import os
import time

HZ = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def busy_seconds() -> float:
    """CPU seconds the whole machine has been busy (all cores; /proc/stat)."""
    try:
        with open("/proc/stat") as fh:
            v = [int(x) for x in fh.readline().split()[1:]]
    except OSError:
        return float("nan")
    return (sum(v[:8]) - v[3] - v[4]) / HZ


def background(seconds: float = 1.0) -> float:
    """Cores busy over a short window (nothing of ours is running then)."""
    b0 = busy_seconds()
    time.sleep(seconds)
    return (busy_seconds() - b0) / seconds


def wait_quiet(limit: float, threshold: float = 0.3) -> float:
    """Wait up to ``limit`` seconds for the background to fall under ``threshold`` cores;
    returns the last sample."""
    deadline = time.monotonic() + limit
    load = background()
    while load > threshold and time.monotonic() < deadline:
        load = background(2.0)
    return load


def load_line() -> str:
    return (f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}, "
            f"others busy {background(0.5):.2f} cores")
