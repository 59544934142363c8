"""The block reference docs/blocks.md is what ``gaitflow blocks --markdown`` prints now,
and what it prints comes whole from the declarations (summary, ports, parameters,
discrete state)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

from gaitflow.blocks.framework.block import Block, Port
from gaitflow.blocks.framework.params import Param
from gaitflow.cli.blocks import block_entry, markdown

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "docs" / "blocks.md"


def _run(*args: str) -> subprocess.CompletedProcess:
    """In a fresh interpreter, as a user runs it: only the registered blocks, no test blocks."""
    return subprocess.run([sys.executable, "-m", "gaitflow", *args], capture_output=True, text=True, timeout=180)


def test_committed_reference_is_up_to_date():
    proc = _run("blocks", "--markdown")
    assert proc.returncode == 0, proc.stderr
    committed = REFERENCE.read_text(encoding="utf-8")
    assert committed == proc.stdout, (
        "docs/blocks.md is out of date: regenerate it with `gaitflow blocks --markdown > docs/blocks.md`")


def test_reference_holds_every_block_whole():
    """Every registered block has its section with its whole summary and every declared
    port and parameter (with its unit), in the committed file."""
    proc = _run("blocks", "--json")
    assert proc.returncode == 0, proc.stderr
    table = json.loads(proc.stdout)
    sections = REFERENCE.read_text(encoding="utf-8").split("\n### ")[1:]
    by_name = {s.split("\n", 1)[0]: s for s in sections}
    assert set(by_name) == set(table)
    for name, info in table.items():
        section = by_name[name]
        assert f"\n{info['summary']}\n" in section, name
        for p in info["inputs"] + info["outputs"]:
            assert f"| `{p['name']}` |" in section and f"| {p['unit']} |" in section, (name, p["name"])
        for p in info["params"]:
            assert f"| `{p['name']}` | {p['kind']} |" in section, (name, p["name"])


class _Documented(Block):
    """A block whose summary runs over two lines of its
    docstring and ends here.

    A second paragraph that is not part of the summary.
    """

    params = (Param("k", "float", 2.0, "a gain", "N/m", bounds=(0.0, 10.0)),
              Param("mode", "str", "a", "a choice", choices=("a", "b")),
              Param("table", "array", doc="a required table", unit="s"))
    inputs = (Port("u", (3,), unit="m", doc="an input"),
              Port("w", ("n_legs",), "bool", doc="optional", default=False))
    outputs = (Port("y", None, unit="N", doc="an output"),)
    discrete_states = (SimpleNamespace(name="z", shape=(2,), dtype="float", unit="m/s", doc="the held velocity"),)


def test_summary_is_the_whole_first_paragraph():
    assert _Documented.summary() == "A block whose summary runs over two lines of its docstring and ends here."
    assert Block.summary.__func__(type("NoDoc", (Block,), {})) == ""


def test_markdown_renders_ports_params_and_discrete_state():
    text = markdown({"test.Documented": block_entry(_Documented)})
    assert "### test.Documented\n\nA block whose summary runs over two lines of its docstring and ends here.\n" in text
    assert "second paragraph" not in text
    assert "| `u` | (3,) | float | m | an input |" in text
    assert "| `w` | (n_legs,) | bool | 1 | optional (default false: may be left unwired) |" in text
    assert "| `y` | inherited | float | N | an output |" in text
    assert "| `k` | float | `2.0` | [0, 10] | N/m | a gain |" in text
    assert "| `mode` | str | `\"a\"` | one of `a`, `b` | 1 | a choice |" in text
    assert "| `table` | array | required |  | s | a required table |" in text
    assert "Discrete state:" in text and "| `z` | (2,) | float | m/s | the held velocity |" in text


def test_a_block_without_discrete_states_has_no_state_table():
    class Plain(Block):
        """Nothing declared."""

    entry = block_entry(Plain)
    assert entry["discrete_states"] == []
    assert "Discrete state" not in markdown({"test.Plain": entry})


def test_text_listing_prints_whole_summaries():
    proc = _run("blocks")
    assert proc.returncode == 0, proc.stderr
    from gaitflow.blocks.framework.registry import all_blocks
    multi_line = [n for n, cls in all_blocks().items()
                  if not n.startswith("test.") and "\n" in cls.__doc__.strip().split("\n\n")[0]]
    assert multi_line, "no block has a summary over several lines: the test shows nothing"
    for name in multi_line:
        assert f"\n{name}: {all_blocks()[name].summary()}\n" in "\n" + proc.stdout, name
