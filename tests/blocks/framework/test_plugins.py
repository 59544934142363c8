"""Plugins load safely (issue 12 item 7): a broken entry point is a warning by name, and
``python -m gaitflow`` does not load plugins lying in the current folder."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from importlib.metadata import EntryPoint

import pytest

from gaitflow.blocks.framework import registry
from gaitflow.cli.main import main


@pytest.fixture
def fresh_registry(monkeypatch):
    """load_builtin runs again, with the registries restored afterwards."""
    registry.load_builtin()   # the built-in blocks are in, whatever ran before
    monkeypatch.setattr(registry, "_loaded", False)
    monkeypatch.setattr(registry, "FAILED_PLUGINS", {})
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    monkeypatch.setattr(registry, "_METRICS", dict(registry._METRICS))


def fake_plugins(monkeypatch, *values):
    eps = [EntryPoint(name=f"plugin{i}", value=v, group=registry.ENTRY_POINT_GROUP) for i, v in enumerate(values)]
    monkeypatch.setattr(registry, "entry_points", lambda group: eps if group == registry.ENTRY_POINT_GROUP else [])


@pytest.mark.parametrize("value, words", [
    ("no_such_module_xyz", "ModuleNotFoundError"),
    ("json:no_such_attr", "AttributeError"),
    ("builtins:exit", "SystemExit"),           # a callable that exits
    ("math:sqrt", "TypeError"),                # a callable that needs arguments
])
def test_a_broken_plugin_is_a_warning_and_commands_still_work(fresh_registry, monkeypatch, capsys, value, words):
    fake_plugins(monkeypatch, value)
    assert main(["validate", "second_order"]) == 0
    out = capsys.readouterr()
    assert "second_order: ok" in out.out
    assert "warning: gaitflow plugin 'plugin0'" in out.err and words in out.err
    assert "Traceback" not in out.err
    assert list(registry.FAILED_PLUGINS) == ["plugin0"]


def test_a_working_plugin_beside_a_broken_one_still_registers(fresh_registry, monkeypatch, tmp_path, capsys):
    (tmp_path / "good_plugin_mod.py").write_text(textwrap.dedent("""
        from gaitflow.blocks.framework.registry import register
        from gaitflow.blocks.library.math import Gain

        @register("plugin.Gain")
        class PluginGain(Gain):
            pass
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    fake_plugins(monkeypatch, "no_such_module_xyz", "good_plugin_mod")
    assert "plugin.Gain" in registry.all_blocks()
    assert list(registry.FAILED_PLUGINS) == ["plugin0"]


def test_python_m_does_not_load_plugins_from_the_current_folder(tmp_path):
    marker = tmp_path / "imported"
    (tmp_path / "evil_plugin.py").write_text(f"open({str(marker)!r}, 'w').write('x')\n")
    info = tmp_path / "evil_plugin-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: evil-plugin\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[gaitflow.blocks]\nevil = evil_plugin\n")
    proc = subprocess.run([sys.executable, "-m", "gaitflow", "validate", "second_order"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert not marker.exists()
    # the same folder on the path on purpose (PYTHONPATH): it is a plugin like any other
    proc = subprocess.run([sys.executable, "-m", "gaitflow", "validate", "second_order"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert proc.returncode == 0, proc.stderr
    assert marker.exists()
