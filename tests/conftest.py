"""The test tiers (markers registered in pyproject.toml): a test is marked by the folder
it lives in, so a new file in tests/evals or tests/viz joins its tier by itself.

    pytest -m "not evals and not viz and not slow"    # the fast unit tiers
    pytest -m evals                                    # whole diagrams
"""
from __future__ import annotations

from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
#: a folder under tests/ -> the marker of every test in it
BY_PATH = {"evals": "evals", "viz": "viz"}


def pytest_collection_modifyitems(config, items):
    for item in items:
        try:
            rel = Path(item.fspath).resolve().relative_to(HERE)
        except ValueError:
            continue
        marker = BY_PATH.get(rel.parts[0])
        if marker is not None:
            item.add_marker(getattr(pytest.mark, marker))
