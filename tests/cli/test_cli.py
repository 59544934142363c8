"""The command line, run as a user runs it: in a subprocess (python -m gaitflow ...)."""
from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from gaitflow.blocks.framework.registry import all_blocks
from gaitflow.diagrams.model.loader import SIM_KEYS, TOP_KEYS
from gaitflow.diagrams.model.yamlio import load_file

ROOT = Path(__file__).resolve().parents[2]
TEACHING = ROOT / "diagrams" / "teaching"
LOCATED = re.compile(r"^(?P<file>[^:\n]+):(?P<line>\d+):(?P<col>\d+): error: ")
pytestmark = pytest.mark.slow     # every test here starts interpreters (python -m gaitflow)


def gaitflow(*args, cwd=None, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gaitflow", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


def start(*args, cwd=None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "gaitflow", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=cwd)


# ---- bad input -----------------------------------------------------------------------
BAD = {   # name: (command, file text, where the error is: (line, col), words in the message)
    "unknown_type": ("validate", """
        blocks:
          c: {type: sources.Constant}
          g: {type: math.Gian}
        connections: [c.y -> g.u]
    """, (3, 13), "unknown block type 'math.Gian'"),
    "syntax": ("validate", """
        blocks:
          c: {type: sources.Constant
          g: 1
    """, (3, 4), "YAML syntax"),
    "loop": ("validate", """
        blocks:
          c: {type: sources.Constant}
          s: {type: math.Sum, params: {signs: "+-"}}
          g: {type: math.Gain}
        connections: [c.y -> s.u1, s.y -> g.u, g.y -> s.u2]
    """, (5, 28), "algebraic loop: s -> g -> s"),
    "unknown_solver": ("validate", """
        blocks:
          c: {type: sources.Constant}
        simulation: {duration: 1.0, solver: rk5}
    """, (3, 37), "unknown solver 'rk5'"),
    "bad_period": ("run", """
        blocks:
          c: {type: sources.Constant}
          z: {type: discrete.ZeroOrderHold, params: {period: 0.0015}}
        connections: [c.y -> z.u]
    """, (3, 3), "sample period 0.0015 s"),
    "bad_value": ("run", """
        blocks:
          lag: {type: continuous.FirstOrder, params: {T: abc}}
          c: {type: sources.Constant}
        connections: [c.y -> lag.u]
    """, (2, 50), "parameter 'T': expected a number, got the string 'abc'"),
}


@pytest.fixture(scope="module")
def cli(tmp_path_factory):
    """The quick commands, all at once in parallel (each is a fresh interpreter, most of
    its time is imports): name -> (path or None, exit code, stdout, stderr)."""
    folder = tmp_path_factory.mktemp("cli")
    jobs = {}
    for name, (command, text, _, _) in BAD.items():
        path = folder / f"{name}.yaml"
        path.write_text(textwrap.dedent(text).lstrip("\n"))
        extra = ["--out", folder / f"out_{name}"] if command == "run" else []
        jobs[name] = (path, [command, path, *extra])
    jobs.update({
        "bad_set": (None, ["run", TEACHING / "second_order.yaml", "--set", "kp.k", "--out", folder / "out_bad_set"]),
        "missing": (None, ["validate", "/nonexistent/nothing.yaml"]),
        "ok_second_order": (None, ["validate", TEACHING / "second_order.yaml"]),
        "ok_multirate": (None, ["validate", TEACHING / "multirate.yaml"]),
        "blocks_json": (None, ["blocks", "--json"]),
        "blocks_text": (None, ["blocks"]),
        "schema_out": (folder / "schema.json", ["schema", "--out", folder / "schema.json"]),
        "schema_print": (None, ["schema"]),
    })
    procs = {name: (path, start(*args)) for name, (path, args) in jobs.items()}
    procs["registry"] = (None, subprocess.Popen([sys.executable, "-c", REGISTRY_LISTING], stdout=subprocess.PIPE,
                                                stderr=subprocess.PIPE, text=True))
    out = {}
    for name, (path, proc) in procs.items():
        stdout, stderr = proc.communicate(timeout=180)
        out[name] = (path, proc.returncode, stdout, stderr)
    out["folder"] = folder
    return out


@pytest.mark.parametrize("name", list(BAD))
def test_bad_input_gives_a_located_error_and_exit_2(cli, name):
    folder = cli["folder"]
    path, code, stdout, stderr = cli[name]
    _, _, (line, col), words = BAD[name]
    assert code == 2, stderr
    assert stderr.startswith(f"{path}:{line}:{col}: error: "), stderr
    assert LOCATED.match(stderr)
    assert words in stderr.splitlines()[0]
    assert "Traceback" not in stderr and "Traceback" not in stdout
    assert not (folder / f"out_{name}").exists()   # nothing written for a diagram that cannot run


def test_bad_command_line_value(cli):
    _, code, _, stderr = cli["bad_set"]
    assert code == 2
    assert stderr.startswith("<command line>: error: --set 'kp.k': expected name=value")
    assert "Traceback" not in stderr
    assert not (cli["folder"] / "out_bad_set").exists()


def test_missing_file(cli):
    _, code, _, stderr = cli["missing"]
    assert code == 2 and "error: no such diagram file" in stderr and "Traceback" not in stderr


# ---- validate and run ----------------------------------------------------------------
@pytest.mark.parametrize("name, blocks, connections", [("second_order", 7, 8), ("multirate", 9, 10)])
def test_validate_good_diagrams(cli, name, blocks, connections):
    _, code, stdout, stderr = cli[f"ok_{name}"]
    assert code == 0, stderr
    assert stdout.strip() == f"{TEACHING / name}.yaml: ok ({blocks} blocks, {connections} connections)"


def test_run_writes_signals_summary_and_plot(tmp_path):
    out = tmp_path / "run"
    r = gaitflow("run", TEACHING / "second_order.yaml", "--duration", "3", "--set", "w=2.0", "--out", out)
    assert r.returncode == 0, r.stderr
    assert {"signals.npz", "summary.json", "signals.png"} <= {p.name for p in out.iterdir()}
    assert not [p for p in out.iterdir() if p.name.startswith(".") or p.suffix == ".tmp"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["diagram"] == "second_order"
    sr = summary["metrics"]["step_response"]
    # w = 2 from the command line: the peak comes at pi / (w sqrt(1 - u^2)) = 2.22 s
    assert sr["peak_time_s"] == pytest.approx(np.pi / (2.0 * np.sqrt(1 - 0.707 ** 2)), abs=0.01)
    with np.load(out / "signals.npz") as data:
        assert set(data.files) == {"t", "position.y", "setpoint.y", "velocity.y"}
        assert data["t"][-1] == pytest.approx(3.0) and data["position.y"].shape == data["t"].shape
        assert summary["signals"]["position.y"] == [len(data["t"])]
    assert (out / "signals.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "step_response" in r.stdout and "Traceback" not in r.stderr


def test_a_failed_run_leaves_no_partial_files(tmp_path):
    path = tmp_path / "nan.yaml"
    path.write_text(textwrap.dedent("""
        blocks:
          r: {type: sources.Ramp, params: {height: -1.0, duration: 1.0, start_time: 0.2}}
          f: {type: math.Function, params: {expr: "sqrt(u)"}}
          i: {type: continuous.Integrator}
        connections: [r.y -> f.u, f.y -> i.u]
        log: [i.y]
        simulation: {duration: 1.0, step: 0.001}
    """))
    out = tmp_path / "run"
    r = gaitflow("run", path, "--out", out, "--no-plots")
    assert r.returncode == 1
    assert "error: block 'f', t = 0.2005 s: output 'y' became NaN or infinite" in r.stderr
    assert "Traceback" not in r.stderr
    names = {p.name for p in out.iterdir()}
    assert not [n for n in names if n.startswith(".") or n.endswith(".tmp")], names
    # what is there is whole, and says that the run failed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "block 'f'" in summary["message"]
    with np.load(out / "signals.npz") as data:
        assert len(data["t"]) == len(data["i.y"]) and np.all(np.isfinite(data["i.y"]))


# ---- reference -----------------------------------------------------------------------
REGISTRY_LISTING = ("import json; from gaitflow.blocks.framework.registry import all_blocks; "
                    "print(json.dumps(sorted(all_blocks())))")


def _registered(cli) -> set[str]:
    """What the registry holds in a fresh interpreter: what a user's diagram can name.
    (That every block module is loaded by the registry is tests/blocks/test_library.py's.)"""
    _, code, stdout, stderr = cli["registry"]
    assert code == 0, stderr
    names = set(json.loads(stdout))
    assert {"math.Gain", "continuous.Integrator", "discrete.UnitDelay"} <= names
    return names


def test_blocks_json_lists_every_registered_block(cli):
    _, code, stdout, stderr = cli["blocks_json"]
    assert code == 0, stderr
    table = json.loads(stdout)
    assert set(table) == _registered(cli)
    gain = table["math.Gain"]
    assert gain["summary"] == "y = k u, element by element (k broadcasts)."
    assert [p["name"] for p in gain["params"]] == ["k"]
    assert [p["name"] for p in table["continuous.SecondOrder"]["inputs"]] == ["u"]
    for name, info in table.items():
        assert info["summary"], name


def test_blocks_text_reference(cli):
    _, code, stdout, _ = cli["blocks_text"]
    assert code == 0
    for name in _registered(cli):
        assert f"\n{name}: {all_blocks()[name].summary()}" in "\n" + stdout, name


# ---- the JSON Schema -----------------------------------------------------------------
_TYPES = {"object": dict, "array": list, "string": str, "boolean": bool}


def schema_errors(inst, schema, where="$") -> list[str]:
    """A small JSON Schema validator for the keywords our schema uses (jsonschema is
    not a dependency): type, enum, const, pattern, minimum, maximum, properties,
    additionalProperties, required, items, anyOf, allOf, if/then."""
    if schema is True or not isinstance(schema, dict):
        return []
    errs: list[str] = []
    kind = schema.get("type")
    if kind is not None:
        if kind == "number":
            ok = isinstance(inst, (int, float)) and not isinstance(inst, bool)
        elif kind == "integer":
            ok = isinstance(inst, int) and not isinstance(inst, bool) or (isinstance(inst, float) and inst.is_integer())
        else:
            ok = isinstance(inst, _TYPES[kind])
        if not ok:
            return [f"{where}: {inst!r} is not of type {kind}"]
    if "enum" in schema and inst not in schema["enum"]:
        errs.append(f"{where}: {inst!r} not in enum")
    if "const" in schema and inst != schema["const"]:
        errs.append(f"{where}: {inst!r} != {schema['const']!r}")
    if "pattern" in schema and isinstance(inst, str) and not re.search(schema["pattern"], inst):
        errs.append(f"{where}: {inst!r} does not match {schema['pattern']!r}")
    if isinstance(inst, (int, float)) and not isinstance(inst, bool):
        if "minimum" in schema and inst < schema["minimum"]:
            errs.append(f"{where}: {inst} < {schema['minimum']}")
        if "maximum" in schema and inst > schema["maximum"]:
            errs.append(f"{where}: {inst} > {schema['maximum']}")
    if isinstance(inst, dict):
        props = schema.get("properties", {})
        for key in schema.get("required", []):
            if key not in inst:
                errs.append(f"{where}: missing {key!r}")
        for key, value in inst.items():
            if key in props:
                errs += schema_errors(value, props[key], f"{where}.{key}")
            elif schema.get("additionalProperties") is False:
                errs.append(f"{where}: unexpected key {key!r}")
            elif isinstance(schema.get("additionalProperties"), dict):
                errs += schema_errors(value, schema["additionalProperties"], f"{where}.{key}")
    if isinstance(inst, list) and isinstance(schema.get("items"), dict):
        for i, item in enumerate(inst):
            errs += schema_errors(item, schema["items"], f"{where}[{i}]")
    if "anyOf" in schema and all(schema_errors(inst, s, where) for s in schema["anyOf"]):
        errs.append(f"{where}: {inst!r} matches none of anyOf")
    for sub in schema.get("allOf", []):
        errs += schema_errors(inst, sub, where)
    if "if" in schema and not schema_errors(inst, schema["if"], where):
        errs += schema_errors(inst, schema.get("then", True), where)
    return errs


@pytest.fixture(scope="module")
def schema(cli):
    path, code, _, stderr = cli["schema_out"]
    assert code == 0, stderr
    s = json.loads(path.read_text())
    assert json.loads(cli["schema_print"][2]) == s   # the same on standard output
    return s


@pytest.fixture(scope="module")
def registered(cli):
    return _registered(cli)


def test_schema_structure(schema, registered):
    assert schema["$schema"].startswith("https://json-schema.org/")
    assert schema["type"] == "object" and schema["required"] == ["blocks"]
    assert set(schema["properties"]) == set(TOP_KEYS)       # the schema knows every key the loader does
    assert set(schema["properties"]["simulation"]["properties"]) == set(SIM_KEYS)
    block = schema["properties"]["blocks"]["additionalProperties"]
    assert set(block["properties"]["type"]["enum"]) == registered
    variants = {v["if"]["properties"]["type"]["const"]: v["then"]["properties"]["params"] for v in block["allOf"]}
    assert set(variants) == registered
    so = variants["continuous.SecondOrder"]
    assert set(so["properties"]) == {"k", "w", "D", "y_start", "yd_start"} and so["additionalProperties"] is False
    assert variants["continuous.StateSpace"]["required"] == ["A", "B", "C"]


@pytest.mark.parametrize("name", ["second_order.yaml", "multirate.yaml"])
def test_schema_validates_the_teaching_diagrams(schema, name):
    assert schema_errors(load_file(TEACHING / name), schema) == []


@pytest.mark.parametrize("change, words", [
    (lambda d: d["blocks"]["kp"].__setitem__("type", "math.Gian"), "not in enum"),
    (lambda d: d["blocks"]["kp"]["params"].__setitem__("kk", 1.0), "unexpected key 'kk'"),
    (lambda d: d["blocks"]["velocity"]["params"].__setitem__("k", "fast"), "matches none of anyOf"),
    (lambda d: d["blocks"]["velocity"]["params"].__setitem__("role", "speed"), "matches none of anyOf"),
    (lambda d: d.__setitem__("simulaton", {}), "unexpected key 'simulaton'"),
    (lambda d: d["simulation"].__setitem__("stepp", 0.1), "unexpected key 'stepp'"),
    (lambda d: d["connections"].append("setpoint.y => error.u1"), "does not match"),
    (lambda d: d.pop("blocks"), "missing 'blocks'"),
])
def test_schema_refuses_bad_diagrams(schema, change, words):
    d = load_file(TEACHING / "second_order.yaml")
    change(d)
    errs = schema_errors(d, schema)
    assert any(words in e for e in errs), errs
